"""cpgwalk.identify: the bench parameters of a mismatched mock bench recovered from its logs
(written by the CLI's `run --device mock --log`), the same fit as `cpgwalk identify`'s, and
bad input refused naming the argument."""

from __future__ import annotations

import json
import subprocess
import tomllib
from pathlib import Path

import pytest

import cpgwalk
from conftest import cli_binary, cli_has

# Softer and slower servos than the nominal bench's, at the Dynamixels' 1 ms frame.
TRUTH = "[servo]\nkp = 6.0\nno_load_speed = 3.0\nframe = 0.001\n"
PARAMS = ["servo.kp", "servo.no_load_speed"]
EVALUATIONS = 120


def mock_log(exe: Path, tmp: Path, name: str, duration: str, seed: str) -> Path:
    """A mock run of the example gait on the TRUTH bench with Dynamixels, logged."""
    gait = tmp / "gait.json"
    if not gait.exists():
        cpgwalk.save_gait(gait, cpgwalk.Genome.example())
    bench = tmp / "truth.toml"
    bench.write_text(TRUTH)
    log = tmp / f"{name}.mcap"
    out = subprocess.run(
        [exe, "run", "--device", "mock", "--protocol", "dynamixel", "--params", gait]
        + ["--bench", bench, "--duration", duration, "--seed", seed, "--log", log],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    return log


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    exe = cli_binary()
    if exe is None or not cli_has("identify"):
        pytest.skip("the cpgwalk CLI binary with `identify` is not built")
    tmp = tmp_path_factory.mktemp("identify")
    return exe, [mock_log(exe, tmp, "a", "2", "1"), mock_log(exe, tmp, "b", "2.5", "2")]


def test_recovers_the_mock_bench_as_the_cli_does(logs: tuple[Path, list[Path]]) -> None:
    exe, files = logs
    bench, report = cpgwalk.identify(
        files, params=PARAMS, evaluations=EVALUATIONS, seed=3, threads=2
    )
    fitted = tomllib.loads(bench)
    # The servos' gain and speed show in the noise-free angles directly.
    assert fitted["servo"]["kp"] == pytest.approx(6.0, rel=0.1)
    assert fitted["servo"]["no_load_speed"] == pytest.approx(3.0, rel=0.1)
    assert report["evaluations"] == EVALUATIONS
    assert report["cost_fitted"] < 0.2 * report["cost_start"]
    assert [p["name"] for p in report["params"]] == PARAMS
    assert [r["log"] for r in report["logs"]] == [str(f) for f in files]

    # The CLI with the same logs, parameters, budget, seed and threads fits the same bench.
    out_file = files[0].parent / "fitted.toml"
    args = [exe, "identify", "--quiet", "--params", ",".join(PARAMS), "--out", out_file]
    for f in files:
        args += ["--log", f]
    args += ["--evaluations", str(EVALUATIONS), "--seed", "3", "--threads", "2"]
    out = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    cli = tomllib.loads(out_file.read_text())
    assert cli == fitted
    cli_report = json.loads(out_file.with_suffix(".report.json").read_text())
    assert [p["fitted"] for p in cli_report["params"]] == [p["fitted"] for p in report["params"]]
    assert cli_report["cost_fitted"] == report["cost_fitted"]


def test_refuses_bad_input(logs: tuple[Path, list[Path]], tmp_path: Path) -> None:
    _, files = logs
    with pytest.raises(cpgwalk.InvalidParameterError, match="unknown parameter") as e:
        cpgwalk.identify(files, params=["servo.gain"])
    assert e.value.field == "params"
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.identify(files, evaluations=0)
    assert e.value.field == "evaluations"
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.identify([])
    assert e.value.field == "logs"
    with pytest.raises(OSError):
        cpgwalk.identify([tmp_path / "missing.mcap"])
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file")
    with pytest.raises(cpgwalk.InvalidParameterError, match="junk.mcap"):
        cpgwalk.identify([junk])
    with pytest.raises(cpgwalk.InvalidParameterError, match="servo.kp") as e:
        cpgwalk.identify(files, start="[servo]\nkp = -1.0\n")
    assert e.value.field == "servo.kp"
