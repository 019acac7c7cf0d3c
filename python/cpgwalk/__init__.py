"""cpgwalk: evolve, simulate and plot Central Pattern Generator gaits of a leg test bench.

The simulator and the optimisers are cpgwalk's Rust crates (the ones the ``cpgwalk`` CLI
runs), compiled into the private extension module :mod:`cpgwalk._cpgwalk`; this package
re-exports them and adds the Python-side pieces:

- :func:`simulate` a :class:`Genome` at some :class:`Settings` into a :class:`Trace` of numpy
  columns with its :class:`Costs` and :class:`Metrics`;
- :class:`Robot`: the robot simulated, the paper's one leg or two legs on one carriage
  (``Robot.from_file("robots/two-legs.toml")``), on ``Settings(robot=...)``;
- :func:`load_gait` / :func:`save_gait`: the CLI's JSON gait file (a :class:`Gait`);
- :class:`Evaluator`: batches of genomes scored in parallel in Rust, for pymoo, pycma, DEAP;
- :func:`evolve` and the ask/tell :class:`Optimizer` (GA, CMA-ES or NSGA-II), in-process or
  over any ``concurrent.futures.Executor`` (dask, process pools);
- :func:`read_pareto`: an NSGA-II run's ``pareto.csv`` as a :class:`Front` (J1 against
  energy);
- :func:`read_archive`: a ``cpgwalk repertoire`` run's ``archive.csv`` as an
  :class:`Archive` (``Evaluator.evaluate_measures`` gives the same descriptors, for pyribs);
- :func:`read_mcap`: a recorded log back into numpy arrays;
- :func:`identify`: the kinetic model's bench parameters fitted to bench logs (``cpgwalk
  identify``), the fitted bench file and its report;
- :mod:`cpgwalk.bench`: the test bench from Python, the runtime and trial session of ``cpgwalk
  run`` and ``evolve --device``: ``bench.run`` one gait on the mock or a serial device,
  ``bench.BenchTrials`` an ask/tell trial session for any optimiser;
- :mod:`cpgwalk.plot` (needs the ``plot`` extra): stick figures, animations, displacement,
  CPG outputs, gait diagrams, convergence.

Errors derive from :class:`CpgwalkError` and from ``ValueError`` (bad parameters, malformed
files), ``OSError`` (files that cannot be read) or ``RuntimeError`` (ask/tell misuse).
"""

from __future__ import annotations

from ._archive import Archive, read_archive
from ._cpgwalk import (
    COLUMNS,
    COST_NAMES,
    CPG_GENE_NAMES,
    CPG_KINDS,
    DYNAMIC_COLUMNS,
    FEEDBACK_LAWS,
    GENE_NAMES,
    HISTORY_COLUMNS,
    LEG_GENE_NAMES,
    LIMITS,
    SECOND_LEG_COLUMNS,
    STATS_FIELDS,
    STRATEGY_NAMES,
    CheckpointError,
    Costs,
    CpgwalkError,
    DivergedError,
    Evaluator,
    Gait,
    GaitFileError,
    GaitIOError,
    Genome,
    Individual,
    InvalidParameterError,
    LegMetrics,
    Metrics,
    Optimizer,
    OptimizerStateError,
    Robot,
    Settings,
    Trace,
    __version__,
    identify,
    load_gait,
    save_gait,
    simulate,
)
from ._distributed import evaluate_chunk
from ._evolve import Result, evolve
from ._mcap import read_mcap
from ._pareto import PARETO_REFERENCE, Front, read_pareto

__all__ = [
    "Archive",
    "COLUMNS",
    "DYNAMIC_COLUMNS",
    "COST_NAMES",
    "CPG_GENE_NAMES",
    "CPG_KINDS",
    "FEEDBACK_LAWS",
    "GENE_NAMES",
    "HISTORY_COLUMNS",
    "LEG_GENE_NAMES",
    "LIMITS",
    "SECOND_LEG_COLUMNS",
    "STATS_FIELDS",
    "STRATEGY_NAMES",
    "CheckpointError",
    "Costs",
    "CpgwalkError",
    "DivergedError",
    "Evaluator",
    "Front",
    "Gait",
    "GaitFileError",
    "GaitIOError",
    "Genome",
    "Individual",
    "InvalidParameterError",
    "LegMetrics",
    "Metrics",
    "Optimizer",
    "OptimizerStateError",
    "PARETO_REFERENCE",
    "Result",
    "Robot",
    "Settings",
    "Trace",
    "__version__",
    "evaluate_chunk",
    "evolve",
    "identify",
    "load_gait",
    "read_archive",
    "read_mcap",
    "read_pareto",
    "save_gait",
    "simulate",
]
