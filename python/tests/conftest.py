"""Shared fixtures: the repository, cargo, the Rust example's CSV and the CLI binary."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

PYTHON_DIR = Path(__file__).resolve().parent.parent
REPO = PYTHON_DIR.parent


def target_dir() -> Path:
    """Cargo's target directory for this checkout (CARGO_TARGET_DIR or ./target)."""
    env = os.environ.get("CARGO_TARGET_DIR")
    return Path(env) if env else REPO / "target"


def built(relative: str) -> Path | None:
    """The executable a cargo build has left at `PROFILE/relative` in this checkout's target
    directory (profile ci, release or debug, in that order), else None."""
    for profile in ("ci", "release", "debug"):
        for base in {target_dir(), REPO / "target"}:
            exe = base / profile / relative
            if exe.is_file() and os.access(exe, os.X_OK):
                return exe
    return None


def cli_binary() -> Path | None:
    """The `cpgwalk` CLI if it has been built (profile ci, release or debug), else None."""
    return built("cpgwalk")


def cli_has(subcommand: str) -> bool:
    """Whether the built CLI has `subcommand`."""
    exe = cli_binary()
    if exe is None:
        return False
    out = subprocess.run([exe, "--help"], capture_output=True, text=True, check=False)
    return any(line.strip().startswith(subcommand + " ") for line in out.stdout.splitlines())


def same_bits(a: npt.ArrayLike, b: npt.ArrayLike) -> bool:
    """Equality of two float arrays to the bit (NaN == NaN, -0.0 != 0.0)."""
    x = np.ascontiguousarray(a, dtype=np.float64)
    y = np.ascontiguousarray(b, dtype=np.float64)
    return x.shape == y.shape and bool(np.array_equal(x.view(np.uint64), y.view(np.uint64)))


def parse_csv(text: str) -> dict[str, npt.NDArray[np.float64]]:
    """A CSV trace (header + rows) as columns; Python's float() reads the shortest
    round-trip decimals back to the same bits."""
    lines = text.splitlines()
    header = lines[0].split(",")
    rows = [[float(x) for x in line.split(",")] for line in lines[1:] if line]
    data = np.array(rows, dtype=np.float64)
    return {name: data[:, i] for i, name in enumerate(header)}


@pytest.fixture(scope="session")
def example_run() -> subprocess.CompletedProcess[str]:
    """The Rust example `default_gait`: the CSV of `Genome::EXAMPLE` at default settings.

    The example the Rust tests built, when there is one: `cargo run` of it would compile the
    `gait` library again for its own feature set (about 20 min on a 2-core machine), which
    is what made a CI run time out."""
    exe = built("examples/default_gait")
    if exe is not None:
        return subprocess.run([exe], capture_output=True, text=True, check=True, timeout=120)
    if shutil.which("cargo") is None:
        pytest.fail("cargo is needed to run the Rust example default_gait")
    cmd = [
        "cargo",
        "run",
        "--quiet",
        "--profile",
        "ci",
        "-p",
        "cpgwalk-gait",
        "--features",
        "std",
        "--example",
        "default_gait",
    ]
    return subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, check=True, timeout=1800)


@pytest.fixture(scope="session")
def example_csv(example_run: subprocess.CompletedProcess[str]) -> str:
    return example_run.stdout


@pytest.fixture()
def quick():
    """Short settings (2 s) for tests that run many simulations."""
    import cpgwalk

    return cpgwalk.Settings(duration=2.0)
