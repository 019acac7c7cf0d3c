"""The gait problem shared by the DEAP and pycma benchmarks.

Objective: minimise J1 (``-sum x_b``) subject to ``theta2 > 0`` and ``theta3 > 0``
on the actual angles, at the spec's default settings, in the default search box.

Constraint handling (both optimisers): Deb's feasibility rules, realised as a
penalised scalar::

    f = J1                    if violation == 0   (feasible)
    f = PENALTY + violation   otherwise           (infeasible)

with ``PENALTY = 1e9``, far above any reachable J1 (``|J1| < 1e6`` for
any gait that stays on the rails for 10 s). Both tournament selection and CMA-ES
use only comparisons / ranks of f, so this ordering is exactly Deb's rules:
a feasible gait beats every infeasible one, two feasible gaits compare by J1,
two infeasible ones by their violation.  "Feasible" means ``violation == 0``
as the spec defines it (an angle exactly 0 counts as feasible).
Non-finite results (none seen in the box) get ``BAD = 1e18``.

Also here: the normalised [0, 1]^12 encoding used by pycma, the worker pool,
and the per-seed / summary reporting common to both scripts.
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
import os
import platform
import time

import numpy as np

import model_numba as m

PENALTY = 1e9
BAD = 1e18
LOG_GENES = np.array([False, False, True, True, False, False] * 2)  # tau_s, tau_m


def penalised(j1: float, viol: float) -> float:
    """Deb's feasibility rules as one scalar to minimise (see module doc)."""
    if not (math.isfinite(j1) and math.isfinite(viol)):
        return BAD
    return j1 if viol == 0.0 else PENALTY + viol


def fitness(genome) -> float:
    """Penalised J1 of a genome in physical units (picklable for pools)."""
    j1, _j2, viol, _xb = m.evaluate_one(np.asarray(genome, dtype=np.float64))
    return penalised(j1, viol)


def decode(u) -> np.ndarray:
    """Map a point of [0, 1]^12 to physical genes; tau_s and tau_m log-scaled."""
    u = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
    lo, hi = m.BOX_LO, m.BOX_HI
    lin = lo + u * (hi - lo)
    # log scale lo * (hi/lo)^u, only for genes with lo > 0 (the time constants)
    lo_l = np.where(LOG_GENES, lo, 1.0)
    hi_l = np.where(LOG_GENES, hi, 1.0)
    return np.where(LOG_GENES, lo_l * (hi_l / lo_l) ** u, lin)


def fitness_unit(u) -> float:
    """Penalised J1 of a normalised point (picklable for pools)."""
    return fitness(decode(u))


def _warm():
    # load (or compile) the JIT cache once per worker process
    m.evaluate_one(m.BOX_LO + 0.5 * (m.BOX_HI - m.BOX_LO))


def make_pool(processes: int):
    """A fork-based process pool whose workers have the model warmed up."""
    ctx = mp.get_context("fork")
    pool = ctx.Pool(processes, initializer=_warm)
    pool.map(abs, range(processes))  # wait for the workers to start
    return pool


def describe(genome, seed: int, wall: float, n_evals: int) -> dict:
    """Per-seed record of the best genome found."""
    j1, j2, viol, xbn = m.evaluate_one(np.asarray(genome, dtype=np.float64))
    return dict(
        seed=seed,
        best_J1=j1,
        distance=xbn,
        violation=viol,
        feasible=viol == 0.0,
        J2=j2,
        wall_s=wall,
        evaluations=n_evals,
        genome=[float(x) for x in genome],
    )


def summarise(runs: list[dict]) -> dict:
    """Median and spread (min, max, quartiles) of best J1 and distance."""
    out = {}
    for key in ("best_J1", "distance", "wall_s"):
        v = np.array([r[key] for r in runs], dtype=float)
        out[key] = dict(
            median=float(np.median(v)),
            min=float(v.min()),
            max=float(v.max()),
            q1=float(np.percentile(v, 25)),
            q3=float(np.percentile(v, 75)),
        )
    out["n_feasible"] = int(sum(r["feasible"] for r in runs))
    out["n_seeds"] = len(runs)
    return out


def print_run(r: dict) -> None:
    print(
        f"seed {r['seed']:3d}  best J1 {r['best_J1']:10.2f}  "
        f"x_b(N) {r['distance']:7.4f} m  violation {r['violation']:.3g}  "
        f"evals {r['evaluations']}  wall {r['wall_s']:6.2f} s",
        flush=True,
    )


def print_summary(s: dict) -> None:
    for key, unit in (("best_J1", ""), ("distance", " m"), ("wall_s", " s")):
        d = s[key]
        print(
            f"{key:9s} median {d['median']:10.4f}{unit}  "
            f"range [{d['min']:.4f}, {d['max']:.4f}]  "
            f"IQR [{d['q1']:.4f}, {d['q3']:.4f}]"
        )
    print(f"feasible: {s['n_feasible']}/{s['n_seeds']}")


def save_json(path: str, config: dict, runs: list[dict], summary: dict) -> None:
    env = dict(
        python=platform.python_version(),
        machine=platform.machine(),
        loadavg_at_end=os.getloadavg(),  # wall times suffer from other load
        timestamp=time.strftime("%Y-%m-%dT%H:%M:%S"),
    )
    with open(path, "w") as f:
        json.dump(dict(config=config, env=env, summary=summary, runs=runs), f, indent=1)
