"""cpgwalk.bench: a gait run on the mock bench and, over a pseudo-terminal, against
``cpgwalk emulate`` for both protocols; a trial session driven by pycma's ask/tell,
interrupted and resumed with every trial once; Ctrl-C making the leg safe; logs written from
Python that ``cpgwalk.identify`` fits; bad input refused naming the argument."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import cpgwalk
from conftest import cli_binary
from cpgwalk import bench

PYTHON_DIR = Path(__file__).resolve().parent.parent


def log_metadata(path: Path) -> dict[str, dict[str, str]]:
    """A log's metadata records by name (``cpgwalk.bench``, ``cpgwalk.bench_result``)."""
    from mcap.reader import make_reader

    with path.open("rb") as f:
        return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}


def rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_a_gait_runs_on_the_mock_bench_the_same_every_time(tmp_path: Path) -> None:
    runs = [bench.run(duration=2.0, log=tmp_path / f"{i}.mcap") for i in range(2)]
    for r in runs:
        assert r["fault"] is None
        assert r["costs"] is not None and r["costs"].violation == 0.0
        trace = r["trace"]
        # The walk's cycles: 2 s at 100 Hz.
        assert len(trace["t"]) == 200
        assert np.all(np.isfinite(trace["x_body"]))
        assert np.all(np.isfinite(trace["cmd_hip"]))
        # The hobby servos of the Firmata bench report no angle.
        assert np.all(np.isnan(trace["measured_hip"]))
        assert r["distance"] == pytest.approx(r["x_end"] - r["x_start"])
        assert Path(r["log"]).is_file()
    assert runs[0]["distance"] == runs[1]["distance"]
    assert np.array_equal(runs[0]["trace"]["x_body"], runs[1]["trace"]["x_body"])
    # The log is the CLI's bench log: cpgwalk.read_mcap reads it back.
    log = cpgwalk.read_mcap(runs[0]["log"])
    assert len(log["/bench/sample"]["t"]) > 200


def test_the_walk_is_scored_on_the_models_scale(tmp_path: Path) -> None:
    # The mock runs the kinetic model; the bench sums one cycle for the model's steps in it
    # (10 at 100 Hz and dt 1 ms), so a cycle's energy is the model's per step.
    settings = cpgwalk.Settings(duration=2.0, model="dynamic")
    gait = cpgwalk.Gait(cpgwalk.Genome.example(), settings)
    r = bench.run(gait, duration=2.0, log=tmp_path / "a.mcap")
    cycles = len(r["trace"]["t"])
    assert cycles == 200 and r["edge_stop_s"] is None
    model = cpgwalk.simulate(gait.genome, settings).costs
    steps = round(settings.duration / settings.dt)
    per_step = (r["costs"].energy / (cycles * 10)) / (model.energy / steps)
    assert 0.8 < per_step < 1.25, per_step
    assert r["costs"].violation == 0.0 and model.violation == 0.0


@pytest.fixture
def emulator(request: pytest.FixtureRequest) -> Iterator[tuple[str, str]]:
    exe = cli_binary()
    if exe is None:
        pytest.skip("the cpgwalk CLI binary (cpgwalk emulate) is not built")
    protocol = request.param
    with subprocess.Popen(
        [exe, "emulate", "--protocol", protocol],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    ) as proc:
        assert proc.stdout is not None
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/"), path
        try:
            yield path, protocol
        finally:
            proc.kill()


@pytest.mark.parametrize("emulator", ["firmata", "dynamixel"], indirect=True)
def test_a_gait_runs_over_a_pty_against_the_emulator(
    emulator: tuple[str, str], tmp_path: Path
) -> None:
    path, protocol = emulator
    r = bench.run(device=path, protocol=protocol, duration=1.5, log=tmp_path / "pty.mcap")
    assert r["fault"] is None, r["fault"]
    assert r["costs"] is not None
    trace = r["trace"]
    assert len(trace["t"]) == 150
    assert np.all(np.isfinite(trace["x_body"]))
    measured = np.isfinite(trace["measured_hip"])
    # Dynamixels report their angles; hobby servos do not.
    assert measured.all() if protocol == "dynamixel" else not measured.any()
    assert np.isfinite(r["distance"])


# The driver script of the session tests: pycma's ask/tell on a BenchTrials session, in a
# process of its own so that a SIGINT can stop it.
DRIVER = textwrap.dedent(
    """
    import sys
    import cma
    from cpgwalk.bench import BenchTrials

    out, device, protocol, resume = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4] == "1"
    session = BenchTrials(out, device=device, protocol=protocol, trial_duration=1.0,
                          seed=5, resume=resume)
    lo, hi = zip(*session.bounds)
    def genes(u):
        return [l + min(max(x, 0.0), 1.0) * (h - l) for x, l, h in zip(u, lo, hi)]
    base = [(g - l) / (h - l) for g, l, h in zip(session.base_genes, lo, hi)]
    es = cma.CMAEvolutionStrategy(base, 0.1, {"seed": 3, "popsize": 4, "verbose": -9})
    n = 0
    while n < 12:
        xs = es.ask()
        fs = []
        for x in xs:
            fs.append(session.evaluate(genes(x)))
            n += 1
            print("trial", n, flush=True)
        es.tell(xs, fs)
    best = session.best()
    print("best", best is not None, flush=True)
    """
)


def drive(tmp: Path, out: Path, device: str, protocol: str, resume: bool) -> subprocess.Popen[str]:
    script = tmp / "driver.py"
    script.write_text(DRIVER)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    return subprocess.Popen(
        [sys.executable, script, out, device, protocol, "1" if resume else "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def check_twelve_trials_once(out: Path) -> list[dict[str, str]]:
    trials = rows(out / "trials.csv")
    assert [int(r["trial"]) for r in trials] == list(range(12)), "each trial once, in order"
    logs = sorted(p.name for p in (out / "trials").glob("[0-9][0-9][0-9][0-9].mcap"))
    assert logs == [f"{i:04}.mcap" for i in range(12)]
    assert (out / "best.json").is_file() and (out / "gaits.csv").is_file()
    return trials


def test_pycma_drives_twelve_trials_on_the_mock_interrupted_and_resumed(tmp_path: Path) -> None:
    pytest.importorskip("cma")
    whole = tmp_path / "whole"
    first = drive(tmp_path, whole, "mock", "firmata", resume=False)
    out, err = first.communicate(timeout=600)
    assert first.returncode == 0, err
    reference = check_twelve_trials_once(whole)

    # The same run stopped after 6 trials (the session dropped as a killed script drops
    # it), then the script run again with resume: the 6 recorded trials are handed back,
    # not run again, and the 6 others run as in the whole run.
    split = tmp_path / "split"
    part = drive(tmp_path, split, "mock", "firmata", resume=False)
    assert part.stdout is not None
    for line in part.stdout:
        if line.strip() == "trial 6":
            part.kill()
            break
    part.wait(timeout=60)
    part.stdout.close()
    assert part.stderr is not None
    part.stderr.close()
    done = len(rows(split / "trials.csv"))
    assert 6 <= done < 12
    again = drive(tmp_path, split, "mock", "firmata", resume=True)
    out, err = again.communicate(timeout=600)
    assert again.returncode == 0, err
    resumed = check_twelve_trials_once(split)
    # The mock in simulated time: the trials before the stop are the whole run's, cost for
    # cost; after it a new mock (its carriage and noise start afresh) is asked for the same
    # gaits until the first generation told a cost measured after the stop (popsize 4).
    genes = [n for n in cpgwalk.GENE_NAMES]
    assert [r["cost"] for r in resumed[:done]] == [r["cost"] for r in reference[:done]]
    same = 4 * (done // 4 + 1)
    for r, ref in zip(resumed[:same], reference[:same], strict=True):
        assert [r[g] for g in genes] == [ref[g] for g in genes]


def test_a_resumed_session_refuses_an_optimiser_that_asks_for_other_gaits(
    tmp_path: Path,
) -> None:
    s = bench.BenchTrials(tmp_path / "s", trial_duration=1.0)
    genes = s.base_genes
    first = s.run(genes)
    assert first["index"] == 0 and first["purpose"] == "candidate"
    assert first["cost"] is not None and first["log"].is_file()
    del s
    again = bench.BenchTrials(tmp_path / "s", resume=True)
    # The recorded trial handed back: the same record, the bench not moved.
    assert again.run(genes) == first
    other = list(genes)
    other[0] *= 1.01
    assert again.run(other)["index"] == 1
    del again
    third = bench.BenchTrials(tmp_path / "s", resume=True)
    with pytest.raises(cpgwalk.InvalidParameterError, match="trial 0 ran other genes"):
        third.run(other)


def test_bad_input_is_refused_naming_the_argument(tmp_path: Path) -> None:
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        bench.run(protocol="can")
    assert e.value.field == "protocol"
    with pytest.raises(cpgwalk.InvalidParameterError, match="trial_duration_s"):
        bench.BenchTrials(tmp_path / "a", trial_duration=0.01)
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        bench.BenchTrials(tmp_path / "b", reset="operator")
    assert e.value.field == "reset"
    s = bench.BenchTrials(tmp_path / "c", trial_duration=1.0)
    with pytest.raises(cpgwalk.InvalidParameterError, match="12 finite CPG genes"):
        s.run([0.1] * 3)
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        bench.BenchTrials(tmp_path / "c", trial_duration=1.0)
    assert e.value.field == "out"


# The child's Ctrl-C is Python's KeyboardInterrupt, as in a terminal or a notebook, even where
# the test runs with SIGINT ignored (a background job of a script inherits that, and Python
# keeps an ignored SIGINT ignored).
CTRL_C = textwrap.dedent(
    """
    import signal
    import sys
    from cpgwalk import bench
    signal.signal(signal.SIGINT, signal.default_int_handler)
    print("start", flush=True)
    try:
        bench.run(device=sys.argv[1], protocol="firmata", duration=20.0, log=sys.argv[2])
    except KeyboardInterrupt:
        print("interrupted", flush=True)
    """
)


@pytest.mark.parametrize("emulator", ["firmata"], indirect=True)
def test_ctrl_c_makes_the_leg_safe_and_raises_keyboard_interrupt(
    emulator: tuple[str, str], tmp_path: Path
) -> None:
    path, _ = emulator
    script = tmp_path / "ctrl_c.py"
    script.write_text(CTRL_C)
    log = tmp_path / "ctrl-c.mcap"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    proc = subprocess.Popen(
        [sys.executable, script, path, log],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "start"
    # Into the walk (the bring-up and the ramp take about two seconds).
    time.sleep(4.0)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert "interrupted" in out, err
    assert log_metadata(log)["cpgwalk.bench_result"]["outcome"] == "interrupted"


def test_identify_fits_logs_written_from_python(tmp_path: Path) -> None:
    truth = "[servo]\nkp = 6.0\nno_load_speed = 3.0\nframe = 0.001\n"
    logs = [
        bench.run(
            device="mock",
            protocol="dynamixel",
            duration=d,
            seed=s,
            mock_bench=truth,
            log=tmp_path / f"{s}.mcap",
        )["log"]
        for d, s in ((2.0, 1), (2.5, 2))
    ]
    import tomllib

    fitted, report = cpgwalk.identify(
        logs, params=["servo.kp", "servo.no_load_speed"], evaluations=120, seed=3, threads=2
    )
    servo = tomllib.loads(fitted)["servo"]
    assert servo["kp"] == pytest.approx(6.0, rel=0.1)
    assert servo["no_load_speed"] == pytest.approx(3.0, rel=0.1)
    assert report["cost_fitted"] < report["cost_start"]
