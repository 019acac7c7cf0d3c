"""`python -m cpgwalk.reproduce`: the quick run end to end, the committed report's consistency
with its own data, and the discussion's sentences following the numbers."""

from __future__ import annotations

import csv
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cpgwalk
from cpgwalk import reproduce

DOCS = Path(__file__).resolve().parents[2] / "docs"
IMAGE = re.compile(r"!\[[^\]]*\]\(([^)]+)\)")


def tables(report: str) -> list[list[str]]:
    """The header cells of every markdown table in ``report``."""
    lines = report.splitlines()
    return [
        [c.strip() for c in line.strip("|").split("|")]
        for line, nxt in zip(lines, lines[1:], strict=False)
        if line.startswith("|") and nxt.startswith("| ---")
    ]


def check_report(out: Path) -> tuple[str, list[dict[str, str]]]:
    """Checks the report's files and tables; returns its text and runs.csv."""
    report = (out / "reproduction.md").read_text()
    images = IMAGE.findall(report)
    assert len(images) == 9, images
    for image in images:
        path = out / image
        assert path.is_file(), image
        assert path.stat().st_size > 5000, f"{image} looks empty"
    pngs = {p.name for p in (out / "reproduction").glob("*.png")}
    assert pngs == {Path(i).name for i in images}, "a PNG is not in the report, or vice versa"
    heads = tables(report)
    assert heads[:3] == [list(reproduce.TABLE_COLUMNS)] * 3
    assert heads[3][0] == "w_E"
    assert heads[4][:2] == ["seed", "front size"] and heads[5][0] == "w_E"
    for key in ("exp1", "exp2", "exp3", "nsga2"):
        gait = cpgwalk.load_gait(out / "reproduction" / f"{key}_best.json")
        assert gait.settings == cpgwalk.Settings()
    with (out / "reproduction" / "runs.csv").open() as f:
        rows = list(csv.DictReader(f))
    return report, rows


def test_quick_run_end_to_end(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    env = dict(os.environ, MPLBACKEND="Agg")
    cmd = [sys.executable, "-m", "cpgwalk.reproduce", "--out", str(tmp_path), "--quick"]
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == str(tmp_path / "reproduction.md")
    report, rows = check_report(tmp_path)
    plan = reproduce.Plan.quick_plan()
    assert len(rows) == len(plan.jobs())
    assert f"`python -m cpgwalk.reproduce --out {tmp_path} --quick`" in report
    assert "Quick mode" in report
    assert re.search(r"It took [\d.]+ min \(\d+ s\) of wall time", report)
    for claim in (
        "keep both angles positive",
        "cover less ground",
        "larger population",
        "best gait any run found",
    ):
        assert claim in report
    # the numbers are reproducible: a second run's CSV differs only in wall time
    again = tmp_path / "again"
    subprocess.run(
        [*cmd[:-2], str(again), "--quick"], capture_output=True, env=env, timeout=300, check=True
    )
    with (again / "reproduction" / "runs.csv").open() as f:
        rows2 = list(csv.DictReader(f))
    strip = [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]
    assert strip == [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows2]


NO_MATPLOTLIB = """
import sys
from pathlib import Path

from cpgwalk import reproduce

plan = reproduce.Plan(pops=(8,), seeds=(1,), generations=10, weights=(0.01, 1.0), sweep_pop=8,
                      sweep_seeds=(1,), quick=True)
runs = reproduce.run_plan(plan, log=lambda line: None)
fronts = reproduce.run_fronts(plan, log=lambda line: None)
for e in (reproduce.EXP1, reproduce.EXP2, reproduce.EXP3):
    reproduce.experiment_table(runs, e, reproduce.best_known(runs, e), plan.pops)
reproduce.sweep_table(runs, plan)
reproduce.discussion(runs, plan)
reproduce.write_csv(runs, Path(sys.argv[1]) / "runs.csv")
print(len(runs), len(fronts), sorted(m for m in sys.modules if m.split(".")[0] == "matplotlib"))
"""


def test_running_and_the_text_import_no_matplotlib(tmp_path: Path) -> None:
    """Running the experiments and writing the tables, the discussion and runs.csv work
    without matplotlib: only the figures import it."""
    done = subprocess.run(
        [sys.executable, "-c", NO_MATPLOTLIB, str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    plan_jobs = 3 + 1  # exp1..3 at pop 8, and the sweep's w_E = 0.01 (its 1.0 is exp3's)
    assert done.stdout.split() == [str(plan_jobs), "1", "[]"], done.stdout
    assert (tmp_path / "runs.csv").is_file()


def test_bad_arguments() -> None:
    with pytest.raises(SystemExit) as err:
        reproduce.main(["--out", "x", "--seeds", "0"])
    assert err.value.code == 2


def test_full_plan_is_the_papers() -> None:
    plan = reproduce.Plan.full()
    assert plan.pops == (20, 30, 50) and plan.generations == 100
    assert plan.seeds == (1, 2, 3, 4, 5) and plan.sweep_pop == 50
    jobs = plan.jobs()
    assert len(jobs) == 3 * 3 * 5 + 5 * 5  # the sweep's w_E = 1 runs are experiment 3's
    assert len(set(jobs)) == len(jobs)


# The committed report ----------------------------------------------------------------


@pytest.fixture(scope="module")
def committed() -> tuple[str, list[dict[str, str]]]:
    if not (DOCS / "reproduction.md").is_file():
        pytest.fail("docs/reproduction.md is missing: python -m cpgwalk.reproduce --out docs")
    return check_report(DOCS)


def test_committed_report_is_the_full_run(committed: tuple[str, list[dict[str, str]]]) -> None:
    report, rows = committed
    command = re.search(r"Generated by `(python -m cpgwalk\.reproduce[^`]*)`", report)
    assert command is not None
    assert "--quick" not in command.group(1)
    seeds = re.search(r"--seeds (\d+)", command.group(1))
    sweep = re.search(r"--sweep-seeds (\d+)", command.group(1))
    plan = reproduce.Plan.full(
        int(seeds.group(1)) if seeds else 5, int(sweep.group(1)) if sweep else None
    )
    assert len(rows) == len(plan.jobs())
    assert "Quick mode" not in report
    size = sum(p.stat().st_size for p in (DOCS / "reproduction").glob("*.png"))
    assert size < 2_000_000


def test_committed_discussion_follows_its_data(
    committed: tuple[str, list[dict[str, str]]],
) -> None:
    report, rows = committed
    exp2 = [r for r in rows if r["experiment"] == "exp2"]
    zero = sum(float(r["violation"]) == 0.0 for r in exp2)
    assert f"Experiment 2 ended with zero violation in {zero} of {len(exp2)} runs" in report
    exp3 = {(r["pop"], r["seed"]): float(r["distance"]) for r in rows if r["experiment"] == "exp3"}
    less = sum(exp3[(r["pop"], r["seed"])] < float(r["distance"]) for r in exp2)
    assert f"in {less} of {len(exp2)} pairs" in report


# The discussion's wording follows the numbers ----------------------------------------


def fake_run(
    experiment: reproduce.Experiment,
    seed: int,
    distance: float,
    violation: float = 0.0,
    steps: int = 10,
    pop: int = 20,
) -> reproduce.Run:
    energy = 5000.0
    j1 = -2000.0 * distance
    costs = cpgwalk.Costs(j1, j1 + experiment.energy_weight * energy, energy, violation, distance)
    return reproduce.Run(
        experiment=experiment,
        pop=pop,
        seed=seed,
        gait=cpgwalk.Gait(cpgwalk.Genome.example()),
        costs=costs,
        steps=steps,
        stride_frequency=steps / 10,
        duty_factor=0.8,
        theta2_min=0.1,
        theta3_min=0.0 if violation == 0 else -0.1,
        evaluations=100,
        generations=10,
        wall_time=1.0 * pop,
        history_evaluations=np.array([50.0, 100.0]),
        history_best=np.array([j1 / 2, j1]),
    )


PLAN = reproduce.Plan(
    pops=(20, 50),
    seeds=(1, 2),
    generations=10,
    weights=(0.01, 1.0),
    sweep_pop=50,
    sweep_seeds=(1, 2),
)


def test_constraint_sentence_counts_the_feasible_runs() -> None:
    ok = [fake_run(reproduce.EXP2, s, 0.5) for s in (1, 2)]
    text = " ".join(reproduce.claim_constraints(ok))
    assert "zero violation in 2 of 2 runs, so the constrained GA keeps" in text
    bad = [*ok, fake_run(reproduce.EXP2, 3, 0.6, violation=12.0)]
    text = " ".join(reproduce.claim_constraints(bad))
    assert "zero violation in 2 of 3 runs; 1 ended on an infeasible gait" in text
    assert "does not hold for every run" in text


def test_energy_sentences_say_when_j2_walks_further() -> None:
    w = reproduce.sweep_experiment(0.01)
    runs = [
        fake_run(reproduce.EXP2, 1, 0.5, pop=50),
        fake_run(reproduce.EXP2, 2, 0.2, pop=50),
        fake_run(reproduce.EXP3, 1, 0.0, steps=0, pop=50),
        fake_run(reproduce.EXP3, 2, 0.0, steps=0, pop=50),
        fake_run(w, 1, 0.3, pop=50),
        fake_run(w, 2, 0.4, pop=50),
    ]
    text = " ".join(reproduce.claim_energy(runs, PLAN))
    assert "travelled less than experiment 2 (J1) of the same population and seed in 2 of 2" in text
    assert "none of the 2 J2 runs walks" in text and "This differs from the paper" in text
    assert "walked further than the J1 gait of the same seed (w0.01 pop 50 seed 2)" in text
    assert "appear in 1 run at w_E = 0.01" in text


def test_gap_ignores_infeasible_gaits_where_constrained() -> None:
    cheat = fake_run(reproduce.EXP1, 1, 9.0, violation=100.0)
    fair = fake_run(reproduce.EXP2, 1, 0.5)
    assert reproduce.best_known([cheat, fair], reproduce.EXP2) is fair
    assert reproduce.best_known([cheat, fair], reproduce.EXP1) is cheat
    assert reproduce.gap(fair, cheat) == pytest.approx(-1000 + 18000)


@pytest.mark.slow
def test_committed_report_is_current(committed: tuple[str, list[dict[str, str]]]) -> None:
    """One job of the report, rerun, gives its row to the bit: if the model or the GA changed,
    the report is stale and must be regenerated (python -m cpgwalk.reproduce --out docs)."""
    _, rows = committed
    row = next(r for r in rows if (r["experiment"], r["pop"], r["seed"]) == ("exp1", "20", "1"))
    run = reproduce.run_one(reproduce.EXP1, 20, 1, reproduce.Plan.full())
    assert (repr(run.cost), repr(run.costs.distance), str(run.evaluations)) == (
        row["objective"],
        row["distance"],
        row["evaluations"],
    ), "docs/reproduction.md is stale: rerun python -m cpgwalk.reproduce --out docs"
