"""``python -m cpgwalk.mujoco_bench``: the MuJoCo bench on a pseudo-terminal.

    python -m cpgwalk.mujoco_bench --protocol firmata|dynamixel [--mjcf export|bench|FILE]
        [--bench FILE] [--effects FILE] [--calibration FILE] [--seed N] [--duration S]

Prints the device path on its first stdout line, then serves until killed; ``silent S`` on
stdin stops answering for S seconds, ``bench FILE`` goes on with that bench file's export
(``cpgwalk export mjcf --bench FILE``) from now on. Bad input (an unreadable or invalid
file, a bad value) exits with status 2 and a message naming what was wrong.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

from .calibration import CalibrationError, load_calibration
from .effects import EffectsError, load_effects

BENCH_XML = Path(__file__).resolve().parent / "bench.xml"


class BadInput(ValueError):
    """A command-line value the bench cannot use."""


def exported_mjcf(bench: Path | None) -> str:
    """The MJCF that ``cpgwalk export mjcf [--bench FILE]`` writes (the CLI from
    $CPGWALK_CLI, else from PATH)."""
    exe = os.environ.get("CPGWALK_CLI") or shutil.which("cpgwalk")
    if not exe:
        raise BadInput(
            "--mjcf export runs `cpgwalk export mjcf`, but no cpgwalk CLI was found: put it on "
            "PATH, set CPGWALK_CLI, or give --mjcf bench (the hand-written bench) or --mjcf FILE"
        )
    cmd = [exe, "export", "mjcf", *(["--bench", str(bench)] if bench else [])]
    run = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if run.returncode != 0 or "<mujoco" not in run.stdout:
        raise BadInput(f"`{exe} export mjcf` failed: {run.stderr.strip() or run.stdout[:200]}")
    return run.stdout


def mjcf_text(choice: str, bench: Path | None) -> str:
    """The MJCF `--mjcf` names (exported with `bench`, which only an export takes)."""
    if choice == "export":
        return exported_mjcf(bench)
    if bench is not None:
        raise BadInput("--bench is the bench file of --mjcf export; drop it or --mjcf")
    path = BENCH_XML if choice == "bench" else Path(choice)
    try:
        return path.read_text(encoding="utf-8")
    except OSError as e:
        raise BadInput(f"--mjcf {choice}: {e.strerror}") from e


def arguments(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="python -m cpgwalk.mujoco_bench",
        description="A MuJoCo bench behind a StandardFirmata board or a Dynamixel bus on a pty.",
    )
    p.add_argument("--protocol", choices=("firmata", "dynamixel"), required=True)
    p.add_argument(
        "--mjcf",
        default="export",
        help="export (cpgwalk export mjcf, the default), bench (bench.xml) or a file",
    )
    p.add_argument(
        "--bench", type=Path, help="with --mjcf export: the dynamics bench file to export"
    )
    p.add_argument("--effects", type=Path, help="effects TOML (docs/mujoco-bench.md)")
    p.add_argument("--calibration", type=Path, help="the host's calibration TOML")
    p.add_argument("--seed", type=int, default=0, help="seed of noise and frame phases")
    p.add_argument("--duration", type=float, help="exit after this many seconds")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = arguments(argv)
    try:
        from .plant import Plant, PlantError
        from .server import serve
    except ImportError as e:  # pragma: no cover
        print(f"mujoco_bench: {e}", file=sys.stderr)
        return 2
    try:
        if args.duration is not None and not args.duration > 0:
            raise BadInput(f"--duration {args.duration} must be a positive number of seconds")
        if args.seed < 0:
            raise BadInput(f"--seed {args.seed} must be non-negative")
        cal = load_calibration(args.calibration)
        effects = load_effects(args.effects)
        plant = Plant(mjcf_text(args.mjcf, args.bench), cal, effects, args.protocol, args.seed)
    except (BadInput, CalibrationError, EffectsError, PlantError) as e:
        print(f"mujoco_bench: {e}", file=sys.stderr)
        return 2
    serve(plant, args.protocol, cal, args.duration, lambda path: exported_mjcf(Path(path)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
