"""The batched dynamic rollout beside MuJoCo's `rollout`, one thread each, in one run.

Times, alternately and ``--repeats`` times each:

  (a) MuJoCo's ``mujoco.rollout.rollout`` (one MjData: one thread, the calling one) on the
      model ``dynamics_export_mjcf()`` exports for ``Bench::NOMINAL``, at its 1 ms step, 10 s
      (10 000 steps), a batch of ``--batch`` rollouts with every control given at once and
      the model, data and output arrays reused; ms per rollout = the call's wall time / batch;
  (b) cpgwalk's kinetic model (``crates/dynamics``), one thread, 1 ms × 8 substeps, through
      the ``throughput`` example binary: ms per 10 s rollout per lane for every kernel it has
      (the scalar ``f64`` and each lane type), each the best of its own repeats.

The references are those of the ``throughput`` example for both: rollout ``i`` commands
``θ2 = 0.1 i + 0.45 + 0.3 sin(2π t)``, ``θ3 = 0.1 i + 0.5 + 0.5 sin(2π t + 1.5)`` (t in s),
which the servos latch every 20 ms (MuJoCo is given the latched values at every step).
Prints each figure's best (and median), MuJoCo's best over each kernel's best, and the load
average before and after.

Build the binary first (from the repository root), then run from this folder with the
package's venv (``bash python/run-tests.sh`` makes it; it has cpgwalk and mujoco)::

    cargo build -p cpgwalk-dynamics --profile ci --example throughput
    ../.venv/bin/python dynamics_speed.py --repeats 7 --json results/dynamics_speed.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import time
from pathlib import Path

import mujoco
import mujoco.rollout
import numpy as np

from cpgwalk import _cpgwalk as c

REPO = Path(__file__).resolve().parents[2]
STEPS = 10_000
DT = 1e-3
FRAME_STEPS = 20  # the servo frame, 20 ms, in 1 ms steps


def default_binary() -> Path:
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "ci" / "examples" / "throughput"


def commands(batch: int) -> np.ndarray:
    """(batch, STEPS, 2): the throughput example's references, latched every frame."""
    k = np.arange(STEPS)
    latched = (k // FRAME_STEPS) * FRAME_STEPS
    w = latched * DT * 2.0 * math.pi
    phase = 0.1 * np.arange(batch)[:, None]
    hip = phase + (0.45 + 0.3 * np.sin(w))[None, :]
    knee = phase + (0.5 + 0.5 * np.sin(w + 1.5))[None, :]
    return np.ascontiguousarray(np.stack([hip, knee], axis=2))


class MujocoRollout:
    """The exported model, its data, the initial state and the output buffer, made once."""

    def __init__(self, batch: int) -> None:
        self.model = mujoco.MjModel.from_xml_string(c.dynamics_export_mjcf(None))
        assert abs(self.model.opt.timestep - DT) < 1e-15, self.model.opt.timestep
        self.data = mujoco.MjData(self.model)
        # The start pose of the Rust model: straight leg, foot on the ground.
        self.data.qpos[:] = [0.0, math.acos(0.9), 0.0]
        mujoco.mj_forward(self.model, self.data)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        self.initial = np.tile(state, (batch, 1))
        self.control = commands(batch)
        self.state = np.empty((batch, STEPS, state.size))
        self.batch = batch
        # skip_checks wants every argument in its final form: a model per rollout, a list
        # of data (one: one thread), contiguous float64 arrays.
        self.models = [self.model] * batch
        self.datas = [self.data]

    def run(self) -> float:
        """Seconds per 10 s rollout (wall time of one call / batch)."""
        started = time.perf_counter()
        mujoco.rollout.rollout(
            self.models,
            self.datas,
            self.initial,
            self.control,
            skip_checks=True,
            nstep=STEPS,
            state=self.state,
        )
        return (time.perf_counter() - started) / self.batch

    def distances(self) -> np.ndarray:
        return self.state[:, -1, 1]  # FULLPHYSICS: time, then qpos (x_b first)


def ours(binary: Path, repeats: int) -> dict[str, float]:
    """ms per 10 s rollout per lane of each kernel: one run of the binary."""
    out = subprocess.run(
        [str(binary), str(repeats)], check=True, capture_output=True, text=True
    ).stdout
    figures = {}
    for line in out.splitlines()[1:]:
        name, value, unit, *_ = line.split()  # "avx512-x8     0.850 ms"
        assert unit == "ms", line
        figures[name] = float(value)
    return figures


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="alternating rounds")
    ap.add_argument("--batch", type=int, default=8, help="MuJoCo rollouts per call")
    ap.add_argument("--inner", type=int, default=5, help="binary's own repeats per round")
    ap.add_argument("--throughput", type=Path, default=default_binary())
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    if not a.throughput.exists():
        raise SystemExit(
            f"{a.throughput} not found: cargo build -p cpgwalk-dynamics --profile ci "
            "--example throughput (or pass --throughput)"
        )

    load_before = load()
    mj = MujocoRollout(a.batch)
    mj.run()  # warm-up
    theirs: list[float] = []
    kernels: dict[str, list[float]] = {}
    for _ in range(a.repeats):
        theirs.append(1e3 * mj.run())
        for name, ms in ours(a.throughput, a.inner).items():
            kernels.setdefault(name, []).append(ms)
    load_after = load()

    best_mj = min(theirs)
    print(f"load average before {load_before}, after {load_after}; {os.cpu_count()} CPUs")
    print(
        f"MuJoCo {mujoco.__version__} rollout, 1 thread, 1 ms step, batch {a.batch}: "
        f"best {best_mj:.3f} ms, median {statistics.median(theirs):.3f} ms per 10 s rollout"
    )
    print("cpgwalk dynamics, 1 thread, 1 ms x 8 substeps, ms per 10 s rollout per lane:")
    print(f"  {'kernel':<12} {'best':>8} {'median':>8} {'MuJoCo/ours':>12}")
    rows = {}
    for name, ms in kernels.items():
        best = min(ms)
        rows[name] = {"best_ms": best, "median_ms": statistics.median(ms), "runs_ms": ms}
        print(f"  {name:<12} {best:8.3f} {statistics.median(ms):8.3f} {best_mj / best:11.1f}x")
    fastest = min(rows, key=lambda n: rows[n]["best_ms"])
    ratio = best_mj / rows[fastest]["best_ms"]
    print(f"fastest kernel {fastest}: {ratio:.1f}x faster than MuJoCo's rollout")
    print(f"MuJoCo's 10 s distances (m), rollouts 0..{a.batch - 1}: {np.round(mj.distances(), 3)}")

    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(
            json.dumps(
                {
                    "date": time.strftime("%Y-%m-%d"),
                    "machine": platform.processor() or platform.machine(),
                    "cpus": os.cpu_count(),
                    "load_average_before": load_before,
                    "load_average_after": load_after,
                    "mujoco": {
                        "version": mujoco.__version__,
                        "batch": a.batch,
                        "best_ms": best_mj,
                        "median_ms": statistics.median(theirs),
                        "runs_ms": theirs,
                    },
                    "cpgwalk": rows,
                    "fastest": fastest,
                    "ratio": ratio,
                },
                indent=2,
            )
            + "\n"
        )


if __name__ == "__main__":
    main()
