"""Draws docs/two-legs/*.png from docs/two-legs/experiment.sh's runs: the gait diagram and
stick figures of the best phase-only gait and of the best coupled gait.

    python/.venv/bin/python docs/two-legs/figures.py RUN_DIR
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import cpgwalk  # noqa: E402
from cpgwalk import plot  # noqa: E402

out = Path(__file__).parent
runs = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/two-legs-runs")
for name, run in [("phase", "two-legs-phase-5"), ("coupled", "two-legs-1")]:
    gait = cpgwalk.load_gait(runs / run / "best.json")
    trace = gait.simulate()
    fig, axes = plt.subplots(2, 1, figsize=(9, 6))
    plot.gait_diagram(trace, start=4.0, end=7.0, settings=gait.settings, ax=axes[0])
    plot.stick_figure(trace, every=0.1, start=4.0, end=5.0, settings=gait.settings, ax=axes[1])
    fig.suptitle(f"{run}: {gait.costs.distance:.2f} m in 10 s" if gait.costs else run)
    fig.tight_layout()
    fig.savefig(out / f"{name}.png", dpi=90)
    plt.close(fig)
    print(out / f"{name}.png")
