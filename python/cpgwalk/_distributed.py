"""The work unit sent to an executor: one chunk of a generation, evaluated by an
:class:`~cpgwalk.Evaluator` rebuilt from the job's configuration JSON.

It is a top-level function of an importable module, so ``pickle`` sends it by name to dask
workers and process pools; the evaluator is built once per worker process and configuration.
"""

from __future__ import annotations

import functools

import numpy as np
import numpy.typing as npt

from ._cpgwalk import Evaluator


@functools.lru_cache(maxsize=8)
def _evaluator(config_json: str) -> Evaluator:
    return Evaluator.from_config_json(config_json, threads=1)


def evaluate_chunk(
    config_json: str, genomes: npt.ArrayLike
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Objectives and violations of ``genomes`` (shape ``(n, len(gene_names))``) for the job
    ``config_json`` (``Optimizer.config_json()``), exactly as the in-process optimiser scores
    them: ``(objectives (n, k), violations (n,))``, ``k = 1`` (J1 or J2) or, for NSGA-II,
    ``k = 2`` (J1, energy); see ``Evaluator.evaluate_objectives``."""
    return _evaluator(config_json).evaluate_objectives(genomes)
