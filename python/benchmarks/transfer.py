"""The transfer table of docs/dynamics.md: gaits evolved on the kinematic model and on the
dynamic model (the CLI's standard job, ``cpgwalk evolve --model M --pop 50 --threads 2``,
seeds 1-5) and the reproduction's best gaits, each walked 10 s in the kinematic model, the
dynamic model and MuJoCo (the exported bench, ``cpgwalk export mjcf``, fed the gait's CPG
commands); and the figures of the best dynamic gait.

    python python/benchmarks/transfer.py [--seeds 5] [--out docs/dynamics]

Needs the built CLI (target/ci or target/release), the ``cpgwalk`` package and ``mujoco``.
Writes ``transfer.json`` and the figures into ``--out`` and prints the Markdown table.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import tempfile
from pathlib import Path

import mujoco
import numpy as np

import cpgwalk
from cpgwalk import _cpgwalk as c

REPO = Path(__file__).resolve().parents[2]


def cli() -> Path:
    for profile in ("ci", "release"):
        exe = REPO / "target" / profile / "cpgwalk"
        if exe.is_file():
            return exe
    raise SystemExit("build the CLI first: cargo build --profile ci -p cpgwalk")


def mujoco_distance(commands: np.ndarray) -> float:
    """MuJoCo on the exported nominal bench, from the start pose, commands latched every
    20 ms (the servo frame)."""
    m = mujoco.MjModel.from_xml_string(c.dynamics_export_mjcf(None))
    d = mujoco.MjData(m)
    d.qpos[:] = [0.0, math.acos(0.9), 0.0]
    for k, u in enumerate(commands):
        if k % 20 == 0:
            d.ctrl[:] = u
        mujoco.mj_step(m, d)
    return float(d.qpos[0])


def row(name: str, genome: cpgwalk.Genome) -> dict[str, object]:
    kinematic = cpgwalk.simulate(genome)
    dynamic = cpgwalk.simulate(genome, cpgwalk.Settings(model="dynamic"))
    commands = np.stack([dynamic["theta2_cmd"][1:], dynamic["theta3_cmd"][1:]], axis=1)
    rate = float(np.abs(np.diff(commands, axis=0)).max() / 1e-3)
    theirs = mujoco_distance(commands)
    ours = dynamic.costs.distance
    return {
        "gait": name,
        "kinematic_m": kinematic.costs.distance,
        "kinematic_feasible": kinematic.costs.feasible,
        "dynamic_m": ours,
        "dynamic_feasible": dynamic.costs.feasible,
        "mujoco_m": theirs,
        "dynamic_within_mujoco": abs(ours - theirs) <= 0.2 * abs(theirs) + 0.05,
        "max_command_rate": rate,
    }


def evolve(model: str, seed: int, out: Path) -> cpgwalk.Gait:
    run = out / f"{model}-{seed}"
    subprocess.run(
        [cli(), "evolve", "--model", model, "--pop", "50", "--threads", "2"]
        + ["--seed", str(seed), "--out", run, "-q"],
        check=True,
    )
    return cpgwalk.load_gait(run / "best.json")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "dynamics")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    best_dynamic: tuple[float, cpgwalk.Gait] | None = None
    with tempfile.TemporaryDirectory() as tmp:
        for model in ("kinematic", "dynamic"):
            for seed in range(1, args.seeds + 1):
                gait = evolve(model, seed, Path(tmp))
                rows.append(row(f"{model} seed {seed}", gait.genome))
                d = rows[-1]["dynamic_m"]
                if model == "dynamic" and (best_dynamic is None or d > best_dynamic[0]):
                    best_dynamic = (float(d), gait)
    for name in ("exp1_best", "exp2_best", "exp3_best"):
        gait = cpgwalk.load_gait(REPO / "docs" / "reproduction" / f"{name}.json")
        rows.append(row(f"docs/reproduction/{name}.json", gait.genome))
    rows.append(row("Genome.example()", cpgwalk.Genome.example()))
    (args.out / "transfer.json").write_text(json.dumps(rows, indent=1) + "\n")
    print(
        "| gait | kinematic (m) | dynamic (m) | MuJoCo (m) | dynamic within MuJoCo "
        "| max command rate (rad/s) |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for r in rows:
        feas = lambda ok: "" if ok else " (infeasible)"  # noqa: E731
        print(
            f"| {r['gait']} | {r['kinematic_m']:.3f}{feas(r['kinematic_feasible'])} | "
            f"{r['dynamic_m']:.3f}{feas(r['dynamic_feasible'])} | {r['mujoco_m']:.3f} | "
            f"{'yes' if r['dynamic_within_mujoco'] else 'no'} | {r['max_command_rate']:.1f} |"
        )
    from cpgwalk import plot

    assert best_dynamic is not None
    gait = best_dynamic[1]
    trace = cpgwalk.simulate(gait.genome, gait.settings)
    plot.dynamics(trace, every=0.04, start=4.0, end=6.0).savefig(
        args.out / "best_dynamic.png", dpi=110
    )
    kin = cpgwalk.load_gait(REPO / "docs" / "reproduction" / "exp2_best.json")
    trace = cpgwalk.simulate(kin.genome, cpgwalk.Settings(model="dynamic"))
    plot.dynamics(trace, every=0.04, start=4.0, end=6.0).savefig(
        args.out / "exp2_best_dynamic.png", dpi=110
    )
    print(f"figures and transfer.json in {args.out}")


if __name__ == "__main__":
    main()
