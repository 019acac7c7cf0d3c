"""Tabulates docs/two-legs/experiment.sh's runs: per robot, each seed's distance in 10 s,
feasibility, steps and (two legs) the touchdown phase lag, then the medians.

    python3 docs/two-legs/summarize.py RUN_DIR
"""

import json
import re
import statistics
import sys
from pathlib import Path


def field(text: str, name: str) -> str | None:
    m = re.search(rf"^\s*{re.escape(name)}\s+(.+)$", text, re.MULTILINE)
    return m.group(1) if m else None


def main(out: Path) -> None:
    rows = []
    for run in sorted(out.iterdir()):
        best = run / "best.json"
        if not best.is_file():
            continue
        robot, seed = run.name.rsplit("-", 1)
        gait = json.loads(best.read_text())
        text = (run / "inspect.txt").read_text()
        lag = re.search(r"phase lag\s+([0-9.]+) of the first leg's stride \(locking ([0-9.]+)\)", text)
        second = text.split("second leg")[1] if "second leg" in text else ""
        rows.append(
            {
                "robot": robot,
                "seed": int(seed),
                "distance": gait["costs"]["distance"],
                "feasible": gait["costs"]["violation"] == 0.0,
                "steps": int(field(text, "steps") or 0),
                "steps2": int(field(second, "steps") or 0) if second else None,
                "double": float(field(second, "double support") or 0) if second else None,
                "lag": float(lag.group(1)) if lag else None,
                "locking": float(lag.group(2)) if lag else None,
                "legs": gait["genome"].get("legs", {}),
            }
        )
    print("| robot | seed | distance (m) | feasible | steps (leg 1 / leg 2) | double support | phase lag (locking) | legs genes |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        steps = f"{r['steps']}" + (f" / {r['steps2']}" if r["steps2"] is not None else "")
        lag = f"{r['lag']:.3f} ({r['locking']:.2f})" if r["lag"] is not None else "-"
        double = f"{r['double']:.2f}" if r["double"] is not None else "-"
        genes = ", ".join(f"{k} {v:.3f}" for k, v in r["legs"].items()) or "-"
        print(f"| {r['robot']} | {r['seed']} | {r['distance']:.4f} | {'yes' if r['feasible'] else 'no'} | {steps} | {double} | {lag} | {genes} |")
    print()
    print("| robot | median distance (m) | min–max (m) | feasible runs | median phase lag |")
    print("| --- | --- | --- | --- | --- |")
    for robot in dict.fromkeys(r["robot"] for r in rows):
        rs = [r for r in rows if r["robot"] == robot]
        d = [r["distance"] for r in rs]
        lags = [r["lag"] for r in rs if r["lag"] is not None]
        lag = f"{statistics.median(lags):.3f}" if lags else "-"
        feasible = sum(r["feasible"] for r in rs)
        print(f"| {robot} | {statistics.median(d):.4f} | {min(d):.4f}–{max(d):.4f} | {feasible}/{len(rs)} | {lag} |")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/two-legs-runs"))
