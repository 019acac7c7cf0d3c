"""Numba reference implementation of the cpgwalk kinematic model.

This follows the model of ``docs/model.md`` exactly:

* two Rowat-Selverston neurons (hip = joint 2, knee = joint 3), state ``V = q = 0``
  at ``t = 0``, integrated by classic RK4 with step ``dt``;
* the pulse ``I_inj = A`` is decided by integer step counting: during step ``k``
  (from sample ``k`` to sample ``k + 1``) it is high iff
  ``(k mod period_steps) < width_steps``, and that level is held over the whole
  RK4 step;
* the commanded angles are ``theta_cmd = V``; the hybrid flight/stance rule is
  applied to every sample ``k = 0..N`` starting from flight (so at the defaults
  sample 0 is a touchdown);
* costs are summed over the samples ``k = 1..N``.

Genome layout (12 floats): hip ``A, A_f, tau_s, tau_m, sigma_f, sigma_s`` then
the knee's six genes in the same order.

Public API
----------
``rollout_costs(genome, **settings) -> (J1, J2, violation)``
``rollout_summary(genome, **settings) -> (J1, J2, violation, x_b(N))``
``rollout_trace(genome, **settings) -> dict column -> array`` (N + 1 samples)
``evaluate_batch(genomes, **settings) -> (n, 3)`` (numba ``prange``)
``evaluate_one(genome)`` picklable helper for process pools
``write_trace_csv(path, trace)``

``CPGWALK_NUMBA_FASTMATH=1`` in the environment compiles every kernel with numba's
``fastmath=True`` (reassociation, no NaN/inf checks: the fastest numba allows, no longer
bit-faithful); give it its own ``NUMBA_CACHE_DIR``, since numba's cache does not key on the
flag. ``speed.py`` times both.

Settings (keyword arguments, all optional): ``L1, L2, h, dt, duration,
pulse_period, pulse_width, w_E``.  ``duration``, ``pulse_period`` and
``pulse_width`` are converted to integer step counts by rounding to the nearest
integer multiple of ``dt`` (exact at the defaults: 10000, 1000 and 100 steps).
"""

from __future__ import annotations

import math
import os

import numpy as np
from numba import njit, prange

#: Whether the kernels are compiled with ``fastmath=True`` (``CPGWALK_NUMBA_FASTMATH=1``).
FASTMATH = os.environ.get("CPGWALK_NUMBA_FASTMATH") == "1"

#: Order of the columns of a trace (and of the CSV written by ``write_trace_csv``).
TRACE_COLUMNS = (
    "t",
    "theta2",
    "theta3",
    "theta2_cmd",
    "theta3_cmd",
    "V2",
    "q2",
    "V3",
    "q3",
    "x_b",
    "x_foot",
    "y_foot",
    "stance",
)

#: Names of the 12 genes, hip first.
GENE_NAMES = tuple(
    f"{g}_{j}"
    for j in ("hip", "knee")
    for g in ("A", "A_f", "tau_s", "tau_m", "sigma_f", "sigma_s")
)

#: Default search box (per joint: A, A_f, tau_s, tau_m, sigma_f, sigma_s).
BOX_LO = np.array([0.0, 0.1, 0.1, 0.05, 0.0, 0.0] * 2)
BOX_HI = np.array([1.5, 0.8, 5.0, 1.0, 5.0, 20.0] * 2)

DEFAULTS = dict(
    L1=0.10, L2=0.10, h=0.18, dt=1e-3, duration=10.0, pulse_period=1.0, pulse_width=0.1, w_E=1.0
)


# --------------------------------------------------------------------------
# numba kernels
# --------------------------------------------------------------------------


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _deriv(v, q, inj, a_f, tau_s, tau_m, sigma_f, sigma_s):
    """Right-hand side of the Rowat-Selverston neuron: (dV/dt, dq/dt)."""
    f = v - a_f * math.tanh(sigma_f * v / a_f)
    return (-f - q + inj) / tau_m, (-q + sigma_s * v) / tau_s


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _rk4(v, q, inj, dt, a_f, tau_s, tau_m, sigma_f, sigma_s):
    """One classic RK4 step of one neuron with the injected current held."""
    k1v, k1q = _deriv(v, q, inj, a_f, tau_s, tau_m, sigma_f, sigma_s)
    k2v, k2q = _deriv(
        v + 0.5 * dt * k1v, q + 0.5 * dt * k1q, inj, a_f, tau_s, tau_m, sigma_f, sigma_s
    )
    k3v, k3q = _deriv(
        v + 0.5 * dt * k2v, q + 0.5 * dt * k2q, inj, a_f, tau_s, tau_m, sigma_f, sigma_s
    )
    k4v, k4q = _deriv(v + dt * k3v, q + dt * k3q, inj, a_f, tau_s, tau_m, sigma_f, sigma_s)
    v_new = v + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    q_new = q + dt / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
    return v_new, q_new


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _contact(th2c, th3c, stance, x_b, x_c, s, L1, L2, h):
    """Apply the hybrid contact rule to one sample.

    Takes the commanded angles and the contact state carried from the previous
    sample (``stance``, body ``x_b``, pinned foot ``x_c``, touchdown sign ``s``)
    and returns ``(theta2, theta3, stance, x_b, x_c, s)`` for this sample.
    """
    reach = L1 * math.cos(th2c) + L2 * math.cos(th2c - th3c)
    if reach >= h:
        d2 = L1 * L1 + L2 * L2 + 2.0 * L1 * L2 * math.cos(th3c)
        half = math.sqrt(max(0.0, d2 - h * h))
        if not stance:  # touchdown: pin the foot, the body does not move
            horiz = L1 * math.sin(th2c) + L2 * math.sin(th2c - th3c)
            s = -1.0 if horiz < 0.0 else 1.0
            x_c = x_b + s * half
            stance = True
        th3 = th3c
        x_b = x_c - s * half
        th2 = math.atan2(x_c - x_b, h) + math.atan2(L2 * math.sin(th3), L1 + L2 * math.cos(th3))
        return th2, th3, stance, x_b, x_c, s
    # flight (or lift-off): body still, actual = commanded
    return th2c, th3c, False, x_b, x_c, s


@njit(cache=True, fastmath=FASTMATH)
def _simulate(g, L1, L2, h, dt, n_steps, period_steps, width_steps, w_e, record, out):
    """Run one rollout.

    Returns ``(J1, J2, violation, x_b(N))``.  If ``record`` is true, ``out``
    (shape ``(n_steps + 1, 13)``) is filled with the trace columns.
    """
    a2, af2, ts2, tm2, sf2, ss2 = g[0], g[1], g[2], g[3], g[4], g[5]
    a3, af3, ts3, tm3, sf3, ss3 = g[6], g[7], g[8], g[9], g[10], g[11]
    v2 = 0.0
    q2 = 0.0
    v3 = 0.0
    q3 = 0.0
    stance = False
    x_b = 0.0
    x_c = 0.0
    s = 1.0
    sum_xb = 0.0
    sum_e = 0.0
    viol = 0.0
    for k in range(n_steps + 1):
        if k > 0:
            # step k-1 -> k, pulse level of step k-1 held over the step
            high = ((k - 1) % period_steps) < width_steps
            i2 = a2 if high else 0.0
            i3 = a3 if high else 0.0
            v2, q2 = _rk4(v2, q2, i2, dt, af2, ts2, tm2, sf2, ss2)
            v3, q3 = _rk4(v3, q3, i3, dt, af3, ts3, tm3, sf3, ss3)
        th2, th3, stance, x_b, x_c, s = _contact(v2, v3, stance, x_b, x_c, s, L1, L2, h)
        if k > 0:
            sum_xb += x_b
            sum_e += th2 * th2 + th3 * th3
            viol += max(0.0, -th2) + max(0.0, -th3)
        if record:
            out[k, 0] = k * dt
            out[k, 1] = th2
            out[k, 2] = th3
            out[k, 3] = v2
            out[k, 4] = v3
            out[k, 5] = v2
            out[k, 6] = q2
            out[k, 7] = v3
            out[k, 8] = q3
            out[k, 9] = x_b
            out[k, 10] = x_b + L1 * math.sin(th2) + L2 * math.sin(th2 - th3)
            out[k, 11] = h - L1 * math.cos(th2) - L2 * math.cos(th2 - th3)
            out[k, 12] = 1.0 if stance else 0.0
    j1 = -sum_xb
    return j1, j1 + w_e * sum_e, viol, x_b


@njit(cache=True, fastmath=FASTMATH)
def _costs_kernel(g, L1, L2, h, dt, n_steps, period_steps, width_steps, w_e):
    dummy = np.empty((0, 13))
    return _simulate(g, L1, L2, h, dt, n_steps, period_steps, width_steps, w_e, False, dummy)


@njit(cache=True, fastmath=FASTMATH, parallel=True)
def _batch_kernel(genomes, L1, L2, h, dt, n_steps, period_steps, width_steps, w_e):
    n = genomes.shape[0]
    res = np.empty((n, 4))
    dummy = np.empty((0, 13))
    for i in prange(n):
        j1, j2, viol, xbn = _simulate(
            genomes[i], L1, L2, h, dt, n_steps, period_steps, width_steps, w_e, False, dummy
        )
        res[i, 0] = j1
        res[i, 1] = j2
        res[i, 2] = viol
        res[i, 3] = xbn
    return res


# --------------------------------------------------------------------------
# Python wrappers
# --------------------------------------------------------------------------


def _settings(**kw):
    """Merge keyword settings with the defaults; return the kernel arguments."""
    unknown = set(kw) - set(DEFAULTS)
    if unknown:
        raise TypeError(f"unknown settings: {sorted(unknown)}")
    p = {**DEFAULTS, **kw}
    dt = float(p["dt"])
    n_steps = int(round(p["duration"] / dt))
    period = int(round(p["pulse_period"] / dt))
    width = int(round(p["pulse_width"] / dt))
    if n_steps < 1 or period < 1 or width < 0:
        raise ValueError("duration, pulse_period must be >= dt; width >= 0")
    return (
        float(p["L1"]),
        float(p["L2"]),
        float(p["h"]),
        dt,
        n_steps,
        period,
        width,
        float(p["w_E"]),
    )


def _genome(genome):
    g = np.ascontiguousarray(genome, dtype=np.float64)
    if g.shape != (12,):
        raise ValueError(f"genome must have 12 genes, got shape {g.shape}")
    return g


def rollout_summary(genome, **settings):
    """Return ``(J1, J2, violation, x_b(N))`` for one genome."""
    return _costs_kernel(_genome(genome), *_settings(**settings))


def rollout_costs(genome, **settings):
    """Return ``(J1, J2, violation)`` for one genome."""
    return rollout_summary(genome, **settings)[:3]


def rollout_trace(genome, **settings):
    """Return the trace as a dict ``column -> array`` over samples 0..N."""
    args = _settings(**settings)
    out = np.empty((args[4] + 1, len(TRACE_COLUMNS)))
    _simulate(_genome(genome), *args, True, out)
    return {name: out[:, i] for i, name in enumerate(TRACE_COLUMNS)}


def evaluate_batch(genomes, with_distance=False, **settings):
    """Evaluate genomes of shape ``(n, 12)`` in parallel with numba ``prange``.

    Returns ``(n, 3)`` columns ``J1, J2, violation`` (``(n, 4)`` with ``x_b(N)``
    appended when ``with_distance``).  The thread count is numba's
    (``NUMBA_NUM_THREADS`` or ``numba.set_num_threads``).
    """
    g = np.ascontiguousarray(genomes, dtype=np.float64)
    if g.ndim != 2 or g.shape[1] != 12:
        raise ValueError(f"genomes must be (n, 12), got {g.shape}")
    res = _batch_kernel(g, *_settings(**settings))
    return res if with_distance else res[:, :3]


def evaluate_one(genome):
    """``(J1, J2, violation, x_b(N))`` at the default settings.

    A module-level function so it can be sent to a ``multiprocessing.Pool``.
    """
    return tuple(float(x) for x in rollout_summary(genome))


def write_trace_csv(path, trace):
    """Write a trace (dict of columns) as CSV with a header line."""
    cols = np.column_stack([trace[c] for c in TRACE_COLUMNS])
    np.savetxt(path, cols, delimiter=",", header=",".join(TRACE_COLUMNS), comments="", fmt="%.17g")


def _main():
    import argparse
    import sys

    ap = argparse.ArgumentParser(description="Write the numba trace of one genome as CSV.")
    ap.add_argument("genes", nargs=12, type=float, help="12 genes, hip then knee")
    ap.add_argument("--out", default="-", help="CSV path (default: stdout)")
    a = ap.parse_args()
    genome = np.array(a.genes)
    write_trace_csv(sys.stdout if a.out == "-" else a.out, rollout_trace(genome))
    j1, j2, violation, x_b = rollout_summary(genome)
    print(f"J1={j1:.6f} J2={j2:.6f} violation={violation:.6f} x_b(N)={x_b:.6f}", file=sys.stderr)


if __name__ == "__main__":
    _main()
