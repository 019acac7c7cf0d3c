"""``python -m cpgwalk.mujoco_bench.measure``: how far a gait walks on the MuJoCo bench,
through ``cpgwalk run`` over the wire, against what ``cpgwalk simulate`` predicts.

    python -m cpgwalk.mujoco_bench.measure --params GAIT.json [--duration 3] [--repeats 3]
        [--protocol firmata] [--mjcf export|bench|FILE] [--effects FILE] [--calibration FILE]
        [--stuck-after S] [--cli PATH]

Each repeat starts a fresh bench (seed 1, 2, …: another servo-frame phase and noise), runs
``cpgwalk run --duration D --log`` on its pty and takes the distance from the log (see
:func:`walk_distance`); a run that fails is listed with its error. The prediction is
``cpgwalk simulate --model dynamic --duration D``'s ``x_b`` at the end minus at the start.
Prints one JSON object.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path


def walk_distance(log: Path) -> float:
    """The body's travel over the walk in a ``cpgwalk run`` log (m): the mean IR position of
    the last ten walk samples (0.1 s at 100 Hz) minus that of the first ten, so that a noisy
    IR does not make the distance."""
    from mcap.reader import make_reader

    with log.open("rb") as f:
        xs = [
            json.loads(m.data)["x_body_m"]
            for _, _, m in make_reader(f).iter_messages(["/bench/sample"])
            if b'"mode":"walk"' in m.data
        ]
    n = min(10, len(xs))
    return float(sum(xs[-n:]) / n - sum(xs[:n]) / n)


def predicted(cli: str, params: Path, duration: float) -> float:
    """``cpgwalk simulate --model dynamic``'s distance over `duration` (m)."""
    out = subprocess.run(
        [
            cli,
            "simulate",
            "--model",
            "dynamic",
            "--params",
            str(params),
            "--duration",
            str(duration),
            "--csv",
            "-",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    return float(rows[-1]["x_b"]) - float(rows[0]["x_b"])


def measured(args: argparse.Namespace, seed: int, workdir: Path) -> float | str:
    """One run of the gait on a fresh bench: the distance (m), or why the run failed."""
    cmd = [
        sys.executable,
        "-m",
        __package__ or "mujoco_bench",
        "--protocol",
        args.protocol,
        "--mjcf",
        args.mjcf,
        "--seed",
        str(seed),
    ]
    if args.effects:
        cmd += ["--effects", str(args.effects)]
    if args.calibration:
        cmd += ["--calibration", str(args.calibration)]
    env = dict(os.environ, CPGWALK_CLI=args.cli)
    log = workdir / f"run{seed}.mcap"
    with subprocess.Popen(
        cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env
    ) as bench:
        try:
            assert bench.stdout is not None
            device = bench.stdout.readline().strip()
            if not device.startswith("/dev/"):
                raise RuntimeError("the bench did not start")
            run_cmd = [
                args.cli,
                "run",
                "--device",
                device,
                "--protocol",
                args.protocol,
                "--params",
                str(args.params),
                "--duration",
                str(args.duration),
                "--log",
                str(log),
            ]
            if args.calibration:
                run_cmd += ["--calibration", str(args.calibration)]
            if args.stuck_after is not None:
                run_cmd += ["--stuck-after", str(args.stuck_after)]
            run = subprocess.run(
                run_cmd,
                capture_output=True,
                text=True,
                timeout=120 + 2 * args.duration,
                check=False,
            )
        finally:
            bench.kill()
    if run.returncode != 0:
        lines = (run.stderr or run.stdout).strip().splitlines()
        return f"exit {run.returncode}: {lines[-1] if lines else ''}"
    return walk_distance(log)


def main() -> int:
    p = argparse.ArgumentParser(prog="python -m cpgwalk.mujoco_bench.measure")
    p.add_argument("--params", type=Path, required=True)
    p.add_argument("--duration", type=float, default=3.0)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--protocol", choices=("firmata", "dynamixel"), default="firmata")
    p.add_argument("--mjcf", default="export")
    p.add_argument("--effects", type=Path)
    p.add_argument("--calibration", type=Path, help="the calibration of bench and host")
    p.add_argument("--stuck-after", type=float, help="passed to cpgwalk run")
    p.add_argument("--cli", default=os.environ.get("CPGWALK_CLI") or shutil.which("cpgwalk"))
    args = p.parse_args()
    if not args.cli:
        print("measure: no cpgwalk CLI (give --cli or put it on PATH)", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        runs = [measured(args, seed, Path(tmp)) for seed in range(1, args.repeats + 1)]
    prediction = predicted(args.cli, args.params, args.duration)
    distances = [r for r in runs if isinstance(r, float)]
    median = statistics.median(distances) if distances else float("nan")
    print(
        json.dumps(
            {
                "params": str(args.params),
                "protocol": args.protocol,
                "mjcf": args.mjcf,
                "effects": str(args.effects) if args.effects else None,
                "duration_s": args.duration,
                "predicted_m": round(prediction, 4),
                "measured_m": [round(r, 4) if isinstance(r, float) else r for r in runs],
                "median_m": round(median, 4),
                "kept": round(median / prediction, 3) if prediction and distances else None,
                "stuck_after": args.stuck_after,
                "calibration": str(args.calibration) if args.calibration else None,
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
