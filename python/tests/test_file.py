"""Gait files through gait::file: the CLI's format, its errors, OSError for files."""

from __future__ import annotations

import errno
import json
import subprocess

import pytest

import cpgwalk
from conftest import cli_binary, cli_has

HIP = dict(A=0.9, A_f=0.35, tau_s=0.6, tau_m=0.12, sigma_f=1.6, sigma_s=4.0)
KNEE = dict(A=1.2, A_f=0.45, tau_s=0.5, tau_m=0.1, sigma_f=2.2, sigma_s=6.0)


def test_save_and_load_round_trip(tmp_path) -> None:
    path = tmp_path / "gait.json"
    genome = cpgwalk.Genome(hip=dict(HIP, A=0.1 + 0.2), knee=KNEE)  # 0.30000000000000004
    settings = cpgwalk.Settings(duration=2.0, energy_weight=0.5)
    costs = cpgwalk.simulate(genome, settings).costs
    cpgwalk.save_gait(path, genome, settings, costs=costs, provenance={"seed": 7, "cost": "j1"})
    gait = cpgwalk.load_gait(path)
    assert gait.genome == genome and gait.settings == settings and gait.costs == costs
    assert gait.provenance == {"seed": 7, "cost": "j1"}
    assert gait.simulate().costs == costs
    doc = json.loads(path.read_text())
    assert doc["genome"]["hip"]["A"] == 0.30000000000000004
    assert doc["settings"]["leg"] == {"l1": 0.1, "l2": 0.1, "hip_height": 0.18}
    assert path.read_text() == gait.to_json()


def test_missing_file_is_an_os_error(tmp_path) -> None:
    path = tmp_path / "nope.json"
    with pytest.raises(OSError) as e:
        cpgwalk.load_gait(path)
    assert isinstance(e.value, cpgwalk.GaitIOError)
    assert e.value.errno == errno.ENOENT and e.value.filename == str(path)
    with pytest.raises(OSError):
        cpgwalk.save_gait(tmp_path / "no" / "dir.json", cpgwalk.Genome.example())


def test_malformed_json_names_line_and_column(tmp_path) -> None:
    path = tmp_path / "bad.json"
    path.write_text('{\n  "genome": {\n    "hip": {"A": 0.9,,}\n')
    with pytest.raises(
        ValueError, match=r"bad\.json: line 3, column 22: key must be a string"
    ) as e:
        cpgwalk.load_gait(path)
    assert isinstance(e.value, cpgwalk.GaitFileError)
    assert (e.value.line, e.value.column) == (3, 22)
    assert e.value.path == str(path)


def test_wrong_shape_names_the_key() -> None:
    text = json.dumps({"genome": {"hip": HIP, "knee": KNEE}, "settings": {"speed": 1}})
    with pytest.raises(cpgwalk.GaitFileError, match=r"^line 1, column \d+: unknown field `speed`"):
        cpgwalk.Gait.from_json(text)
    text = json.dumps({"genome": {"hip": HIP, "knee": {k: v for k, v in KNEE.items() if k != "A"}}})
    with pytest.raises(cpgwalk.GaitFileError, match=r"knee.A is missing \(a rowat-selverston CPG"):
        cpgwalk.Gait.from_json(text)


def test_invalid_value_message_is_the_rust_one(tmp_path) -> None:
    path = tmp_path / "zero.json"
    path.write_text(json.dumps({"genome": {"hip": HIP, "knee": dict(KNEE, tau_m=0.0)}}))
    with pytest.raises(ValueError) as e:
        cpgwalk.load_gait(path)
    assert str(e.value).startswith("genome.knee.tau_m = 0 must be > 0")
    assert isinstance(e.value, cpgwalk.InvalidParameterError)


def test_bad_provenance() -> None:
    with pytest.raises(ValueError, match="provenance: unknown field `colour`"):
        cpgwalk.Gait(cpgwalk.Genome.example(), provenance={"colour": "red"})


def test_cli_reads_our_files(tmp_path) -> None:
    exe = cli_binary()
    if exe is None or not cli_has("inspect"):
        pytest.skip("the cpgwalk CLI binary with `inspect` is not built")
    path = tmp_path / "gait.json"
    cpgwalk.save_gait(path, cpgwalk.Genome.example(), cpgwalk.Settings(duration=2.0))
    out = subprocess.run([exe, "inspect", path], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
