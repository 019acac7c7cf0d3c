"""Checks of the numba reference model against the spec's invariants.

Run: ``pytest python/benchmarks/test_model_numba.py``
"""

import math

import numpy as np
import pytest

import model_numba as m

L1 = L2 = 0.10
H = 0.18
N = 10_000


def _random_genomes(n, seed=12345):
    rng = np.random.default_rng(seed)
    return m.BOX_LO + rng.random((n, 12)) * (m.BOX_HI - m.BOX_LO)


GENOMES = _random_genomes(24)
# a hand-picked oscillating gait (both cells oscillate) to be sure many
# stance/flight alternations are exercised
WALKER = np.array([1.0, 0.6, 1.0, 0.1, 2.5, 6.0, 1.0, 0.6, 1.0, 0.1, 2.5, 6.0])


def _phases(stance):
    """Yield (start, stop) index ranges of runs of equal ``stance`` values."""
    edges = np.flatnonzero(np.diff(stance)) + 1
    bounds = np.concatenate(([0], edges, [len(stance)]))
    yield from zip(bounds[:-1], bounds[1:], strict=True)


@pytest.fixture(scope="module", params=range(len(GENOMES) + 1))
def trace(request):
    g = WALKER if request.param == len(GENOMES) else GENOMES[request.param]
    return g, m.rollout_trace(g)


def test_shape_and_time(trace):
    _, tr = trace
    assert set(tr) == set(m.TRACE_COLUMNS)
    assert all(len(v) == N + 1 for v in tr.values())
    assert tr["t"][-1] == pytest.approx(10.0, abs=1e-12)


def test_foot_never_below_ground(trace):
    _, tr = trace
    assert tr["y_foot"].min() >= -1e-9


def test_stance_follows_commanded_reach(trace):
    _, tr = trace
    reach = L1 * np.cos(tr["theta2_cmd"]) + L2 * np.cos(tr["theta2_cmd"] - tr["theta3_cmd"])
    assert np.array_equal(tr["stance"] == 1.0, reach >= H)


def test_foot_fixed_on_ground_in_each_stance(trace):
    _, tr = trace
    st = tr["stance"] == 1.0
    for a, b in _phases(st):
        if st[a]:
            xf = tr["x_foot"][a:b]
            assert np.ptp(xf) <= 1e-9
            assert np.abs(tr["y_foot"][a:b]).max() <= 1e-9


def test_body_still_in_flight(trace):
    _, tr = trace
    st = tr["stance"] == 1.0
    xb = tr["x_b"]
    for a, b in _phases(st):
        if not st[a]:
            # the lift-off sample keeps the body where it was (a > 0)
            ref = xb[a - 1] if a > 0 else 0.0
            assert np.all(xb[a:b] == ref)


def test_body_does_not_move_at_touchdown(trace):
    _, tr = trace
    st = tr["stance"] == 1.0
    td = np.flatnonzero(st[1:] & ~st[:-1]) + 1
    assert np.all(np.abs(tr["x_b"][td] - tr["x_b"][td - 1]) <= 1e-12)


def test_actual_equals_commanded(trace):
    _, tr = trace
    st = tr["stance"] == 1.0
    assert np.array_equal(tr["theta2"][~st], tr["theta2_cmd"][~st])
    assert np.array_equal(tr["theta3"][~st], tr["theta3_cmd"][~st])
    assert np.array_equal(tr["theta3"][st], tr["theta3_cmd"][st])
    assert np.array_equal(tr["theta2_cmd"], tr["V2"])
    assert np.array_equal(tr["theta3_cmd"], tr["V3"])


def test_costs_match_trace(trace):
    g, tr = trace
    j1, j2, viol = m.rollout_costs(g)
    th2, th3, xb = tr["theta2"][1:], tr["theta3"][1:], tr["x_b"][1:]
    assert j1 == pytest.approx(-xb.sum(), rel=1e-12, abs=1e-9)
    assert j2 == pytest.approx(-xb.sum() + (th2**2 + th3**2).sum(), rel=1e-12, abs=1e-9)
    exp_v = np.maximum(0, -th2).sum() + np.maximum(0, -th3).sum()
    assert viol == pytest.approx(exp_v, rel=1e-12, abs=1e-12)


def test_k0_touchdown():
    tr = m.rollout_trace(GENOMES[0])
    x_c = math.sqrt((L1 + L2) ** 2 - H**2)
    assert tr["stance"][0] == 1.0
    assert tr["x_b"][0] == 0.0
    assert tr["theta2"][0] == pytest.approx(math.atan2(x_c, H), abs=1e-15)
    assert tr["theta3"][0] == 0.0
    assert tr["x_foot"][0] == pytest.approx(x_c, abs=1e-15)
    assert tr["y_foot"][0] == pytest.approx(0.0, abs=1e-15)


def test_walker_alternates_phases():
    tr = m.rollout_trace(WALKER)
    n_touchdowns = np.count_nonzero(np.diff(tr["stance"]) == 1.0)
    assert n_touchdowns >= 5


def test_pulse_by_step_counting():
    """Linear cell (sigma_f = sigma_s = 0): tau_m dV/dt = -V + I, q = 0.

    The pulse is on for steps 0..99 of each 1000, so V(100) = A (1 - e^{-0.1/tau_m})
    and V decays afterwards; RK4 at 1 ms matches the exact solution to ~1e-12.
    """
    a, tau_m = 1.2, 0.2
    g = np.array([a, 0.5, 1.0, tau_m, 0.0, 0.0] * 2)
    v = m.rollout_trace(g)["V2"]
    t = np.arange(N + 1) * 1e-3
    # exact piecewise solution with the pulse on during [n, n + 0.1) seconds
    exact = np.empty_like(t)
    vk = 0.0
    for k in range(N + 1):
        exact[k] = vk
        high = (k % 1000) < 100
        vk = (a if high else 0.0) + (vk - (a if high else 0.0)) * math.exp(-1e-3 / tau_m)
    assert np.abs(v - exact).max() < 1e-10
    assert v[100] == pytest.approx(a * (1 - math.exp(-0.1 / tau_m)), abs=1e-10)


def test_batch_matches_single():
    res = m.evaluate_batch(GENOMES, with_distance=True)
    for g, row in zip(GENOMES, res, strict=True):
        assert np.array_equal(row, np.array(m.rollout_summary(g)))
    assert m.evaluate_batch(GENOMES).shape == (len(GENOMES), 3)


def test_settings_are_used():
    g = WALKER
    short = m.rollout_trace(g, duration=1.0)
    assert len(short["t"]) == 1001
    full = m.rollout_trace(g)
    assert np.array_equal(short["x_b"], full["x_b"][:1001])
    j1, j2, _ = m.rollout_costs(g, w_E=0.0)
    assert j1 == j2
    with pytest.raises(TypeError):
        m.rollout_costs(g, bogus=1)


@pytest.mark.parametrize("idx", [0, 3, 11, 16])
def test_rk4_converged(idx):
    """RK4 at 1 ms agrees with RK4 at 0.1 ms (pulse edges still on steps)."""
    g = GENOMES[idx].copy()
    g[[3, 9]] = np.maximum(g[[3, 9]], 0.1)  # spec's accuracy claim is for tau_m >= 0.1
    coarse = m.rollout_trace(g, duration=3.0)
    fine = m.rollout_trace(g, duration=3.0, dt=1e-4)
    for col in ("V2", "q2", "V3", "q3"):
        assert np.abs(coarse[col] - fine[col][::10]).max() < 1e-7
