"""The report of :mod:`cpgwalk.reproduce`: its tables, the discussion of the paper's claims,
``runs.csv`` and ``reproduction.md``. Its figures come from :mod:`._figures`, imported only
when :func:`write_report` draws them."""

from __future__ import annotations

import csv
import itertools
import platform
import subprocess
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

from .._cpgwalk import Settings, __version__
from ._run import (
    EXP1,
    EXP2,
    EXP3,
    WALKING_STEPS,
    Experiment,
    FrontRun,
    Plan,
    Run,
    _mean,
    _pm,
    _sd,
    best_known,
    best_of,
    gap,
    select,
    sweep_experiment,
)

#: The columns of each experiment's table in the report, in order.
TABLE_COLUMNS = (
    "population",
    "runs",
    "distance in 10 s (m)",
    "energy Σ(θ2²+θ3²)",
    "violation",
    "steps",
    "stride frequency (Hz)",
    "duty factor",
    "evaluations",
    "wall time (s)",
    "gap to best",
)


def _gaps(group: Sequence[Run], best: Run | None) -> str:
    """Mean ± sd of the gaps of the group's admitted runs, and the mean relative to the best
    cost; infeasible runs of a constrained experiment have no gap."""
    if best is None or not group:
        return "n/a (no feasible gait)"
    e = group[0].experiment
    gaps = [gap(r, best) for r in group if e.admits(r.costs)]
    if not gaps:
        return "n/a (all infeasible)"
    scale = abs(e.objective(best.costs))
    rel = f" ({100 * _mean(gaps) / scale:.0f} %)" if scale > 1e-12 else ""
    left = len(group) - len(gaps)
    return _pm(gaps, 0) + rel + (f", {left} infeasible left out" if left else "")


def _steps(n: int) -> str:
    return f"{n} step{'s' if n != 1 else ''}"


def _row(cells: Iterable[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def _violation(xs: Sequence[float]) -> str:
    if all(x == 0.0 for x in xs):
        return "0 (all runs)"
    return f"{_mean(xs):.3g} ± {_sd(xs):.3g} ({sum(x > 0 for x in xs)} > 0)"


def experiment_table(
    runs: Sequence[Run], experiment: Experiment, best: Run | None, pops: Sequence[int]
) -> list[str]:
    """The markdown table of one experiment, a row per population size."""
    lines = [_row(TABLE_COLUMNS), _row("---" for _ in TABLE_COLUMNS)]
    for pop in pops:
        g = select(runs, experiment, pop)
        if not g:
            continue
        distances = [r.costs.distance for r in g]
        lines.append(
            _row(
                [
                    str(pop),
                    str(len(g)),
                    f"{_pm(distances, 3)} [{min(distances):.3f}, {max(distances):.3f}]",
                    _pm([r.costs.energy for r in g], 0),
                    _violation([r.costs.violation for r in g]),
                    _pm([float(r.steps) for r in g], 1),
                    _pm([r.stride_frequency for r in g], 2),
                    _pm([r.duty_factor for r in g], 2),
                    f"{_mean(float(r.evaluations) for r in g):.0f}",
                    _pm([r.wall_time for r in g], 1),
                    _gaps(g, best),
                ]
            )
        )
    return lines


def sweep_table(runs: Sequence[Run], plan: Plan) -> list[str]:
    cols = (
        "w_E",
        "runs",
        "walking runs",
        "distance in 10 s (m)",
        "energy Σ(θ2²+θ3²)",
        "violation",
        "J2 of the GA's best",
        "best J2 any run found (its distance, source)",
        "gap to best",
    )
    lines = [_row(cols), _row("---" for _ in cols)]
    for w in plan.weights:
        e = sweep_experiment(w)
        g = select(runs, e, plan.sweep_pop)
        b = best_known(runs, e)
        if not g:
            continue
        found = (
            "none feasible"
            if b is None
            else (f"{e.objective(b.costs):.0f} ({b.costs.distance:.3f} m, {b.name})")
        )
        lines.append(
            _row(
                [
                    f"{w:g}",
                    str(len(g)),
                    str(sum(r.walks for r in g)),
                    _pm([r.costs.distance for r in g], 3),
                    _pm([r.costs.energy for r in g], 0),
                    _violation([r.costs.violation for r in g]),
                    _pm([r.cost for r in g], 0),
                    found,
                    _gaps(g, b),
                ]
            )
        )
    return lines


def _runs(k: int, n: int) -> str:
    return f"{k} of {n} run{'s' if n != 1 else ''}"


def _compare(a: Sequence[float], b: Sequence[float]) -> str:
    """Whether two groups' means differ by more than their spread over seeds."""
    spread = max(_sd(a), _sd(b))
    if len(a) < 2 or len(b) < 2:
        return "one seed each, so no spread to compare with"
    if abs(_mean(a) - _mean(b)) > spread:
        return "more than the spread over seeds"
    return "within the spread over seeds"


def claim_constraints(runs: Sequence[Run]) -> list[str]:
    """Claim: the constrained GA gives gaits that keep both angles positive (Figs. 8, 9)."""
    e2, e1 = select(runs, EXP2), select(runs, EXP1)
    if not e2:
        return []
    zero = [r for r in e2 if r.costs.violation == 0.0]
    out = [f"Experiment 2 ended with zero violation in {_runs(len(zero), len(e2))}"]
    if len(zero) == len(e2):
        out[0] += ", so the constrained GA keeps both angles non-negative as Figs. 8 and 9 show."
    else:
        worst = max(e2, key=lambda r: r.costs.violation)
        out[0] += (
            f"; {len(e2) - len(zero)} ended on an infeasible gait (largest "
            f"violation {worst.costs.violation:.3g}, {worst.name}), so the claim does "
            "not hold for every run."
        )
    t2, t3 = min(r.theta2_min for r in e2), min(r.theta3_min for r in e2)
    out.append(
        f"The smallest angles any experiment-2 gait reaches are θ2 = {t2:.3g} rad and "
        f"θ3 = {t3:.3g} rad."
    )
    if min(t2, t3) == 0.0:
        out[-1] += (
            " An angle of exactly 0 costs no violation (the straight knee is the "
            'leg\'s rest pose), so "positive" is met as "non-negative".'
        )
    if e1:
        neg = [r for r in e1 if r.costs.violation > 0.0]
        d1, d2 = [r.costs.distance for r in e1], [r.costs.distance for r in e2]
        more = "further" if _mean(d1) > _mean(d2) else "less far"
        out.append(
            f"Without constraints (experiment 1) {_runs(len(neg), len(e1))} use negative "
            f"angles, and the gaits walk {more} on average ({_mean(d1):.3f} m against "
            f"{_mean(d2):.3f} m with the constraints, {_compare(d1, d2)})."
        )
    return out


def claim_energy(runs: Sequence[Run], plan: Plan) -> list[str]:
    """Claim: the energy term of J2 gives gaits that cover less ground in 10 s (Figs. 10, 11)."""
    e2, e3 = select(runs, EXP2), select(runs, EXP3)
    if not e2 or not e3:
        return []
    pairs = [(a, b) for a in e3 for b in e2 if (a.pop, a.seed) == (b.pop, b.seed)]
    less = sum(a.costs.distance < b.costs.distance for a, b in pairs)
    d3, d2 = [r.costs.distance for r in e3], [r.costs.distance for r in e2]
    walkers = [r for r in e3 if r.walks]
    out = [
        (
            f"Experiment 3 (J2, w_E = 1) travelled less than experiment 2 (J1) of the same "
            f"population and seed in {less} of {len(pairs)} pairs: {_pm(d3, 3)} m against "
            f"{_pm(d2, 3)} m."
        )
    ]
    if less == len(pairs):
        out[0] += " In that sense the paper's claim holds."
    best3 = best_known(runs, EXP3)
    most = max(r.steps for r in e3)
    if not walkers:
        out.append(
            f"But at w_E = 1 none of the {len(e3)} J2 runs walks "
            f"({'not one step' if most == 0 else f'at most {_steps(most)}'}): "
            "every run ends on a gait that keeps the leg standing."
        )
    else:
        out.append(f"At w_E = 1, {_runs(len(walkers), len(e3))} found a walking gait.")
    standing = [r for r in e3 if not r.walks]
    if best3 is not None:
        kind = "walks" if best3.walks else "does not walk"
        out.append(
            f"The best gait any run found for J2 at w_E = 1 ({best3.name}, "
            f"J2 = {EXP3.objective(best3.costs):.0f}) {kind} "
            f"({best3.costs.distance:.3f} m)."
        )
        best2 = best_known(runs, EXP2)
        if best2 is not None and best2.walks and not best3.walks:
            out[-1] += (
                f" The best experiment-2 walker ({best2.name}, "
                f"{best2.costs.distance:.3f} m) scores J2 = "
                f"{EXP3.objective(best2.costs):.0f} there, worse: in metres and radians "
                "the energy sum of a walk outweighs its Σ x_b, so at w_E = 1 standing "
                "still beats walking on J2. The energy term does not shorten the walk, "
                "it removes it."
            )
            why = "presumably its energy term weighed less, in units it does not give"
        elif best3.walks and standing:
            stand = min(standing, key=lambda r: r.cost)
            margin = stand.cost - EXP3.objective(best3.costs)
            out[-1] += (
                f" So at w_E = 1 walking does beat standing on J2, by {margin:.0f} "
                f"({100 * margin / abs(stand.cost):.0f} % of the best standing gait's "
                f"{stand.cost:.0f}), yet {_runs(len(standing), len(e3))} of J2 ended "
                f"standing and the walker came from the {best3.experiment.cost_label} "
                "search: the search trap of the reference model."
            )
            why = (
                "its GA may have escaped the trap, or weighed the energy term less (the "
                "paper gives no units)"
            )
        else:
            why = "the paper gives no units for the energy term"
        if not walkers:
            out.append(
                "This differs from the paper, whose Figs. 10 and 11 and the sentence "
                "'energy terms … reduce the displacement' describe a J2 gait that still "
                f"moves, less far: {why}."
            )
    e2_by = {(r.pop, r.seed): r for r in e2}
    shorter = [
        r
        for w in plan.weights
        for r in select(runs, sweep_experiment(w))
        if r.walks
        and (r.pop, r.seed) in e2_by
        and r.costs.distance < e2_by[(r.pop, r.seed)].costs.distance
    ]
    if shorter:
        ws = sorted({r.experiment.energy_weight for r in shorter})
        out.append(
            "Gaits like the paper's, J2 walkers that cover less ground than the J1 gait "
            f"of the same seed, appear in {len(shorter)} run"
            f"{'s' if len(shorter) != 1 else ''} at w_E = " + ", ".join(f"{w:g}" for w in ws) + "."
        )
    sweep = [(w, select(runs, sweep_experiment(w), plan.sweep_pop)) for w in plan.weights]
    sweep = [(w, g) for w, g in sweep if g]
    if len(sweep) > 1:
        means = [_mean(r.costs.distance for r in g) for _, g in sweep]
        shape = (
            "falls as the weight grows"
            if all(a >= b for a, b in itertools.pairwise(means))
            else "does not fall steadily with the weight"
        )
        points = [f"{m:.3f} m at {w:g}" for (w, _), m in zip(sweep, means, strict=True)]
        out.append(f"Across the sweep the mean distance {shape}: {', '.join(points)}.")
        trapped = []
        for w, g in sweep:
            b = best_known(runs, sweep_experiment(w))
            if b is not None and b.walks and sum(r.walks for r in g) < len(g):
                trapped.append(
                    f"{w:g} ({sum(r.walks for r in g)} of {len(g)} runs walk; best: "
                    f"{b.name}, {b.costs.distance:.3f} m)"
                )
        if trapped:
            out.append(
                "The search trap shows where the best J2 gait any run found walks but "
                "some J2 runs settled on standing or a single step, at w_E = "
                + "; ".join(trapped)
                + ". There the shorter J2 distance is partly the "
                "GA's failure, not the energy term's effect."
            )
        j1 = {r.seed: r for r in select(runs, EXP2, plan.sweep_pop)}
        further = [
            r
            for _, g in sweep
            for r in g
            if r.seed in j1 and r.costs.distance > j1[r.seed].costs.distance
        ]
        n = sum(len(g) for _, g in sweep if g)
        if further:
            out.append(
                f"In {_runs(len(further), n)} of the sweep a J2 gait walked further than "
                f"the J1 gait of the same seed ({', '.join(r.name for r in further)}): "
                "J2 only adds a positive term to J1, so this is a weak J1 search in "
                "that seed, not a property of J2."
            )
        else:
            out.append(
                f"No J2 run of the sweep ({n} runs) walked further than the J1 run of "
                "the same seed and population."
            )
    return out


def _mean_gap(group: Sequence[Run], best: Run | None) -> str:
    gaps = [gap(r, best) for r in group if r.experiment.admits(r.costs)]
    return f"{_mean(gaps):.0f}" if best is not None and gaps else "n/a"


def claim_population(runs: Sequence[Run], plan: Plan) -> list[str]:
    """Claim: more individuals cost more computation time (and what they buy)."""
    lo, hi = min(plan.pops), max(plan.pops)
    out = []
    grew = 0
    experiments = [e for e in (EXP1, EXP2, EXP3) if select(runs, e)]
    for e in experiments:
        times = [_mean(r.wall_time for r in select(runs, e, p)) for p in sorted(plan.pops)]
        grew += all(a < b for a, b in itertools.pairwise(times))
    out.append(
        f"The mean wall time grew with the population in {grew} of {len(experiments)} "
        f"experiments{', as the paper says' if grew == len(experiments) else ''}."
    )
    for e in experiments:
        a, b = select(runs, e, lo), select(runs, e, hi)
        best = best_known(runs, e)
        ta, tb = _mean(r.wall_time for r in a), _mean(r.wall_time for r in b)
        ea, eb = _mean(float(r.evaluations) for r in a), _mean(float(r.evaluations) for r in b)
        ca, cb = [r.cost for r in a], [r.cost for r in b]
        tol = 1e-9 * max(abs(_mean(ca)), abs(_mean(cb)), 1.0)
        verdict = (
            "the same"
            if abs(_mean(cb) - _mean(ca)) <= tol
            else "better"
            if _mean(cb) < _mean(ca)
            else "no better"
        )
        per_pop = ", ".join(
            f"{_mean(r.cost for r in select(runs, e, p)):.0f} at {p}"
            for p in sorted(plan.pops)
            if select(runs, e, p)
        )
        text = (
            f"Experiment {e.key[-1]}: {lo} → {hi} individuals took {tb / ta:.1f}× the wall "
            f"time ({ta:.1f} s → {tb:.1f} s) for {eb / ea:.1f}× the evaluations; the final "
            f"{e.cost_label} was {verdict} on average ({_mean(ca):.0f} → {_mean(cb):.0f}, "
            f"{_compare(ca, cb)}), the mean gap to the best gait any run found "
            f"{_mean_gap(a, best)} → {_mean_gap(b, best)} (mean final cost per population: "
            f"{per_pop})"
        )
        # the larger population at the smaller one's whole budget
        budget = [r.history_best[r.history_evaluations <= ea] for r in b]
        if all(len(x) for x in budget):
            at = _mean(float(x[-1]) for x in budget)
            cmp = (
                "the same as"
                if abs(at - _mean(ca)) <= tol
                else "better than"
                if at < _mean(ca)
                else "no better than"
            )
            text += (
                f"; after the evaluations of a {lo}-individual run ({ea:.0f}) the "
                f"{hi}-individual runs stood at {at:.0f}, {cmp} the {lo}-individual "
                "runs' end"
            )
        text += "."
        if best is not None:
            text += f" The best gait any run found on this cost came from {best.name}."
        out.append(text)
    return out


def claim_search(runs: Sequence[Run], plan: Plan) -> list[str]:
    """How far each GA run ends from the best gait any run found, per experiment."""
    out = []
    for e in [EXP1, EXP2, EXP3] + [sweep_experiment(w) for w in plan.weights if w != 1.0]:
        group, best = select(runs, e), best_known(runs, e)
        admitted = [r for r in group if e.admits(r.costs)]
        if not group or best is None or not admitted:
            continue
        scale = abs(e.objective(best.costs)) or 1.0
        rel = [gap(r, best) / scale for r in admitted]
        worst = max(admitted, key=lambda r: gap(r, best))
        near = sum(x <= 0.05 for x in rel)
        label = (
            f"Experiment {e.key[-1]}"
            if e in (EXP1, EXP2, EXP3)
            else f"At w_E = {e.energy_weight:g}"
        )
        out.append(
            f"{label}: {_runs(near, len(group))} end within 5 % of the best "
            f"{e.cost_label} any run found ({best.name}); the worst feasible one, "
            f"{worst.name}, is {100 * max(rel):.0f} % off."
        )
    if out:
        out.append(
            "A single GA run of this size is therefore a sample of the search, not the "
            "optimum: read the tables' spread before comparing two costs."
        )
    return out


def discussion(runs: Sequence[Run], plan: Plan) -> dict[str, list[str]]:
    """The report's sentences on each claim of the paper, chosen from the measured values."""
    energy = "The energy term in J2 gives gaits that cover less ground in 10 s (Figs. 10, 11)"
    return {
        "Constrained gaits keep both angles positive (Figs. 8, 9)": claim_constraints(runs),
        energy: claim_energy(runs, plan),
        "A larger population costs more time (section 6)": claim_population(runs, plan),
        "How far each GA run is from the best gait any run found": claim_search(runs, plan),
    }


def front_sections(
    fronts: Sequence[FrontRun], runs: Sequence[Run], plan: Plan, fig_dir: Path
) -> list[str]:
    """The report's NSGA-II section: the lowest-J2 gait of each seed's front against the GA's
    experiment 3, the sweep read off the fronts, and the Pareto figure."""
    rel = fig_dir.name
    ga = {r.seed: r for r in select(runs, EXP3, plan.sweep_pop)}
    walkers = [f for f in fronts if f.walks]
    lines = [
        "## J2 by NSGA-II: the front of distance against energy",
        "",
        (
            f"`cpgwalk evolve --cost j2` runs NSGA-II by default (population {plan.sweep_pop}, "
            f"{plan.generations} generations, `gait::nsga2_config`: the GA's operators and a "
            "warm-up of 40 generations on J1), not the paper's GA: it keeps every feasible "
            "non-dominated gait of J1 against the energy sum and reports the one with the "
            "lowest J2. One run per seed. Its lowest-J2 gait at w_E = 1 walks in "
            f"{len(walkers)} of {len(fronts)} seeds, where the GA on J2 (experiment 3, same "
            f"population and seeds) walks in {sum(r.walks for r in ga.values())} of "
            f"{len(ga)}: the standing pose the GA ends on is the front's low-energy end, and "
            "NSGA-II keeps the walkers at the other end whatever their energy, so J2 can "
            "pick a walker once one beats standing. Walking J2 gaits cover less ground than "
            "the J1 gaits, as the paper's Figs. 10 and 11 show; the comparison with the GA "
            "is of two searches, not of the model."
        ),
        "",
        _row(
            [
                "seed",
                "front size",
                "hypervolume",
                "lowest J2 (w_E = 1)",
                "distance (m)",
                "energy",
                "steps",
                "GA's J2 (exp3)",
                "GA's distance (m)",
            ]
        ),
        _row(["---"] * 9),
    ]
    for f in fronts:
        g = ga.get(f.seed)
        lines.append(
            _row(
                [
                    str(f.seed),
                    str(len(f.front)),
                    f"{f.front.hypervolume():.3g}",
                    f"{f.costs.j2:.1f}",
                    f"{f.costs.distance:.3f}",
                    f"{f.costs.energy:.0f}",
                    str(f.steps),
                    f"{g.costs.j2:.1f}" if g else "n/a",
                    f"{g.costs.distance:.3f}" if g else "n/a",
                ]
            )
        )
    lines += [
        "",
        (
            "The sweep read off the same fronts: at each weight, every seed's front "
            "member with the lowest J1 + w_E · energy (no new search)."
        ),
        "",
        _row(
            [
                "w_E",
                "distance (m), mean ± sd",
                "energy, mean ± sd",
                "seeds whose pick moves > 0.1 m",
                "GA runs of the sweep that walk",
            ]
        ),
        _row(["---"] * 5),
    ]
    for w in plan.weights:
        picks = [(f, f.pick(w)) for f in fronts]
        dist = [float(f.front.distance[i]) for f, i in picks if i is not None]
        energy = [float(f.front.energy[i]) for f, i in picks if i is not None]
        sweep = select(runs, sweep_experiment(w), plan.sweep_pop)
        lines.append(
            _row(
                [
                    f"{w:g}",
                    _pm(dist, 3) if dist else "n/a",
                    _pm(energy, 0) if energy else "n/a",
                    f"{sum(d > 0.1 for d in dist)} of {len(fronts)}",
                    f"{sum(r.walks for r in sweep)} of {len(sweep)}",
                ]
            )
        )
    best = min(fronts, key=lambda f: (len(f.front) == 0, f.costs.j2))
    from . import _figures  # matplotlib, only now that it draws

    png = _figures.pareto_figure(best, plan, fig_dir / "pareto.png")
    best.gait.save(fig_dir / "nsga2_best.json")
    lines += [
        "",
        (
            f"Best of them: seed {best.seed}, J2 = {best.costs.j2:.1f}, "
            f"{best.costs.distance:.3f} m in 10 s, {_steps(best.steps)} "
            f"(`{rel}/nsga2_best.json`)."
        ),
        "",
        f"![Pareto front]({rel}/{png})",
        "",
    ]
    return lines


def write_csv(runs: Sequence[Run], path: Path) -> None:
    """One row per run: configuration, costs, metrics, evaluations, wall time."""
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            [
                "experiment",
                "cost",
                "constraints",
                "energy_weight",
                "pop",
                "seed",
                "objective",
                "j1",
                "j2",
                "energy",
                "violation",
                "distance",
                "steps",
                "stride_frequency",
                "duty_factor",
                "theta2_min",
                "theta3_min",
                "evaluations",
                "generations",
                "wall_time_s",
            ]
        )
        for r in runs:
            e, c = r.experiment, r.costs
            w.writerow(
                [
                    e.key,
                    e.cost,
                    int(e.constraints),
                    e.energy_weight,
                    r.pop,
                    r.seed,
                    repr(r.cost),
                    repr(c.j1),
                    repr(c.j2),
                    repr(c.energy),
                    repr(c.violation),
                    repr(c.distance),
                    r.steps,
                    repr(r.stride_frequency),
                    repr(r.duty_factor),
                    repr(r.theta2_min),
                    repr(r.theta3_min),
                    r.evaluations,
                    r.generations,
                    f"{r.wall_time:.3f}",
                ]
            )


def _git_commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
            cwd=Path(__file__).parent,
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() or "unknown"


def write_report(
    runs: Sequence[Run],
    plan: Plan,
    out: Path,
    command: str,
    started: float,
    fronts: Sequence[FrontRun] = (),
) -> Path:
    """Writes ``out/reproduction.md`` and its figures and data in ``out/reproduction/``;
    ``started`` is the command's start (``time.perf_counter()``), for its wall time;
    ``fronts`` are the NSGA-II runs (:func:`run_fronts`), their section left out if none."""
    from . import _figures  # matplotlib, only now that it draws

    fig_dir = out / "reproduction"
    fig_dir.mkdir(parents=True, exist_ok=True)
    rel = fig_dir.name
    write_csv(runs, fig_dir / "runs.csv")
    s = Settings()
    lines = []
    if plan.quick:
        lines += [
            (
                "> **Quick mode**: tiny populations and few generations, to test the "
                "pipeline. These numbers say nothing about the paper."
            ),
            "",
        ]
    lines += [
        (
            f"- Model: the reference model (`Settings()`): {s.duration:g} s at dt = {s.dt:g} s, "
            f"pulses every {s.pulse_period:g} s for {s.pulse_width:g} s, L1 = L2 = {s.l1:g} m, "
            f"h = {s.hip_height:g} m."
        ),
        (
            f"- GA: cpgwalk {__version__} (commit {_git_commit()}), strategy `ga`, "
            f"{plan.generations} generations, populations {', '.join(map(str, plan.pops))}, seeds "
            f"{', '.join(map(str, plan.seeds))} for experiments 1–3; the w_E sweep at population "
            f"{plan.sweep_pop} with seeds {', '.join(map(str, plan.sweep_seeds))} "
            "(its w_E = 1 runs are experiment 3's). Every number but the wall times is the same "
            "bit for bit on a rerun."
        ),
        (
            "- Tables: mean ± standard deviation over seeds; distance also [min, max]. "
            "*Energy* is the unweighted sum Σ(θ2²+θ3²) over the 10 000 samples (J2 adds w_E times "
            "it). *Gap to best*: how much worse the run's cost is than the best gait **any** run "
            "found on that experiment's cost (gaits of other experiments re-scored, infeasible "
            "ones excluded where constrained), with that mean gap relative to the best cost. "
            f"A gait *walks* if it makes at least {WALKING_STEPS} steps."
        ),
        (
            "- The paper reports figures but no numbers, so the comparison below is with its "
            "qualitative claims."
        ),
        "",
        "## The paper's claims against the measurements",
        "",
    ]
    for claim, sentences in discussion(runs, plan).items():
        lines += [f"**{claim}.** " + " ".join(sentences), ""]
    experiments = [
        (EXP1, "Fig. 7: J1, no constraints"),
        (EXP2, "Figs. 8 and 9: J1 with θ2 > 0, θ3 > 0"),
        (EXP3, "Figs. 10 and 11: J2 with the constraints, w_E = 1"),
    ]
    for n, (e, heading) in enumerate(experiments, 1):
        group = select(runs, e)
        if not group:
            continue
        best = best_known(runs, e)
        mine = best_of(group)
        lines += [f"## Experiment {n} — {heading}", ""]
        lines += [*experiment_table(runs, e, best, plan.pops), ""]
        gait_png = _figures.gait_figure(mine, group, fig_dir / f"{e.key}_gait.png")
        conv_png = _figures.convergence_figure(e, group, best, fig_dir / f"{e.key}_convergence.png")
        mine.gait.save(fig_dir / f"{e.key}_best.json")
        lines += [
            (
                f"Best gait of the experiment: {mine.name}, {e.cost_label} = {mine.cost:.1f}, "
                f"{mine.costs.distance:.3f} m in 10 s, {_steps(mine.steps)}, violation "
                f"{mine.costs.violation:.3g} (`{rel}/{e.key}_best.json`)."
            ),
            "",
            f"![{e.key} gait]({rel}/{gait_png})",
            "",
            f"![{e.key} convergence]({rel}/{conv_png})",
            "",
        ]
    if any(select(runs, sweep_experiment(w), plan.sweep_pop) for w in plan.weights):
        lines += [
            "## The energy weight w_E (J2 with the constraints)",
            "",
            (
                "The paper writes J2 without a weight and without units; in metres and "
                "radians the energy term dwarfs Σ x_b, so the weight decides what J2 means. "
                f"Population {plan.sweep_pop}, {plan.generations} generations, one run per "
                "seed and weight."
            ),
            "",
        ]
        lines += [*sweep_table(runs, plan), ""]
        sweep_png = _figures.sweep_figure(runs, plan, fig_dir / "sweep.png")
        displacement_png = _figures.sweep_displacement_figure(
            runs, plan, fig_dir / "sweep_displacement.png"
        )
        lines += [
            f"![w_E sweep]({rel}/{sweep_png})",
            "",
            f"![displacement per cost]({rel}/{displacement_png})",
            "",
        ]
    if fronts:
        lines += front_sections(fronts, runs, plan, fig_dir)
    lines += [
        "## Files",
        "",
        (
            f"`{rel}/runs.csv` has one row per run (costs, metrics, evaluations, wall time; "
            f"floats round-trip); `{rel}/*_best.json` are the best gaits, for "
            "`cpgwalk inspect` or `cpgwalk.load_gait`."
        ),
        "",
    ]
    wall = time.perf_counter() - started
    runs_wall = sum(r.wall_time for r in runs)
    head = [
        "# Does cpgwalk reproduce the paper?",
        "",
        "Generated by `" + command + "` — do not edit by hand; rerun the command instead. "
        f"It took {wall / 60:.1f} min ({wall:.0f} s) of wall time, {runs_wall:.0f} s of "
        f"it in the {len(runs)} GA runs, on {platform.machine()} with the GA's evaluations "
        f"on {plan.threads} threads and the runs one after another (wall times depend on "
        "the machine and its load; the evaluations do not).",
        "",
    ]
    report = out / "reproduction.md"
    report.write_text("\n".join(head + lines))
    return report
