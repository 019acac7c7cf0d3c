"""The experiments of :mod:`cpgwalk.reproduce`: what to run (:class:`Plan`), running it
(:func:`run_plan`, :func:`run_fronts`) and the statistics over runs. Draws nothing."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from .._cpgwalk import Costs, Gait, Settings
from .._evolve import evolve
from .._pareto import Front

#: The energy weights of the J2 sweep (the paper's w_E = 1 last).
SWEEP = (0.003, 0.01, 0.03, 0.1, 0.3, 1.0)

#: A gait "walks" if it makes at least this many steps: it lifts the foot and sets it down
#: again at least once (a step is a stance phase that moves the body forward > 0.1 mm).
WALKING_STEPS = 2


@dataclass(frozen=True)
class Experiment:
    """One of the paper's settings: a cost, with or without the angle constraints."""

    key: str
    title: str
    figures: str
    cost: str
    constraints: bool
    energy_weight: float = 1.0

    def objective(self, costs: Costs) -> float:
        """The cost this experiment minimises, for any gait's costs (J2 re-weighted)."""
        if self.cost == "j1":
            return costs.j1
        return costs.j1 + self.energy_weight * costs.energy

    def admits(self, costs: Costs) -> bool:
        """Whether a gait competes in this experiment (feasible, if constrained)."""
        return not self.constraints or costs.violation == 0.0

    @property
    def cost_label(self) -> str:
        return "J1" if self.cost == "j1" else f"J2 (w_E = {self.energy_weight:g})"


EXP1 = Experiment("exp1", "J1 without constraints", "Fig. 7", "j1", False)
EXP2 = Experiment("exp2", "J1 with θ2 > 0, θ3 > 0", "Figs. 8 and 9", "j1", True)
EXP3 = Experiment("exp3", "J2 with the constraints, w_E = 1", "Figs. 10 and 11", "j2", True)


def sweep_experiment(weight: float) -> Experiment:
    """J2 with the constraints at energy weight ``weight`` (``w_E = 1`` is experiment 3)."""
    if weight == 1.0:
        return EXP3
    return Experiment(
        f"w{weight:g}",
        f"J2 with the constraints, w_E = {weight:g}",
        "Figs. 10 and 11",
        "j2",
        True,
        weight,
    )


@dataclass(frozen=True)
class Plan:
    """What to run: population sizes, seeds, generations and the J2 sweep."""

    pops: tuple[int, ...]
    seeds: tuple[int, ...]
    generations: int
    weights: tuple[float, ...]
    sweep_pop: int
    sweep_seeds: tuple[int, ...]
    quick: bool = False
    threads: int = 2

    @staticmethod
    def full(seeds: int = 5, sweep_seeds: int | None = None) -> Plan:
        return Plan(
            pops=(20, 30, 50),
            seeds=tuple(range(1, seeds + 1)),
            generations=100,
            weights=SWEEP,
            sweep_pop=50,
            sweep_seeds=tuple(range(1, (sweep_seeds or seeds) + 1)),
        )

    @staticmethod
    def quick_plan() -> Plan:
        return Plan(
            pops=(10, 16),
            seeds=(1,),
            generations=10,
            weights=(0.01, 1.0),
            sweep_pop=16,
            sweep_seeds=(1,),
            quick=True,
        )

    def jobs(self) -> list[tuple[Experiment, int, int]]:
        """Every (experiment, population, seed) to run, in order, without repeats."""
        jobs = [(e, p, s) for e in (EXP1, EXP2, EXP3) for p in self.pops for s in self.seeds]
        for w in self.weights:
            for s in self.sweep_seeds:
                job = (sweep_experiment(w), self.sweep_pop, s)
                if job not in jobs:
                    jobs.append(job)
        return jobs


@dataclass(frozen=True)
class Run:
    """One GA run's outcome: its best gait, that gait's costs and metrics, and its cost."""

    experiment: Experiment
    pop: int
    seed: int
    gait: Gait
    costs: Costs
    steps: int
    stride_frequency: float
    duty_factor: float
    theta2_min: float
    theta3_min: float
    evaluations: int
    generations: int
    wall_time: float
    history_evaluations: npt.NDArray[np.float64] = field(repr=False)
    history_best: npt.NDArray[np.float64] = field(repr=False)

    @property
    def cost(self) -> float:
        return self.experiment.objective(self.costs)

    @property
    def walks(self) -> bool:
        return self.steps >= WALKING_STEPS

    @property
    def name(self) -> str:
        return f"{self.experiment.key} pop {self.pop} seed {self.seed}"


def run_one(experiment: Experiment, pop: int, seed: int, plan: Plan) -> Run:
    """Evolves one gait and measures it."""
    settings = Settings(energy_weight=experiment.energy_weight)
    start = time.perf_counter()
    # The paper's GA in every experiment (J2's own default, NSGA-II, is not the paper's).
    result = evolve(
        pop=pop,
        generations=plan.generations,
        threads=plan.threads,
        cost=experiment.cost,
        constraints=experiment.constraints,
        seed=seed,
        settings=settings,
        strategy="ga",
    )
    wall = time.perf_counter() - start
    trace = result.best.simulate()
    m = trace.metrics
    return Run(
        experiment=experiment,
        pop=pop,
        seed=seed,
        gait=result.best,
        costs=trace.costs,
        steps=m.steps,
        stride_frequency=m.stride_frequency,
        duty_factor=m.duty_factor,
        theta2_min=m.theta2_range[0],
        theta3_min=m.theta3_range[0],
        evaluations=result.evaluations,
        generations=result.generations,
        wall_time=wall,
        history_evaluations=np.asarray(result.history["evaluations"], dtype=np.float64),
        history_best=np.asarray(result.history["best_cost"], dtype=np.float64),
    )


def run_plan(plan: Plan, log: Callable[[str], object] = print) -> list[Run]:
    """Runs every job of ``plan`` sequentially, logging one line per run."""
    jobs = plan.jobs()
    runs = []
    for i, (experiment, pop, seed) in enumerate(jobs, 1):
        run = run_one(experiment, pop, seed, plan)
        runs.append(run)
        log(
            f"[{i}/{len(jobs)}] {run.name}: {experiment.cost_label} = {run.cost:.1f}, "
            f"distance {run.costs.distance:.3f} m, violation {run.costs.violation:.3g}, "
            f"{run.wall_time:.1f} s"
        )
    return runs


@dataclass(frozen=True)
class FrontRun:
    """One NSGA-II run on (J1, energy) with the constraints: its front, and its lowest-J2 gait
    at ``w_E = 1`` (what ``cpgwalk evolve --cost j2`` reports) with that gait's metrics."""

    seed: int
    front: Front
    gait: Gait
    costs: Costs
    steps: int
    evaluations: int
    wall_time: float

    @property
    def walks(self) -> bool:
        return self.steps >= WALKING_STEPS

    def pick(self, weight: float) -> int | None:
        """The front's gait with the lowest J2 at ``weight`` (``None``: an empty front)."""
        return self.front.best_index(weight) if len(self.front) else None


def run_fronts(plan: Plan, log: Callable[[str], object] = print) -> list[FrontRun]:
    """NSGA-II (the default search of ``cost="j2"``) once per sweep seed."""
    out = []
    for seed in plan.sweep_seeds:
        start = time.perf_counter()
        result = evolve(
            pop=plan.sweep_pop,
            generations=plan.generations,
            threads=plan.threads,
            cost="j2",
            constraints=True,
            seed=seed,
            settings=Settings(),
            strategy="nsga2",
        )
        wall = time.perf_counter() - start
        assert result.front is not None
        trace = result.best.simulate()
        run = FrontRun(
            seed=seed,
            front=result.front,
            gait=result.best,
            costs=trace.costs,
            steps=trace.metrics.steps,
            evaluations=result.evaluations,
            wall_time=wall,
        )
        out.append(run)
        log(
            f"[nsga2 seed {seed}] front of {len(run.front)}, lowest J2 = {run.costs.j2:.1f}, "
            f"distance {run.costs.distance:.3f} m, {wall:.1f} s"
        )
    return out


# Statistics -----------------------------------------------------------------------------


def _mean(xs: Iterable[float]) -> float:
    return statistics.fmean(xs)


def _sd(xs: Sequence[float]) -> float:
    return statistics.stdev(xs) if len(xs) > 1 else 0.0


def _pm(xs: Sequence[float], digits: int) -> str:
    return f"{_mean(xs):.{digits}f} ± {_sd(xs):.{digits}f}"


def select(runs: Iterable[Run], experiment: Experiment, pop: int | None = None) -> list[Run]:
    """The runs of ``experiment`` (at population ``pop``), in seed order."""
    return [r for r in runs if r.experiment == experiment and (pop is None or r.pop == pop)]


def best_of(runs: Sequence[Run]) -> Run:
    """The best of runs of one experiment by Deb's rules: least violation if constrained,
    then least cost."""

    def rank(r: Run) -> tuple[float, float]:
        return (r.costs.violation if r.experiment.constraints else 0.0, r.cost)

    return min(runs, key=rank)


def best_known(runs: Sequence[Run], experiment: Experiment) -> Run | None:
    """The run whose gait scores best on ``experiment``'s cost among every gait any run found
    (J2 re-weighted; infeasible gaits excluded if the experiment is constrained)."""
    eligible = [r for r in runs if experiment.admits(r.costs)]
    return min(eligible, key=lambda r: experiment.objective(r.costs), default=None)


def gap(run: Run, best: Run | None) -> float:
    """How much worse ``run``'s cost is than the best known gait's, on its experiment's cost."""
    if best is None:
        return float("nan")
    return run.cost - run.experiment.objective(best.costs)
