"""``evolve``: the CLI's ``cpgwalk evolve`` from Python, in-process or on an executor."""

from __future__ import annotations

import concurrent.futures
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ._cpgwalk import (
    LIMITS,
    Gait,
    Individual,
    InvalidParameterError,
    Optimizer,
    Robot,
    Settings,
)
from ._distributed import evaluate_chunk
from ._pareto import Front

#: A callback gets each generation's statistics (a dict of the ``HISTORY_COLUMNS``); a true
#: return value stops the run.
Callback = Callable[[dict[str, Any]], object]


@dataclass(frozen=True)
class Result:
    """What :func:`evolve` found.

    ``best`` is the best gait with its settings, its costs (simulated again) and the run's
    provenance, as the CLI writes ``best.json``; ``history`` has one array per column of the
    CLI's ``history.csv`` (``HISTORY_COLUMNS``), one entry per generation; ``population`` is
    the final population's genes ``(n, len(optimizer.gene_names))`` with ``population_costs`` and
    ``population_violations``; ``optimizer`` is the optimiser's final state (to continue or
    checkpoint it). For NSGA-II, ``front`` is the :class:`Front` of every feasible
    non-dominated gait found (J1 against energy, distances simulated again, as the CLI writes
    ``pareto.csv``) and ``best`` its gait with the lowest J2 at the settings' energy weight;
    ``front`` is ``None`` for the other optimisers.
    """

    best: Gait
    best_individual: Individual
    history: Mapping[str, npt.NDArray[Any]]
    population: npt.NDArray[np.float64]
    population_costs: npt.NDArray[np.float64]
    population_violations: npt.NDArray[np.float64]
    seed: int
    generations: int
    evaluations: int
    stop_reason: str
    optimizer: Optimizer
    front: Front | None = None

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the best gait as a gait file (the CLI's ``best.json``)."""
        self.best.save(path)

    @classmethod
    def of(cls, optimizer: Optimizer, stop_reason: str) -> Result:
        """The result of the run ``optimizer`` has done."""
        best = optimizer.best
        if best is None:
            raise InvalidParameterError("the run made no generation: ask for generations >= 1")
        genes, costs, violations = optimizer.population()
        return cls(
            front=front_of(optimizer),
            best=optimizer.best_gait(),
            best_individual=best,
            history=optimizer.history(),
            population=genes,
            population_costs=costs,
            population_violations=violations,
            seed=optimizer.seed,
            generations=optimizer.generation,
            evaluations=optimizer.evaluations,
            stop_reason=stop_reason,
            optimizer=optimizer,
        )


def front_of(optimizer: Optimizer) -> Front | None:
    """The optimiser's front with each gait's distance simulated (``None`` unless it is
    NSGA-II)."""
    front = optimizer.front
    if front is None:
        return None
    genes = np.asarray(front["genes"], dtype=np.float64)
    distance = optimizer.evaluator().costs(genes)["distance"] if len(genes) else np.empty(0)
    return Front(
        genes=genes,
        j1=np.asarray(front["j1"], dtype=np.float64),
        energy=np.asarray(front["energy"], dtype=np.float64),
        distance=np.asarray(distance, dtype=np.float64),
        violation=np.asarray(front["violation"], dtype=np.float64),
    )


def _run_on_executor(
    optimizer: Optimizer,
    generations: int,
    executor: concurrent.futures.Executor,
    chunk_size: int,
    callback: Callback | None,
) -> str:
    """The loop of ``ga::run`` with the evaluation sent to ``executor`` in chunks."""
    config = optimizer.config_json()
    while optimizer.generation < generations:
        genomes = optimizer.ask()
        futures = [
            executor.submit(evaluate_chunk, config, genomes[i : i + chunk_size])
            for i in range(0, len(genomes), chunk_size)
        ]
        parts = [f.result() for f in futures]
        objectives = np.concatenate([p[0] for p in parts]) if parts else np.empty((0, 1))
        violations = np.concatenate([p[1] for p in parts]) if parts else np.empty(0)
        if objectives.shape[1] == 2:
            stats = optimizer.tell(objectives[:, 0], violations, energies=objectives[:, 1])
        else:
            stats = optimizer.tell(objectives[:, 0], violations)
        if callback is not None and callback(stats):
            return "observer"
    return "generations"


def evolve(
    pop: int = 50,
    generations: int = 100,
    threads: int = 2,
    cost: str = "j1",
    constraints: bool = True,
    seed: int = 0,
    executor: concurrent.futures.Executor | None = None,
    callback: Callback | None = None,
    *,
    settings: Settings | None = None,
    strategy: str | None = None,
    chunk_size: int | None = None,
    cpg: str = "rowat-selverston",
    feedback: Sequence[str] = (),
    robot: Robot | None = None,
) -> Result:
    """Evolves a gait exactly as ``cpgwalk evolve`` does: the same configuration, optimiser
    and seed give the same result, bit for bit, whatever ``threads`` or ``executor``.

    - ``pop``: individuals per generation (CMA-ES: offspring λ); ``generations``: how many.
    - ``cost``: ``"j1"`` (distance) or ``"j2"`` (distance and energy), ``COST_NAMES``;
      ``constraints``: impose ``theta2 >= 0``, ``theta3 >= 0`` (Deb's feasibility rules).
    - ``threads``: evaluation threads in-process (the GIL is released); with an
      ``executor``, each generation is cut into ``threads`` chunks (or chunks of
      ``chunk_size`` genomes), each evaluated by :func:`cpgwalk.evaluate_chunk` on the
      executor: a dask ``client.get_executor()``, a ``ProcessPoolExecutor``, ...
    - ``callback(stats)`` is called after every generation with its statistics; return a
      true value to stop.
    - ``settings`` (default: the spec's) and ``strategy``: ``"ga"``, ``"cma_es"`` or
      ``"nsga2"`` (``STRATEGY_NAMES``, as the CLI's ``--strategy``; NSGA-II runs J1 against
      energy: ``Result.front``, and ``best`` is the front's gait with the lowest J2 at
      ``settings.energy_weight``); by default, as in the CLI, NSGA-II for ``cost="j2"`` and
      the GA for ``"j1"``.
    - ``cpg``: the kind of CPG (``CPG_KINDS``, as the CLI's ``--cpg``) and ``feedback`` the
      feedback laws whose gains are searched too (``FEEDBACK_LAWS``, as ``--feedback``),
      each over its default ranges.
    - ``robot``: the :class:`Robot` to evolve a gait for (as the CLI's ``--robot``; default:
      the settings' robot, the one leg), put on the settings as
      ``settings.replace(robot=robot)`` does (its file's geometry, if any, becomes the leg
      geometry). The genes between its legs that it evolves (``robot.gene_names``:
      ``legs.phase``, ``legs.coupling``) are searched after the CPG and feedback genes.
    """
    if threads < 1:
        raise InvalidParameterError(f"threads = {threads} is invalid: expected at least 1 thread")
    if not 1 <= generations <= LIMITS["max_generations"]:
        error = InvalidParameterError(
            f"generations = {generations} is invalid: expected 1 to "
            f"{LIMITS['max_generations']} (every generation's statistics are kept)"
        )
        error.field = "generations"
        raise error
    optimizer = Optimizer(
        pop=pop,
        seed=seed,
        cost=cost,
        constraints=constraints,
        settings=settings,
        strategy=strategy,
        cpg=cpg,
        feedback=list(feedback),
        robot=robot,
    )
    if executor is None:
        reason = optimizer.run(generations, threads=threads, callback=callback)
    else:
        if chunk_size is not None and chunk_size < 1:
            raise InvalidParameterError(
                f"chunk_size = {chunk_size} is invalid: expected at least 1 genome per chunk"
            )
        size = chunk_size or max(1, -(-pop // threads))
        reason = _run_on_executor(optimizer, generations, executor, size, callback)
    return Result.of(optimizer, reason)
