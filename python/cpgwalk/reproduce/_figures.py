"""The figures of :mod:`cpgwalk.reproduce`, the only part of it that imports matplotlib (the
report imports this module when it draws)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .. import plot
from ._run import EXP2, Experiment, FrontRun, Plan, Run, _mean, best_known, select, sweep_experiment

_DPI = 90


def _save(fig: Figure, path: Path) -> str:
    fig.savefig(path, dpi=_DPI)
    return path.name


def gait_figure(best: Run, runs: Sequence[Run], path: Path) -> str:
    """Stick figure of the best gait (first 3 s) over the displacement of each seed's best."""
    fig = Figure(figsize=(9.0, 6.0), layout="constrained")
    top, bottom = fig.subplots(2, 1, height_ratios=(1.0, 1.2))
    trace = best.gait.simulate()
    plot.stick_figure(trace, every=0.05, end=3.0, ax=top)
    top.set_title(f"{best.experiment.key}: best gait ({best.name}), first 3 s, every 0.05 s")
    largest = max(r.pop for r in runs)
    others = [r for r in runs if r.pop == largest and r is not best]
    traces = [trace] + [r.gait.simulate() for r in others]
    labels = [f"best ({best.name})"] + [f"pop {r.pop} seed {r.seed}" for r in others]
    plot.displacement(traces, labels=labels, ax=bottom)
    for line in bottom.get_lines()[1:]:
        line.set_linewidth(0.8)
        line.set_alpha(0.6)
    bottom.set_title(
        "body displacement: the best gait, and each seed's best at the largest population"
    )
    bottom.legend(fontsize="x-small", loc="upper left")
    return _save(fig, path)


def _band(ax: Axes, x: npt.NDArray[np.float64], ys: npt.NDArray[np.float64], label: str) -> None:
    (line,) = ax.plot(x, np.median(ys, axis=0), lw=1.5, label=label)
    if len(ys) > 1:
        ax.fill_between(x, ys.min(axis=0), ys.max(axis=0), color=line.get_color(), alpha=0.2)


def convergence_figure(
    experiment: Experiment, runs: Sequence[Run], best: Run | None, path: Path
) -> str:
    """Best cost per generation and per evaluation, median over seeds with the min–max band,
    one colour per population size; the best known cost dashed."""
    fig = Figure(figsize=(9.0, 3.6), layout="constrained")
    by_gen, by_eval = fig.subplots(1, 2, sharey=True)
    for pop in sorted({r.pop for r in runs}):
        group = select(runs, experiment, pop)
        ys = np.vstack([r.history_best for r in group])
        gens = np.arange(1, ys.shape[1] + 1, dtype=np.float64)
        _band(by_gen, gens, ys, f"pop {pop} ({len(group)} seed{'s' if len(group) != 1 else ''})")
        _band(
            by_eval,
            np.median(np.vstack([r.history_evaluations for r in group]), axis=0),
            ys,
            f"pop {pop}",
        )
    for ax in (by_gen, by_eval):
        if best is not None:
            ax.axhline(
                experiment.objective(best.costs),
                color="0.3",
                ls="--",
                lw=0.8,
                label="best any run found",
            )
        ax.grid(alpha=0.3)
    by_gen.set_xlabel("generation")
    by_eval.set_xlabel("evaluations")
    by_gen.set_ylabel(f"best {experiment.cost_label}")
    by_gen.legend(fontsize="small")
    fig.suptitle(f"{experiment.key}: GA convergence (median over seeds, band = min to max)")
    return _save(fig, path)


def _distance(r: Run) -> float:
    return r.costs.distance


def _energy(r: Run) -> float:
    return r.costs.energy


def sweep_figure(runs: Sequence[Run], plan: Plan, path: Path) -> str:
    """Distance and energy of the J2 runs against w_E, with the J1 (constrained) runs'."""
    fig = Figure(figsize=(9.0, 3.6), layout="constrained")
    dist_ax, energy_ax = fig.subplots(1, 2)
    ws = np.asarray(plan.weights)
    groups = [select(runs, sweep_experiment(w), plan.sweep_pop) for w in plan.weights]
    j1 = select(runs, EXP2, plan.sweep_pop)
    panels: list[tuple[Axes, Callable[[Run], float], str]] = [
        (dist_ax, _distance, "distance in 10 s (m)"),
        (energy_ax, _energy, "energy Σ(θ2²+θ3²)"),
    ]
    for ax, value, label in panels:
        for w, group in zip(ws, groups, strict=True):
            ax.scatter(
                [w] * len(group), [value(r) for r in group], s=14, color="tab:blue", alpha=0.6
            )
        ax.plot(
            ws,
            [_mean(value(r) for r in g) for g in groups],
            color="tab:blue",
            label=f"J2 runs (pop {plan.sweep_pop}), mean",
        )
        best = [best_known(runs, sweep_experiment(w)) for w in plan.weights]
        ax.plot(
            ws,
            [value(b) if b else np.nan for b in best],
            "k--",
            lw=0.9,
            label="best J2 gait any run found",
        )
        if j1:
            ax.axhline(
                _mean(value(r) for r in j1),
                color="tab:orange",
                lw=1.0,
                label=f"experiment 2 (J1), pop {plan.sweep_pop}, mean",
            )
        ax.set_xscale("log")
        ax.set_xlabel("energy weight w_E")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    dist_ax.legend(fontsize="x-small")
    fig.suptitle("J2 with the constraints: what the energy weight does (dots: one seed each)")
    return _save(fig, path)


def sweep_displacement_figure(runs: Sequence[Run], plan: Plan, path: Path) -> str:
    """Displacement of the best gait each w_E's runs found, beside experiment 2's best."""
    traces, labels = [], []
    exp2_best = best_known(select(runs, EXP2), EXP2)
    if exp2_best is not None:
        traces.append(exp2_best.gait.simulate())
        labels.append(f"J1, constrained ({exp2_best.name})")
    for w in plan.weights:
        b = best_known(select(runs, sweep_experiment(w)), sweep_experiment(w))
        if b is not None:
            traces.append(b.gait.simulate())
            labels.append(f"J2, w_E = {w:g} ({b.name})")
    if traces:
        fig = plot.displacement(traces, labels=labels)
        ax = fig.axes[0]
        ax.legend(fontsize="x-small")
    else:
        fig = Figure(figsize=(7.0, 3.5), layout="constrained")
        ax = fig.add_subplot()
        ax.text(0.5, 0.5, "no feasible gait", ha="center", transform=ax.transAxes)
    ax.set_title("body displacement of the best feasible gait found per cost")
    return _save(fig, path)


def pareto_figure(best: FrontRun, plan: Plan, path: Path) -> str:
    """The front of the best NSGA-II run, with the ``J2 = const`` line of each weight >= 0.1."""
    fig = plot.pareto(best.front, weights=[w for w in plan.weights if w >= 0.1])
    fig.axes[0].set_title(
        f"NSGA-II seed {best.seed}: the feasible front, and for each w_E\n"
        "the J2 = const line through its lowest-J2 gait",
        fontsize="medium",
    )
    return _save(fig, path)
