#!/usr/bin/env bash
# The two-leg experiment of docs/two-legs.md: 5 seeds of `cpgwalk evolve --pop 50 --threads 2`
# (the default 100 generations, J1, 10 s) on the one-leg robot and on two legs with phase
# offsets only and with synaptic coupling, each best gait inspected; then summarize.py
# tabulates distance, feasibility and the touchdown phase lag.
#
#   bash docs/two-legs/experiment.sh [OUT_DIR]      # default /tmp/two-legs-runs
#
# CPGWALK picks the binary (default: target/ci/cpgwalk, the test build's).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
BIN="${CPGWALK:-target/ci/cpgwalk}"
OUT="${1:-/tmp/two-legs-runs}"
mkdir -p "$OUT"
for robot in one-leg two-legs-phase two-legs; do
    for seed in 1 2 3 4 5; do
        run="$OUT/$robot-$seed"
        if [ ! -f "$run/best.json" ]; then
            rm -rf "$run"
            start=$(date +%s.%N)
            "$BIN" evolve --robot "robots/$robot.toml" --pop 50 --threads 2 --seed "$seed" \
                --out "$run" --quiet
            echo "$robot seed $seed: $(echo "$(date +%s.%N) - $start" | bc) s"
        fi
        "$BIN" inspect "$run/best.json" > "$run/inspect.txt"
    done
done
python3 docs/two-legs/summarize.py "$OUT"
