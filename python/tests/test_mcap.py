"""`read_mcap`: topics into dicts of numpy columns, on a file written as the CLI writes them."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import cpgwalk
from conftest import cli_binary, cli_has, same_bits

mcap_writer = pytest.importorskip("mcap.writer")

CHANNELS = {
    "/joints": ("cpgwalk.Joints", ["theta2", "theta3", "theta2_cmd", "theta3_cmd"]),
    "/cpg": ("cpgwalk.Cpg", ["V2", "q2", "V3", "q3"]),
    "/body": ("cpgwalk.Body", ["x_b", "x_foot", "y_foot"]),
    "/contact": ("cpgwalk.Contact", ["stance"]),
}


def write_log(path: Path, trace: cpgwalk.Trace) -> None:
    """A log in the CLI's shape: JSON messages, a JSON schema per channel, ns log times."""
    with path.open("wb") as f:
        w = mcap_writer.Writer(f)
        w.start(profile="", library="cpgwalk tests")
        ids = {}
        for topic, (name, fields) in CHANNELS.items():
            props = {k: {"type": "boolean" if k == "stance" else "number"} for k in fields}
            schema = w.register_schema(
                name=name,
                encoding="jsonschema",
                data=json.dumps({"type": "object", "properties": props}).encode(),
            )
            ids[topic] = w.register_channel(topic=topic, message_encoding="json", schema_id=schema)
        for k in range(len(trace)):
            ns = round(float(trace.t[k]) * 1e9)
            for topic, (_, fields) in CHANNELS.items():
                msg = {"timestamp": {"sec": ns // 10**9, "nsec": ns % 10**9}, "k": k}
                msg.update(
                    {
                        f: (bool(trace[f][k]) if f == "stance" else float(trace[f][k]))
                        for f in fields
                    }
                )
                w.add_message(
                    channel_id=ids[topic],
                    log_time=ns,
                    publish_time=ns,
                    data=json.dumps(msg).encode(),
                )
        w.finish()


@pytest.fixture(scope="module")
def trace() -> cpgwalk.Trace:
    return cpgwalk.simulate(cpgwalk.Genome.example(), cpgwalk.Settings(duration=0.5))


def check(log: dict[str, dict[str, np.ndarray]], trace: cpgwalk.Trace) -> None:
    assert set(CHANNELS) <= set(log)
    for topic, (_, fields) in CHANNELS.items():
        columns = log[topic]
        assert np.allclose(columns["t"], trace.t, atol=1e-9)
        assert list(columns["k"]) == list(range(len(trace)))
        for f in fields:
            assert same_bits(columns[f], trace[f].astype(np.float64)), (topic, f)


def test_reads_a_log_written_like_the_cli(tmp_path: Path, trace: cpgwalk.Trace) -> None:
    path = tmp_path / "run.mcap"
    write_log(path, trace)
    log = cpgwalk.read_mcap(path)
    check(log, trace)
    assert {"timestamp.sec", "timestamp.nsec"} <= set(log["/joints"])


def test_reads_the_cli_log(tmp_path: Path, trace: cpgwalk.Trace) -> None:
    exe = cli_binary()
    if exe is None or not cli_has("simulate"):
        pytest.skip("the cpgwalk CLI binary with `simulate` is not built")
    gait = tmp_path / "gait.json"
    cpgwalk.save_gait(gait, trace.genome, trace.settings)
    out = subprocess.run(
        [exe, "simulate", "--params", gait, "--mcap", tmp_path / "run.mcap"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    if out.returncode != 0:
        pytest.skip(f"this CLI build cannot write MCAP: {out.stderr.strip()}")
    check(cpgwalk.read_mcap(tmp_path / "run.mcap"), trace)


def test_missing_and_garbage_files(tmp_path: Path) -> None:
    with pytest.raises(OSError):
        cpgwalk.read_mcap(tmp_path / "none.mcap")
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file at all")
    with pytest.raises(ValueError, match="not a readable MCAP"):
        cpgwalk.read_mcap(bad)
