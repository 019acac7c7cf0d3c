"""`simulate` is the Rust simulator: the same bits as the Rust example and the CLI."""

from __future__ import annotations

import re
import subprocess
import threading

import numpy as np
import pytest

import cpgwalk
from conftest import cli_binary, cli_has, parse_csv, same_bits


def test_every_csv_column_equals_the_rust_example_to_the_bit(example_csv: str) -> None:
    trace = cpgwalk.simulate(cpgwalk.Genome.example())
    expected = parse_csv(example_csv)
    assert tuple(expected) == cpgwalk.COLUMNS == trace.columns
    assert len(trace) == 10_001 == len(expected["t"])
    for name in cpgwalk.COLUMNS:
        got = trace[name].astype(np.float64)
        assert same_bits(got, expected[name]), f"column {name} differs"


def test_to_csv_is_the_rust_example_text(example_csv: str) -> None:
    assert cpgwalk.simulate(cpgwalk.Genome.example()).to_csv() == example_csv


def test_costs_equal_the_rust_example(example_run: subprocess.CompletedProcess[str]) -> None:
    m = re.search(
        r"J1 = (\S+)\s+J2 = (\S+)\s+violation = (\S+)\s+distance = (\S+) m", example_run.stderr
    )
    assert m, example_run.stderr
    j1, j2, violation, distance = (float(x) for x in m.groups())
    c = cpgwalk.simulate(cpgwalk.Genome.example()).costs
    assert same_bits([c.j1, c.j2, c.violation, c.distance], [j1, j2, violation, distance])


def test_equals_cli_simulate_csv(tmp_path, example_csv: str) -> None:
    exe = cli_binary()
    if exe is None or not cli_has("simulate"):
        pytest.skip(
            "the cpgwalk CLI binary with `simulate` is not built (cargo build -p cpgwalk); "
            "the comparison with the Rust example above still ran"
        )
    path = tmp_path / "gait.json"
    settings = cpgwalk.Settings(duration=3.0, pulse_period=0.8)
    genome = cpgwalk.Genome.example()
    cpgwalk.save_gait(path, genome, settings)
    out = subprocess.run(
        [exe, "simulate", "--params", path, "--csv", "-"],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    )
    cli = parse_csv(out.stdout)
    trace = cpgwalk.simulate(genome, settings)
    for name in cpgwalk.COLUMNS:
        assert same_bits(trace[name].astype(np.float64), cli[name]), name
    assert trace.to_csv() == out.stdout


def test_trace_shapes_and_types(quick) -> None:
    trace = cpgwalk.simulate(cpgwalk.Genome.example(), quick)
    assert len(trace) == quick.steps + 1 == 2001
    assert trace.t[0] == 0.0 and trace.t[-1] == 2.0
    assert trace.stance.dtype == np.bool_
    assert trace.x_b.dtype == np.float64
    assert not trace.x_b.flags.writeable
    assert set(trace.to_dict()) == set(cpgwalk.COLUMNS)
    assert trace.genome == cpgwalk.Genome.example()
    assert trace.settings == quick
    m = trace.metrics
    assert m.samples == 2001 and 0.0 <= m.duty_factor <= 1.0
    assert m.distance == trace.costs.distance


def test_a_genome_may_be_an_array(quick) -> None:
    g = cpgwalk.Genome.example()
    a = cpgwalk.simulate(g.to_array(), quick)
    b = cpgwalk.simulate(list(g.to_array()), quick)
    assert a.costs == b.costs == cpgwalk.simulate(g, quick).costs


def test_deterministic(quick) -> None:
    a = cpgwalk.simulate(cpgwalk.Genome.example(), quick)
    b = cpgwalk.simulate(cpgwalk.Genome.example(), quick)
    assert same_bits(a.x_b, b.x_b) and a.costs == b.costs


def test_simulate_releases_the_gil() -> None:
    # A Python thread keeps running while Rust simulates.
    ticks = 0
    stop = threading.Event()

    def count() -> None:
        nonlocal ticks
        while not stop.is_set():
            ticks += 1

    t = threading.Thread(target=count)
    t.start()
    try:
        cpgwalk.Evaluator(threads=1).evaluate(np.tile(cpgwalk.Genome.example().to_array(), (20, 1)))
    finally:
        stop.set()
        t.join()
    assert ticks > 1000


def test_a_genome_that_would_diverge_is_refused_naming_the_gene() -> None:
    g = cpgwalk.Genome.example().to_dict()
    g["hip"]["tau_m"] = 1e-7
    g["hip"]["tau_s"] = 1e-7
    with pytest.raises(cpgwalk.InvalidParameterError, match="too fast for RK4") as e:
        cpgwalk.simulate(cpgwalk.Genome(**g))
    assert e.value.field == "genome.hip.tau_m"
    assert not isinstance(e.value, cpgwalk.DivergedError)
