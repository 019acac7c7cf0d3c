"""Quality diversity from Python: `Evaluator.evaluate_measures` (the descriptors the CLI's
`repertoire` maps by, for pyribs), `read_archive` and `plot.archive`."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

import cpgwalk
from conftest import cli_binary, cli_has, same_bits


def batch(n: int, seed: int = 5) -> np.ndarray:
    lo, hi = cpgwalk.Evaluator().bounds()
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, 12))


def test_measures_are_the_simulated_metrics_on_every_path(quick) -> None:
    genomes = batch(19)
    genomes[3, 3] = 0.0  # a row the simulator cannot run
    names = ["duty_factor", "stride_frequency", "step_length"]
    auto = cpgwalk.Evaluator(settings=quick, threads=2)
    scalar = cpgwalk.Evaluator(settings=quick, threads=1, kernel="scalar")
    cost, violation, measures = auto.evaluate_measures(genomes, descriptors=names)
    assert measures.shape == (19, 3)
    plain_cost, plain_violation = auto.evaluate(genomes)
    assert same_bits(cost, plain_cost) and same_bits(violation, plain_violation)
    for a, b in zip(
        (cost, violation, measures), scalar.evaluate_measures(genomes, names), strict=True
    ):
        assert same_bits(a, b)
    assert np.isnan(measures[3]).all()
    for i, g in enumerate(genomes):
        if i == 3:
            continue
        m = cpgwalk.simulate(g, quick).metrics
        want = [m.duty_factor, m.stride_frequency, m.mean_step_length]
        assert same_bits(measures[i], want), i


def test_bad_descriptors_are_refused(quick) -> None:
    ev = cpgwalk.Evaluator(settings=quick)
    for bad in (["duty"], [], ["phase_lag"], ["duty_factor", "duty_factor"]):
        with pytest.raises(cpgwalk.InvalidParameterError) as e:
            ev.evaluate_measures(batch(2), descriptors=bad)
        assert "descriptor" in str(e.value)


def write_archive(dir: Path) -> None:
    names = ",".join(cpgwalk.GENE_NAMES)
    genes = ",".join(["0.5"] * 12)
    (dir / "archive.csv").write_text(
        f"cell,{names},j1,violation,distance,duty_factor,stride_frequency\n"
        f"3,{genes},-12.5,0,0.125,0.35,0.5\n"
        f"17,{genes},-30.25,0,0.3,0.85,1.75\n"
    )
    (dir / "config.toml").write_text(
        '[strategy]\nkind = "cma_me"\n\n[strategy.archive]\nkind = "grid"\n'
        "ranges = [[0.0, 1.0], [0.0, 4.0]]\ncells = [4, 4]\nqd_offset = 0.0\n"
    )


def test_read_archive_gives_the_columns_and_the_grid(tmp_path: Path) -> None:
    write_archive(tmp_path)
    a = cpgwalk.read_archive(tmp_path)
    assert len(a) == 2 and a.descriptors == ("duty_factor", "stride_frequency")
    assert a.gene_names == tuple(cpgwalk.GENE_NAMES)
    assert a.cell.tolist() == [3, 17] and a.genes.shape == (2, 12)
    assert a.measures.tolist() == [[0.35, 0.5], [0.85, 1.75]]
    assert a["distance"].tolist() == [0.125, 0.3]
    assert a.ranges == ((0.0, 1.0), (0.0, 4.0)) and a.cells == (4, 4)
    assert a.coverage() == 2 / 16 and a.qd_score() == 42.75
    assert a.best_index() == 1
    (tmp_path / "archive.csv").write_text("j1,distance\n1,2\n")
    with pytest.raises(cpgwalk.GaitFileError, match="line 1"):
        cpgwalk.read_archive(tmp_path)
    with pytest.raises(cpgwalk.GaitIOError):
        cpgwalk.read_archive(tmp_path / "missing")


def test_plot_archive_draws_the_grid(tmp_path: Path) -> None:
    plot = pytest.importorskip("cpgwalk.plot")
    write_archive(tmp_path)
    a = cpgwalk.read_archive(tmp_path)
    fig = plot.archive(a)
    mesh = fig.axes[0].collections[0]
    values = np.ma.getdata(mesh.get_array()).reshape(4, 4)
    assert values[0, 1] == 0.125 and values[1, 3] == 0.3  # [stride bin, duty bin]
    assert np.isnan(np.ma.filled(mesh.get_array(), np.nan)).sum() == 14
    with pytest.raises(cpgwalk.InvalidParameterError):
        plot.archive(a, x="nothing")


@pytest.mark.skipif(not cli_has("repertoire"), reason="the CLI with `repertoire` is not built")
def test_a_cli_repertoire_reads_back(tmp_path: Path) -> None:
    (tmp_path / "short.toml").write_text("[settings]\nduration = 1.0\n")
    out = tmp_path / "run"
    subprocess.run(
        [str(cli_binary()), "repertoire", "--model", "dynamic", "--evaluations", "600"]
        + ["--cells", "6", "--seed", "2", "--threads", "1", "--quiet"]
        + ["--config", str(tmp_path / "short.toml"), "--out", str(out)],
        check=True,
        timeout=600,
    )
    a = cpgwalk.read_archive(out)
    assert len(a) > 0 and a.cells == (6, 6)
    assert (a.violation == 0).all()
    ev = cpgwalk.Evaluator(settings=cpgwalk.load_gait(out / "best.json").settings)
    cost, _, measures = ev.evaluate_measures(a.genes, list(a.descriptors))
    assert same_bits(cost, a.j1) and same_bits(measures, a.measures)
