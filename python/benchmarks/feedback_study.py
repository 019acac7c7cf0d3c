"""The study of docs/feedback.md: open-loop and feedback controllers, each evolved on the
nominal kinetic bench and over randomised benches, evaluated on the same 100 held-out
randomised benches.

    python python/benchmarks/feedback_study.py [--seeds 3] [--runs DIR] [--out docs/feedback]

Each controller is the CLI's standard dynamic job, ``cpgwalk evolve --model dynamic --pop 50
--threads 2 --seed S`` (GA, J1 with constraints, 100 generations), with ``--feedback
gate,load,slow,stretch,reset`` for the feedback controllers and ``--randomize 8`` (training
benches of seed 1001, the mean of the 9 costs) for the randomised ones; each best gait is then
``cpgwalk evaluate --benches 100`` (seed 1: benches none of them trained on). Runs already in
``--runs`` (a ``best.json`` there) are reused. ``--kinds`` adds the Matsuoka and Hopf CPGs
(``--cpg``), randomised, open loop and with feedback. Writes ``study.json`` and the figures into
``--out`` and prints the Markdown table.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

CONTROLLERS = {
    "open loop, nominal": ("ol_nom", []),
    "open loop, randomised": ("ol_rand", ["--randomize", "8"]),
    "feedback, nominal": ("fb_nom", ["--feedback", "gate,load,slow,stretch,reset"]),
    "feedback, randomised": (
        "fb_rand",
        ["--feedback", "gate,load,slow,stretch,reset", "--randomize", "8"],
    ),
}

# With --kinds: the other kinds of CPG, randomised, open loop and with feedback.
KINDS = {
    f"{kind}, {loop}, randomised": (
        f"{kind}_{tag}_rand",
        ["--cpg", kind, *laws, "--randomize", "8"],
    )
    for kind in ("matsuoka", "hopf")
    for loop, tag, laws in (
        ("open loop", "ol", []),
        ("feedback", "fb", ["--feedback", "gate,load,slow,stretch,reset"]),
    )
}


def cli() -> Path:
    for profile in ("release", "ci"):
        exe = REPO / "target" / profile / "cpgwalk"
        if exe.is_file():
            return exe
    raise SystemExit("build the CLI first: cargo build --release -p cpgwalk")


def run(*args: str) -> str:
    return subprocess.run([str(cli()), *args], check=True, capture_output=True, text=True).stdout


def evolve_and_evaluate(runs: Path, name: str, flags: list[str], seed: int) -> dict:
    out = runs / f"{name}_{seed}"
    if not (out / "best.json").is_file():
        run("evolve", "--model", "dynamic", "--pop", "50", "--threads", "2",
            "--seed", str(seed), *flags, "--out", str(out), "--quiet")  # fmt: skip
    if not (out / "eval.json").is_file():
        run("evaluate", "--params", str(out / "best.json"), "--benches", "100",
            "--json", str(out / "eval.json"))  # fmt: skip
    report = json.loads((out / "eval.json").read_text())
    gait = json.loads((out / "best.json").read_text())
    return {
        "seed": seed,
        "dir": str(out),
        "feedback": gait["genome"].get("feedback"),
        "nominal": report["nominal"]["costs"]["distance"],
        "nominal_feasible": report["nominal"]["feasible"],
        "distances": [b["costs"]["distance"] for b in report["randomized"]],
        "summary": report["summary"],
    }


def bench_toml(nominal: dict, params: dict) -> str:
    """A bench file: the nominal bench with a drawn bench's parameters."""
    bench = json.loads(json.dumps(nominal))
    for key, value in params.items():
        section, field = key.split(".")
        bench[section][field] = value
    lines = [f"gravity = {bench.pop('gravity')!r}"]
    for section, fields in bench.items():
        lines.append(f"[{section}]")
        for k, v in fields.items():
            lines.append(f"{k} = {json.dumps(v)}")
    return "\n".join(lines) + "\n"


def x_b(gait: Path, bench: Path | None) -> tuple[list[float], list[float]]:
    args = ["simulate", "--params", str(gait), "--model", "dynamic", "--csv", "-"]
    if bench is not None:
        args += ["--bench", str(bench)]
    rows = csv.DictReader(io.StringIO(run(*args)))
    t, x = [], []
    for i, r in enumerate(rows):
        if i % 10 == 0:
            t.append(float(r["t"]))
            x.append(float(r["x_b"]))
    return t, x


def figures(results: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    best = {name: max(rs, key=lambda r: min(r["distances"])) for name, rs in results.items()}
    fig, ax = plt.subplots(figsize=(8, 4))
    names = list(best)
    ax.boxplot([best[n]["distances"] for n in names], whis=(0, 100))
    ax.scatter(range(1, len(names) + 1), [best[n]["nominal"] for n in names],
               marker="*", s=120, color="C3", zorder=3, label="nominal bench")  # fmt: skip
    ax.set_xticks(range(1, len(names) + 1), [n.replace(", ", "\n") for n in names])
    ax.set_ylabel("distance in 10 s (m)")
    ax.set_title("Best gait of each controller on 100 held-out randomised benches")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "distances.png", dpi=110)
    plt.close(fig)

    # The perturbed run: the open-loop nominal gait's worst held-out bench, walked by it and
    # by the best feedback gait evolved with randomisation.
    ol, fb = best["open loop, nominal"], best["feedback, randomised"]
    report = json.loads((Path(ol["dir"]) / "eval.json").read_text())
    worst = report["randomized"][report["summary"]["worst_bench"]]
    bench = out / "perturbed_bench.toml"
    bench.write_text(bench_toml(report["nominal"]["bench"], worst["params"]))
    fig, ax = plt.subplots(figsize=(8, 4))
    for res, label, color in ((ol, "open loop, nominal", "C0"), (fb, "feedback, randomised", "C2")):
        gait = Path(res["dir"]) / "best.json"
        t, x = x_b(gait, None)
        ax.plot(t, x, color=color, ls="--", lw=1, label=f"{label}: nominal bench")
        t, x = x_b(gait, bench)
        ax.plot(t, x, color=color, lw=2, label=f"{label}: perturbed bench")
    params = ", ".join(f"{k} {v:.3g}" for k, v in worst["params"].items())
    ax.set_title(f"Perturbed bench ({params})", fontsize=9)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("x_b (m)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "perturbed.png", dpi=110)
    plt.close(fig)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--runs", type=Path, default=Path("runs/feedback_study"))
    p.add_argument("--out", type=Path, default=REPO / "docs" / "feedback")
    p.add_argument("--kinds", action="store_true", help="also the Matsuoka and Hopf CPGs")
    a = p.parse_args()
    controllers = {**CONTROLLERS, **(KINDS if a.kinds else {})}
    a.runs.mkdir(parents=True, exist_ok=True)
    a.out.mkdir(parents=True, exist_ok=True)
    results = {
        name: [evolve_and_evaluate(a.runs, tag, flags, s) for s in range(1, a.seeds + 1)]
        for name, (tag, flags) in controllers.items()
    }
    figures(results, a.out)
    slim = {
        name: [{k: v for k, v in r.items() if k not in ("distances", "dir")} for r in rs]
        for name, rs in results.items()
    }
    (a.out / "study.json").write_text(json.dumps(slim, indent=1) + "\n")
    print("| controller | seed | nominal (m) | mean (m) | worst (m) | kept | feasible |")
    print("|---|---|---|---|---|---|---|")
    for name, rs in results.items():
        for r in rs:
            s = r["summary"]
            print(f"| {name} | {r['seed']} | {r['nominal']:.3f} | {s['distance']['mean']:.3f} "
                  f"| {s['distance']['worst']:.3f} | {s['kept']:.2f} "
                  f"| {s['feasible_fraction']:.0%} |")  # fmt: skip


if __name__ == "__main__":
    main()
