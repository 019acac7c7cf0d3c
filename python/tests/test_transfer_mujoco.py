"""`cpgwalk transfer` on a bench the model did not write, at a short budget: the MuJoCo bench
(python/cpgwalk/mujoco_bench) with every effect on, behind a StandardFirmata board on a pty,
in real time. The full study is python/benchmarks/transfer_mujoco.py (docs/transfer.md)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib.util import find_spec
from pathlib import Path

import pytest

from conftest import PYTHON_DIR, cli_binary, cli_has

EFFECTS = PYTHON_DIR / "cpgwalk" / "mujoco_bench" / "effects-example.toml"

pytestmark = [
    pytest.mark.skipif(find_spec("mujoco") is None, reason="mujoco is not installed"),
    pytest.mark.skipif(not cli_has("transfer"), reason="the CLI is not built with `transfer`"),
]


def test_transfer_on_the_mujoco_bench_probes_fits_and_validates(
    tmp_path: Path,
) -> None:
    exe = cli_binary()
    assert exe is not None
    # The Sharp 0.6 m ahead of the carriage's rest: inside its window with the data sheet's
    # curve, which the effects file turns on.
    calibration = tmp_path / "calibration.toml"
    calibration.write_text("[rail]\nir_sensor_x_m = 0.6\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = str(PYTHON_DIR / "cpgwalk") + os.pathsep + env.get("PYTHONPATH", "")
    env["CPGWALK_CLI"] = str(exe)
    out = tmp_path / "transfer"
    with (
        (tmp_path / "bench.err").open("w") as err,
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "mujoco_bench",
                "--protocol",
                "firmata",
                "--effects",
                str(EFFECTS),
                "--calibration",
                str(calibration),
                "--seed",
                "7",
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
            env=env,
        ) as bench,
    ):
        try:
            assert bench.stdout is not None
            device = bench.stdout.readline().strip()
            assert device.startswith("/dev/"), (tmp_path / "bench.err").read_text()
            run = subprocess.run(
                [
                    exe,
                    "transfer",
                    "--device",
                    device,
                    "--protocol",
                    "firmata",
                    "--calibration",
                    str(calibration),
                    "--trials",
                    "6",
                    "--pop",
                    "20",
                    "--generations",
                    "20",
                    "--benches",
                    "2",
                    "--identify-evaluations",
                    "100",
                    "--seed",
                    "1",
                    "--threads",
                    "2",
                    "--out",
                    str(out),
                ],
                capture_output=True,
                text=True,
                timeout=900,
                check=False,
            )
        finally:
            bench.kill()
    assert run.returncode == 0, run.stdout + run.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["trials_used"] == 6
    assert [t["purpose"] for t in report["trials"][:4]] == ["probe"] * 4
    assert report["rounds"], run.stdout
    # The fit explains the probes' logs better than the start bench does.
    fit = report["rounds"][0]["fit"]
    assert fit["cost_fitted"] < fit["cost_start"], fit
    # The probes are predicted twice: by the model's rollout and by a mock trial.
    probe = report["best_probe"]
    assert probe["predicted_m"] is not None and probe["predicted_trial_m"] is not None
    # Every trial's log is there, and the result is a gait file on the identified bench.
    assert all((out / "trials" / f"{i:04}.mcap").is_file() for i in range(6))
    gait = json.loads((out / "best.json").read_text())
    assert gait["settings"]["model"] == "dynamic" and gait["settings"]["duration"] == 3.0
