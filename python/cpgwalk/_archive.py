"""The archive of a quality-diversity run (``cpgwalk repertoire``): :class:`Archive`, and
:func:`read_archive` for its ``archive.csv``, without pandas."""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ._cpgwalk import GaitFileError, GaitIOError, Genome

_Floats = npt.NDArray[np.float64]

#: The columns of ``archive.csv`` between the genes and the descriptors.
COST_COLUMNS: tuple[str, ...] = ("j1", "violation", "distance")


@dataclass(frozen=True)
class Archive:
    """The elites of a repertoire, one per occupied cell, sorted by cell: ``cell`` (the
    cell's index, row-major over the grid), ``genes`` ``(n, len(gene_names))``, ``j1``,
    ``violation``, ``distance`` (metres) and ``measures`` ``(n, len(descriptors))``.
    ``ranges`` and ``cells`` describe the grid (one ``(low, high)`` and one count per
    descriptor) when the run's ``config.toml`` was found beside the archive, else ``None``.
    ``columns`` holds every column of the file by its name, as a numpy array."""

    cell: npt.NDArray[np.int64]
    genes: _Floats
    j1: _Floats
    violation: _Floats
    distance: _Floats
    measures: _Floats
    gene_names: tuple[str, ...]
    descriptors: tuple[str, ...]
    ranges: tuple[tuple[float, float], ...] | None = None
    cells: tuple[int, ...] | None = None
    columns: dict[str, npt.NDArray[np.float64]] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.j1.shape[0])

    def __getitem__(self, name: str) -> npt.NDArray[np.float64]:
        """The column called ``name`` (``"duty_factor"``, ``"hip.A"``, ``"distance"``...)."""
        return self.columns[name]

    def coverage(self) -> float | None:
        """Occupied cells over all cells (``None`` without the grid)."""
        if self.cells is None:
            return None
        return len(self) / float(np.prod(self.cells))

    def qd_score(self, offset: float = 0.0) -> float:
        """``sum(max(0, offset - j1))`` over the elites, as the CLI reports it."""
        return float(np.maximum(0.0, offset - self.j1).sum())

    def best_index(self) -> int:
        """The index of the elite with the lowest J1."""
        if len(self) == 0:
            raise GaitFileError("the archive is empty: no feasible gait was found")
        return int(np.argmin(self.j1))

    def best(self) -> Genome:
        """The genome of the elite with the lowest J1."""
        return Genome.from_genes(self.genes[self.best_index()].tolist(), list(self.gene_names))


def read_archive(path: str | os.PathLike[str]) -> Archive:
    """Reads the ``archive.csv`` that ``cpgwalk repertoire`` wrote (or the run's directory
    holding it; its ``config.toml`` beside it gives the grid). Raises :class:`GaitIOError`
    if it cannot be read and :class:`GaitFileError` (naming the line) if it is not an
    archive."""
    path = os.fspath(path)
    if os.path.isdir(path):
        path = os.path.join(path, "archive.csv")
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise GaitIOError(e.errno, e.strerror, path) from e

    def error(line: int, message: str) -> GaitFileError:
        e = GaitFileError(f"{path}: line {line}: {message}")
        e.line, e.path = line, path
        return e

    header = lines[0].strip().split(",") if lines else []
    try:
        at = header.index(COST_COLUMNS[0])
    except ValueError:
        at = -1
    if not header or header[0] != "cell" or at < 2 or tuple(header[at : at + 3]) != COST_COLUMNS:
        raise error(
            1, "not a header 'cell', the genes' names, 'j1,violation,distance' and the descriptors"
        )
    width = len(header)
    rows: list[list[float]] = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.strip().split(",")
        if len(fields) != width:
            raise error(number, f"{len(fields)} fields, expected {width}")
        try:
            rows.append([float(v) for v in fields])
        except ValueError as e:
            raise error(number, str(e)) from e
    table = np.asarray(rows, dtype=np.float64).reshape(len(rows), width)
    ranges, cells = _grid(os.path.join(os.path.dirname(path), "config.toml"))
    return Archive(
        cell=table[:, 0].astype(np.int64),
        genes=np.ascontiguousarray(table[:, 1:at]),
        j1=table[:, at].copy(),
        violation=table[:, at + 1].copy(),
        distance=table[:, at + 2].copy(),
        measures=np.ascontiguousarray(table[:, at + 3 :]),
        gene_names=tuple(header[1:at]),
        descriptors=tuple(header[at + 3 :]),
        ranges=ranges,
        cells=cells,
        columns={name: table[:, i].copy() for i, name in enumerate(header)},
    )


def _grid(
    config: str,
) -> tuple[tuple[tuple[float, float], ...] | None, tuple[int, ...] | None]:
    """The grid archive's ranges and cells in a run's ``config.toml`` (``None`` without)."""
    try:
        with open(config, "rb") as f:
            archive = tomllib.load(f)["strategy"]["archive"]
        if archive.get("kind") != "grid":
            return None, None
        ranges = tuple((float(lo), float(hi)) for lo, hi in archive["ranges"])
        return ranges, tuple(int(n) for n in archive["cells"])
    except (OSError, KeyError, TypeError, ValueError, tomllib.TOMLDecodeError):
        return None, None
