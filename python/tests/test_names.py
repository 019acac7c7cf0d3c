"""One definition of each name the CLI and Python share: the history columns, the costs and
optimisers, and the genes in error messages (the Rust crates hold them; both ends use them)."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest

import cpgwalk
from conftest import cli_binary, cli_has

SHORT = cpgwalk.Settings(duration=1.0)


def cli() -> Path:
    exe = cli_binary()
    if exe is None or not cli_has("evolve"):
        pytest.skip("the cpgwalk CLI binary with `evolve` is not built")
    return exe


def test_the_names_are_published() -> None:
    assert cpgwalk.COST_NAMES == ("j1", "j2")
    assert cpgwalk.STRATEGY_NAMES == ("ga", "cma_es", "nsga2")
    assert cpgwalk.HISTORY_COLUMNS[:2] == ("generation", "best_cost")
    assert cpgwalk.STATS_FIELDS == cpgwalk.HISTORY_COLUMNS


@pytest.mark.parametrize("strategy", [*cpgwalk.STRATEGY_NAMES, None])
def test_history_has_the_columns_in_order(strategy: str | None) -> None:
    """Every optimiser's history and each generation's statistics, keyed by the columns."""
    seen: list[list[str]] = []
    r = cpgwalk.evolve(
        pop=6,
        generations=2,
        seed=1,
        settings=SHORT,
        strategy=strategy,
        callback=lambda s: seen.append(list(s)),
    )
    assert list(r.history) == list(cpgwalk.HISTORY_COLUMNS)
    assert seen and all(keys == list(cpgwalk.HISTORY_COLUMNS) for keys in seen)


def test_every_cost_and_strategy_name_is_accepted() -> None:
    for cost in cpgwalk.COST_NAMES:
        for strategy in cpgwalk.STRATEGY_NAMES:
            opt = cpgwalk.Optimizer(pop=6, seed=1, cost=cost, strategy=strategy, settings=SHORT)
            assert (opt.cost, opt.strategy) == (cost, strategy)
    # the aliases the CLI takes too
    assert cpgwalk.Optimizer(pop=6, strategy="cma-es").strategy == "cma_es"
    assert cpgwalk.Optimizer(pop=6, cost="J2", strategy="ga").cost == "j2"
    # the cost picks the optimiser when none is named, as in the CLI
    assert cpgwalk.Optimizer(pop=6, cost="j1").strategy == "ga"
    assert cpgwalk.Optimizer(pop=6, cost="j2").strategy == "nsga2"
    with pytest.raises(cpgwalk.InvalidParameterError, match='use "ga", "cma_es" or "nsga2"'):
        cpgwalk.Optimizer(strategy="de")
    with pytest.raises(cpgwalk.InvalidParameterError, match='use "j1" or "j2"') as e:
        cpgwalk.Evaluator(cost="j3")
    assert e.value.field == "cost"


def test_the_cli_takes_the_same_cost_and_strategy_names() -> None:
    help_text = subprocess.run(
        [cli(), "evolve", "--help"], capture_output=True, text=True, check=True, timeout=60
    ).stdout
    # clap's long help: "--cost <COST>", its text, then "Possible values:" and "- name: help"
    possible = {
        flag: re.findall(r"^\s+- (\S+):", block, flags=re.M)
        for flag, block in re.findall(
            r"--(cost|strategy) <\w+>\n(.*?)\n\n\s+--", help_text, flags=re.S
        )
    }
    assert possible == {
        "cost": list(cpgwalk.COST_NAMES),
        "strategy": list(cpgwalk.STRATEGY_NAMES),
    }, help_text


def test_the_cli_writes_history_csv_with_the_columns(tmp_path: Path) -> None:
    (tmp_path / "short.toml").write_text("[settings]\nduration = 1.0\n")
    for strategy in cpgwalk.STRATEGY_NAMES:
        out = tmp_path / strategy
        subprocess.run(
            [
                cli(),
                "evolve",
                "--strategy",
                strategy,
                "--pop",
                "6",
                "--generations",
                "2",
                "--seed",
                "1",
                "--threads",
                "1",
                "--config",
                tmp_path / "short.toml",
                "--out",
                out,
                "--quiet",
            ],
            check=True,
            timeout=600,
            capture_output=True,
        )
        lines = (out / "history.csv").read_text().splitlines()
        assert tuple(lines[0].split(",")) == cpgwalk.HISTORY_COLUMNS
        assert len(lines) == 3 and all(
            len(line.split(",")) == len(cpgwalk.HISTORY_COLUMNS) for line in lines
        )
        # the values are Python's history's, column by column (but the wall time)
        py = cpgwalk.evolve(
            pop=6, generations=2, seed=1, threads=1, settings=SHORT, strategy=strategy
        ).history
        for row, i in zip(lines[1:], range(2), strict=True):
            for name, text in zip(cpgwalk.HISTORY_COLUMNS, row.split(","), strict=True):
                if name != "wall_time_s":
                    value = float(text) if text else float("nan")
                    want = float(py[name][i])
                    assert value == want or (value != value and want != want), (strategy, name)


# Genes in error messages ----------------------------------------------------------------

INVERTED = {"min": 0.5, "max": 0.2, "log": True}  # tau_m's within its limits, but min > max


def test_a_bound_error_names_the_gene_as_the_cli_does(tmp_path: Path) -> None:
    config = json.loads(cpgwalk.Evaluator().config_json())
    config["search_box"]["hip"]["tau_m"] = INVERTED
    with pytest.raises(cpgwalk.InvalidParameterError) as e:
        cpgwalk.Evaluator.from_config_json(json.dumps(config))
    message = str(e.value)
    assert "gene 3" not in message, message
    assert message.startswith("search_box.hip.tau_m = 0.5..0.2 on a log scale: give min <= max"), (
        message
    )
    assert e.value.field == "search_box.hip.tau_m"

    toml = "[search_box.hip.tau_m]\nmin = 0.5\nmax = 0.2\nlog = true\n"
    (tmp_path / "bad.toml").write_text(toml)
    done = subprocess.run(
        [
            cli(),
            "evolve",
            "--config",
            tmp_path / "bad.toml",
            "--out",
            tmp_path / "run",
            "--generations",
            "1",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2, done.stderr
    assert message in done.stderr, (message, done.stderr)
