"""pyribs (PyPI ``ribs``) drives ``Evaluator.evaluate_measures``, and its grid archive puts
the CLI repertoire's elites in the cells ``archive.csv`` gives them: an independent check
of the cell arithmetic of ``ga::Archive`` (``python/benchmarks/qd_vs_pyribs.py`` is the
full comparison). Skipped without ``ribs``."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

import cpgwalk
from conftest import cli_binary, cli_has, same_bits

ribs = pytest.importorskip("ribs")
from ribs.archives import GridArchive  # noqa: E402
from ribs.emitters import IsoLineEmitter  # noqa: E402
from ribs.schedulers import Scheduler  # noqa: E402

DESCRIPTORS = ["duty_factor", "stride_frequency"]
RANGES = [(0.0, 1.0), (0.0, 4.0)]  # gait::Descriptor::range, the CLI's grid
SHORT = cpgwalk.Settings(model="dynamic", duration=1.0)


def grid(cells: int) -> GridArchive:
    return GridArchive(
        solution_dim=12,
        dims=[cells, cells],
        ranges=RANGES,
        extra_fields={"violation": ((), np.float64)},
        seed=1,
    )


def test_pyribs_scheduler_drives_evaluate_measures() -> None:
    ev = cpgwalk.Evaluator(settings=SHORT, threads=2)
    lo, hi = ev.bounds()
    archive = grid(10)
    rng = np.random.default_rng(3)
    emitter = IsoLineEmitter(
        archive,
        bounds=list(zip(lo, hi, strict=True)),
        initial_solutions=rng.uniform(lo, hi, size=(40, 12)),
        batch_size=40,
        seed=4,
    )
    scheduler = Scheduler(archive, [emitter])
    told = 0
    for _ in range(4):
        genes = scheduler.ask()
        cost, violation, measures = ev.evaluate_measures(genes, DESCRIPTORS)
        ok = np.isfinite(cost) & np.isfinite(measures).all(axis=1)
        # pyribs refuses NaN: a rollout that cannot run is told far below every gait.
        objective = np.where(ok, -cost, -1e12)
        measures = np.where(ok[:, None], measures, 0.0)
        scheduler.tell(objective, measures, violation=np.where(ok, violation, np.inf))
        told += len(genes)
    assert told == 160 and len(archive) > 5
    data = archive.data()
    # Each elite is what the Evaluator says of its genes, in the cell of its measures.
    cost, violation, measures = ev.evaluate_measures(data["solution"], DESCRIPTORS)
    assert same_bits(-cost, data["objective"]) and same_bits(measures, data["measures"])
    assert same_bits(violation, data["violation"])
    assert (archive.index_of(measures) == data["index"]).all()


@pytest.mark.skipif(not cli_has("repertoire"), reason="the CLI with `repertoire` is not built")
@pytest.mark.parametrize("cells", [20, 7])
def test_pyribs_cells_are_the_cli_archive_cells(tmp_path: Path, cells: int) -> None:
    (tmp_path / "short.toml").write_text("[settings]\nduration = 1.0\n")
    out = tmp_path / "run"
    subprocess.run(
        [str(cli_binary()), "repertoire", "--model", "dynamic", "--evaluations", "1500"]
        + ["--strategy", "map_elites", "--cells", str(cells), "--seed", "3"]
        + ["--threads", "2", "--quiet", "--config", str(tmp_path / "short.toml")]
        + ["--out", str(out)],
        check=True,
        timeout=600,
    )
    a = cpgwalk.read_archive(out)
    assert a.ranges == tuple(RANGES) and a.cells == (cells, cells)
    assert len(a) >= 10, "too few elites to compare cells"
    # The same genomes rescored by the Evaluator, indexed by pyribs's grid arithmetic.
    ev = cpgwalk.Evaluator(settings=cpgwalk.load_gait(out / "best.json").settings, threads=2)
    cost, violation, measures = ev.evaluate_measures(a.genes, DESCRIPTORS)
    assert same_bits(cost, a.j1) and same_bits(measures, a.measures)
    archive = grid(cells)
    assert archive.index_of(measures).tolist() == a.cell.tolist()
    # Told to pyribs, the elites fill the same cells, one each, and keep their J1.
    archive.add(a.genes, -cost, measures, violation=violation)
    data = archive.data()
    assert sorted(data["index"].tolist()) == a.cell.tolist()
    order = np.argsort(data["index"])
    assert same_bits(-data["objective"][order], a.j1)
