"""The adaptation table of docs/repertoire.md: on the mock bench (simulated time) undamaged
and with each damage scenario of benches/damage/, `cpgwalk adapt` over a repertoire beside
`cpgwalk evolve --device` at the same budget of 12 trials (from the repertoire's best gait,
the box of its default radius around it), seeds 1..N, against an oracle: the best of
`cpgwalk evolve --model dynamic --bench DAMAGED --pop 50 --threads 2` (seeds 1-3), each run as
a trial on the damaged mock (the median of three mock seeds), and the map's favourite there.

Every figure is a trial's performance, -J1 of the walk as the bench scores it (5 s trials in the
default calibration's IR window): higher is better, and a walk braked at the window's edge
keeps its position there.

    python python/benchmarks/adaptation.py --repertoire runs/rep [--seeds 10] \\
        [--json results/adaptation.json]
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import subprocess
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = ["undamaged", "weak-knee", "slippery-foot", "heavy-carriage", "dead-fsr"]
TRIALS = 12


def cli() -> Path:
    for profile in ("ci", "release"):
        exe = REPO / "target" / profile / "cpgwalk"
        if exe.is_file():
            return exe
    raise SystemExit("build the CLI first: cargo build --profile ci -p cpgwalk")


def bench_args(scenario: str) -> list[str]:
    if scenario == "undamaged":
        return []
    return ["--mock-bench", str(REPO / "benches" / "damage" / f"{scenario}.toml")]


def run(args: list[str], may_fail: bool = False) -> str | None:
    """Runs the CLI; `None` when it succeeded, else its last error line (a bench session that
    stopped keeps the trials it did)."""
    out = subprocess.run([str(cli()), *args], capture_output=True, text=True)
    if out.returncode == 0:
        return None
    if not may_fail:
        raise SystemExit(f"cpgwalk {' '.join(args)}: {out.stderr}")
    return out.stderr.strip().splitlines()[-1][:400]


def trial_performances(run_dir: Path) -> list[float]:
    """Every trial's performance (-J1; a failed trial stands still: 0)."""
    with open(run_dir / "trials.csv", newline="") as f:
        return [-float(r["j1"]) if r["j1"] not in ("", "NaN") else 0.0 for r in csv.DictReader(f)]


def trialled(gait: Path, scenario: str, seed: int, tmp: Path) -> float:
    """One trial of `gait` on the (damaged) mock."""
    out = tmp / f"trial-{scenario}-{seed}-{gait.parent.name}"
    run(
        [
            "evolve",
            "--device",
            "mock",
            *bench_args(scenario),
            "--init",
            str(gait),
            "--evaluations",
            "1",
            "--seed",
            str(seed),
            "-q",
            "--out",
            str(out),
        ]
    )
    return trial_performances(out)[0]


def oracle(scenario: str, tmp: Path) -> float:
    best = float("-inf")
    for seed in (1, 2, 3):
        out = tmp / f"oracle-{scenario}-{seed}"
        args = [
            "evolve",
            "--model",
            "dynamic",
            "--pop",
            "50",
            "--threads",
            "2",
            "--seed",
            str(seed),
            "-q",
            "--out",
            str(out),
        ]
        if scenario != "undamaged":
            args += ["--bench", str(REPO / "benches" / "damage" / f"{scenario}.toml")]
        run(args)
        gait = out / "best.json"
        best = max(best, statistics.median(trialled(gait, scenario, s, tmp) for s in (1, 2, 3)))
    return best


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repertoire", type=Path, required=True)
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--json", type=Path)
    p.add_argument("--figure", type=Path, help="the adaptation curves (PNG)")
    a = p.parse_args()
    results = {}
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        favourite = a.repertoire / "best.json"
        for scenario in SCENARIOS:
            best_possible = oracle(scenario, tmp)
            fav = statistics.median(trialled(favourite, scenario, s, tmp) for s in (1, 2, 3))
            row = {"oracle": best_possible, "favourite": fav, "adapt": [], "evolve": []}
            for seed in range(1, a.seeds + 1):
                out = tmp / f"adapt-{scenario}-{seed}"
                error = run(
                    [
                        "adapt",
                        "--device",
                        "mock",
                        *bench_args(scenario),
                        "--repertoire",
                        str(a.repertoire),
                        "--trials",
                        str(TRIALS),
                        "--seed",
                        str(seed),
                        "-q",
                        "--out",
                        str(out),
                    ],
                    may_fail=True,
                )
                perf = trial_performances(out) or [0.0]
                row["adapt"].append(
                    {"trials": len(perf), "best": max(perf), "curve": perf, "error": error}
                )
                out = tmp / f"evolve-{scenario}-{seed}"
                error = run(
                    [
                        "evolve",
                        "--device",
                        "mock",
                        *bench_args(scenario),
                        "--init",
                        str(favourite),
                        "--evaluations",
                        str(TRIALS),
                        "--seed",
                        str(seed),
                        "-q",
                        "--out",
                        str(out),
                    ],
                    may_fail=True,
                )
                perf = trial_performances(out) or [0.0]
                row["evolve"].append(
                    {"trials": len(perf), "best": max(perf), "curve": perf, "error": error}
                )
            results[scenario] = row
            print(scenario, json.dumps(row), flush=True)
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(results, indent=1))
    if a.figure:
        figure(results, a.figure)
    print(
        "\n| bench | oracle | the map's favourite | adapt: trials (median, max) | adapt: best "
        "(median, min) | adapt: runs ≥ 80 % | evolve --device, 12 trials: best (median, min) "
        "| evolve: runs ≥ 80 % |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for scenario, r in results.items():
        o = r["oracle"]
        ad = [x["best"] / o for x in r["adapt"]]
        ev = [x["best"] / o for x in r["evolve"]]
        used = [x["trials"] for x in r["adapt"]]
        print(
            f"| {scenario} | {o:.0f} | {r['favourite'] / o:.2f} | {statistics.median(used):.0f}, "
            f"{max(used)} | {statistics.median(ad):.2f}, {min(ad):.2f} | "
            f"{sum(x >= 0.8 for x in ad)} of {len(ad)} | {statistics.median(ev):.2f}, "
            f"{min(ev):.2f} | {sum(x >= 0.8 for x in ev)} of {len(ev)} |"
        )


def best_so_far(curve: list[float], oracle: float) -> list[float]:
    """The best trial so far after each of `TRIALS` trials, as a fraction of the oracle (a run
    that stopped early keeps its best)."""
    out, best = [], float("-inf")
    for k in range(TRIALS):
        if k < len(curve):
            best = max(best, curve[k])
        out.append(best / oracle)
    return out


def figure(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(results), figsize=(3.2 * len(results), 3.2), sharey=True)
    for ax, (scenario, r) in zip(axes, results.items(), strict=True):
        for key, label, colour in (
            ("adapt", "adapt (ITE)", "C0"),
            ("evolve", "evolve --device", "C1"),
        ):
            curves = [best_so_far(x["curve"], r["oracle"]) for x in r[key]]
            median = [statistics.median(c[k] for c in curves) for k in range(TRIALS)]
            lo = [min(c[k] for c in curves) for k in range(TRIALS)]
            trials = range(1, TRIALS + 1)
            ax.plot(trials, median, color=colour, label=label)
            ax.fill_between(trials, lo, median, color=colour, alpha=0.15)
        ax.axhline(0.8, color="grey", lw=0.8, ls="--")
        ax.set_title(scenario)
        ax.set_xlabel("trials")
    axes[0].set_ylabel("best trial / oracle")
    fig.suptitle("median of 10 runs; shaded down to the worst run", fontsize=9)
    axes[0].legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
