"""The Pareto front of an NSGA-II run (J1 against the energy sum): :class:`Front`, and
:func:`read_pareto` for the CLI's ``pareto.csv``."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ._cpgwalk import GENE_NAMES, GaitFileError, GaitIOError, Genome

_Floats = npt.NDArray[np.float64]

#: The columns of ``pareto.csv`` before the genes (the run's: ``GENE_NAMES``, then any
#: feedback and two-leg genes).
PARETO_COLUMNS: tuple[str, ...] = ("j1", "energy", "distance", "violation")

#: The reference point of the front's hypervolume in (J1, energy), as the CLI records it.
PARETO_REFERENCE: tuple[float, float] = (0.0, 10_000.0)


@dataclass(frozen=True)
class Front:
    """Feasible non-dominated gaits, sorted by J1: ``genes`` ``(n, len(gene_names))``, and per
    gait ``j1``, ``energy`` (the unweighted sum of ``theta2**2 + theta3**2``), ``distance``
    (metres; NaN when not simulated) and ``violation``. ``gene_names`` are the run's genes:
    ``GENE_NAMES``, then any feedback and two-leg genes."""

    genes: _Floats
    j1: _Floats
    energy: _Floats
    distance: _Floats
    violation: _Floats
    gene_names: tuple[str, ...] = tuple(GENE_NAMES)

    def __len__(self) -> int:
        return int(self.j1.shape[0])

    def j2(self, energy_weight: float = 1.0) -> _Floats:
        """``J2 = J1 + w_E * energy`` of every gait."""
        return np.asarray(self.j1 + energy_weight * self.energy, dtype=np.float64)

    def best_index(self, energy_weight: float = 1.0) -> int:
        """The index of the gait with the lowest J2 at ``energy_weight`` (the first on a
        tie, as the CLI picks ``best.json``)."""
        if len(self) == 0:
            raise GaitFileError("the front is empty: no feasible gait was found")
        return int(np.nanargmin(self.j2(energy_weight)))

    def best(self, energy_weight: float = 1.0) -> Genome:
        """The genome with the lowest J2 at ``energy_weight``."""
        row = self.genes[self.best_index(energy_weight)]
        return Genome.from_genes(row.tolist(), list(self.gene_names))

    def hypervolume(self, reference: Sequence[float] = PARETO_REFERENCE) -> float:
        """The area dominated by the front and bounded by ``reference`` (both minimised)."""
        r1, r2 = float(reference[0]), float(reference[1])
        inside = (self.j1 < r1) & (self.energy < r2)
        points = sorted(zip(self.j1[inside].tolist(), self.energy[inside].tolist(), strict=True))
        area, ceiling = 0.0, r2
        for a, b in points:
            if b < ceiling:
                area += (r1 - a) * (ceiling - b)
                ceiling = b
        return area


def read_pareto(path: str | os.PathLike[str]) -> Front:
    """Reads a ``pareto.csv`` that ``cpgwalk evolve --strategy nsga2`` wrote (or the run's
    directory holding one). Raises :class:`GaitIOError` if it cannot be read and
    :class:`GaitFileError` (naming the line, and the column of a value that is not a finite
    number; a NaN distance was not simulated and is kept) if it is not a front."""
    path = os.fspath(path)
    if os.path.isdir(path):
        path = os.path.join(path, "pareto.csv")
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
    costs = ",".join(PARETO_COLUMNS)
    if tuple(header[: len(PARETO_COLUMNS)]) != PARETO_COLUMNS or len(header) < len(
        PARETO_COLUMNS
    ) + len(GENE_NAMES):
        raise error(1, f"not a header {costs!r} and the genes' names")
    gene_names = tuple(header[len(PARETO_COLUMNS) :])
    width = len(header)
    rows: list[list[float]] = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.strip().split(",")
        if len(fields) != width:
            raise error(number, f"{len(fields)} fields, expected {width}")
        try:
            values = [float(v) for v in fields]
        except ValueError as e:
            raise error(number, str(e)) from e
        for name, value in zip(header, values, strict=True):
            # The distance is NaN where it was not simulated; the rest of a front is finite.
            if not math.isfinite(value) and not (name == "distance" and math.isnan(value)):
                raise error(number, f"{name} = {value!r} is not a finite number")
        rows.append(values)
    table = np.asarray(rows, dtype=np.float64).reshape(len(rows), width)
    return Front(
        genes=np.ascontiguousarray(table[:, len(PARETO_COLUMNS) :]),
        j1=table[:, 0].copy(),
        energy=table[:, 1].copy(),
        distance=table[:, 2].copy(),
        violation=table[:, 3].copy(),
        gene_names=gene_names,
    )
