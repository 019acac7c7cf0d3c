"""`cpgwalk transfer` on MuJoCo benches the model did not write (docs/transfer.md).

For each bench `i` (1..N) the parameters are drawn from the ranges below with the seed
`STUDY_SEED + i` (seeds the fitting code never sees: `transfer` fits with its own `--seed`):
a dynamics bench exported to MJCF (`cpgwalk export mjcf --bench`) and an effects file with
every effect of `python/cpgwalk/mujoco_bench` on. The MuJoCo bench serves it behind a
StandardFirmata board on a pty, in real time; `cpgwalk transfer` runs on it with the flags
given; the report's numbers are collected.

    python python/benchmarks/transfer_mujoco.py --cli target/ci/cpgwalk --benches 5 \\
        --out /tmp/transfer-study [-- extra transfer flags]

Prints one JSON object (also written to OUT/study.json) and a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
BENCH_PATH = str(REPO / "python" / "cpgwalk")

STUDY_SEED = 1000

#: The dynamics bench's parameters the MuJoCo bench gets (uniform in each range): the model's
#: nominal bench has kp 10, torque 1, no-load 6, carriage 0.6 kg, foot friction 0.8.
BENCH_RANGES = {
    ("servo", "kp"): (5.0, 12.0),
    ("servo", "torque_limit"): (0.7, 1.2),
    ("servo", "no_load_speed"): (4.0, 7.0),
    ("carriage", "mass"): (0.5, 0.8),
    ("contact", "friction"): (0.6, 0.9),
}

#: The effects (docs/mujoco-bench.md), every one on, uniform in each range.
EFFECT_RANGES = {
    ("servo", "latency_ms"): (2.0, 15.0),
    ("servo", "backlash_deg"): (0.5, 2.0),
    ("servo", "deadband_deg"): (0.1, 0.5),
    ("servo.hip", "zero_offset_deg"): (-2.0, 2.0),
    ("servo.knee", "zero_offset_deg"): (-2.0, 2.0),
    ("rail", "coulomb_n"): (0.1, 0.3),
    ("rail", "viscous_n_s_m"): (0.2, 1.0),
    ("ir", "noise_v"): (0.005, 0.02),
    ("ir", "latency_ms"): (0.0, 10.0),
    ("fsr", "noise_v"): (0.01, 0.03),
    ("fsr", "gain_drift_per_min"): (0.0, 0.1),
    ("fsr", "offset_drift_v_per_min"): (0.0, 0.02),
}

#: The host's calibration: the Sharp 0.6 m ahead of the carriage's rest, so the start is inside
#: the IR window with the data sheet's curve (the stock 0.7 m puts the start 7 mm outside).
CALIBRATION = "[rail]\nir_sensor_x_m = 0.6\n"


def draw(i: int) -> tuple[str, str, dict[str, float]]:
    """Bench `i`'s dynamics bench file, effects file and drawn values."""
    rng = np.random.default_rng(STUDY_SEED + i)
    drawn: dict[str, float] = {}
    tables: dict[str, dict[str, float | str]] = {}
    for (table, key), (lo, hi) in BENCH_RANGES.items():
        v = float(rng.uniform(lo, hi))
        tables.setdefault(table, {})[key] = v
        drawn[f"bench.{table}.{key}"] = v
    bench = "".join(
        f"[{t}]\n" + "".join(f"{k} = {v!r}\n" for k, v in kv.items()) for t, kv in tables.items()
    )
    effects_tables: dict[str, dict[str, float | str]] = {}
    for (table, key), (lo, hi) in EFFECT_RANGES.items():
        v = float(rng.uniform(lo, hi))
        effects_tables.setdefault(table, {})[key] = v
        drawn[f"effects.{table}.{key}"] = v
    rail = effects_tables["rail"]
    rail["static_n"] = float(rail["coulomb_n"]) * float(rng.uniform(1.2, 2.0))
    rail["stribeck_speed_m_s"] = 0.01
    drawn["effects.rail.static_n"] = float(rail["static_n"])
    effects_tables["ir"].update({"curve": "datasheet", "period_ms": 38.0})
    effects = "".join(
        f"[{t}]\n"
        + "".join(
            f"{k} = {json.dumps(v) if isinstance(v, str) else repr(v)}\n" for k, v in kv.items()
        )
        for t, kv in effects_tables.items()
    )
    return bench, effects, drawn


def run_bench(cli: str, i: int, out: Path, extra: list[str]) -> dict[str, object]:
    """One bench: its files, the MuJoCo bench on a pty, `cpgwalk transfer` on it."""
    d = out / f"bench-{i}"
    d.mkdir(parents=True, exist_ok=True)
    bench, effects, drawn = draw(i)
    (d / "bench.toml").write_text(bench)
    (d / "effects.toml").write_text(effects)
    (d / "calibration.toml").write_text(CALIBRATION)
    env = dict(os.environ)
    env["PYTHONPATH"] = BENCH_PATH + os.pathsep + env.get("PYTHONPATH", "")
    env["CPGWALK_CLI"] = cli
    started = time.monotonic()
    with (
        (d / "mujoco-bench.err").open("w") as err,
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "mujoco_bench",
                "--protocol",
                "firmata",
                "--bench",
                str(d / "bench.toml"),
                "--effects",
                str(d / "effects.toml"),
                "--calibration",
                str(d / "calibration.toml"),
                "--seed",
                str(STUDY_SEED + i),
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
            env=env,
        ) as served,
    ):
        try:
            assert served.stdout is not None
            device = served.stdout.readline().strip()
            if not device.startswith("/dev/"):
                raise RuntimeError((d / "mujoco-bench.err").read_text())
            run = subprocess.run(
                [
                    cli,
                    "transfer",
                    "--device",
                    device,
                    "--protocol",
                    "firmata",
                    "--calibration",
                    str(d / "calibration.toml"),
                    "--out",
                    str(d / "transfer"),
                    "--force",
                    *extra,
                ],
                capture_output=True,
                text=True,
                check=False,
            )
        finally:
            served.kill()
    (d / "transfer.out").write_text(run.stdout + run.stderr)
    result: dict[str, object] = {
        "bench": i,
        "drawn": drawn,
        "exit": run.returncode,
        "wall_s": time.monotonic() - started,
    }
    report_path = d / "transfer" / "report.json"
    if report_path.is_file():
        report = json.loads(report_path.read_text())
        before, after = report.get("best_probe") or {}, report.get("best") or {}
        rounds = report.get("rounds") or []
        result.update(
            trials=report["trials_used"],
            before_measured_m=before.get("measured_mean_m"),
            before_predicted_m=before.get("predicted_m"),
            before_kept=before.get("kept"),
            before_trial_predicted_m=before.get("predicted_trial_m"),
            after_source=after.get("source"),
            after_measured_m=after.get("measured_mean_m"),
            after_predicted_m=after.get("predicted_m"),
            after_kept=after.get("kept"),
            heldout_error=rounds[-1].get("heldout_error") if rounds else None,
            rounds=len(rounds),
        )
    return result


def table(results: list[dict[str, object]]) -> str:
    def f(x: object, pct: bool = False) -> str:
        if not isinstance(x, (int, float)):
            return "–"
        return f"{100 * x:.0f} %" if pct else f"{x:.3f}"

    lines = [
        "| bench | before: walked (predicted) m, kept | after: walked (predicted) m, kept "
        "| after / before | held-out error | trials | wall s |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in results:
        b, a = r.get("before_measured_m"), r.get("after_measured_m")
        ratio = a / b if isinstance(a, float) and isinstance(b, float) and b > 0 else None
        lines.append(
            f"| {r['bench']} | {f(b)} ({f(r.get('before_predicted_m'))}), "
            f"{f(r.get('before_kept'), True)} | {f(a)} ({f(r.get('after_predicted_m'))}), "
            f"{f(r.get('after_kept'), True)} | {f(ratio)} | "
            f"{f(r.get('heldout_error'), True)} | {r.get('trials', '–')} | "
            f"{f(r.get('wall_s'))} |"
        )
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--cli", default="cpgwalk")
    p.add_argument("--benches", type=int, default=5)
    p.add_argument("--first", type=int, default=1, help="the first bench's index")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("extra", nargs="*", help="flags passed on to `cpgwalk transfer` (after --)")
    args = p.parse_args()
    results = []
    for i in range(args.first, args.first + args.benches):
        r = run_bench(args.cli, i, args.out, args.extra)
        print(json.dumps(r), file=sys.stderr, flush=True)
        results.append(r)
    kept = [r["after_kept"] for r in results if isinstance(r.get("after_kept"), float)]
    summary = {
        "results": results,
        "after_kept_median": statistics.median(kept) if kept else None,
        "after_kept_worst": min(kept) if kept else None,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "study.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary))
    print(table(results))


if __name__ == "__main__":
    main()
