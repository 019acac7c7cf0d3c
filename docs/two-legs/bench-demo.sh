#!/usr/bin/env bash
# The two-leg bench rehearsed: `cpgwalk run --robot robots/two-legs.toml` against
# `cpgwalk emulate --robot robots/two-legs.toml` over a pseudo-terminal, for both protocols,
# each log read back by Python (the `mcap` package, not the Rust writer's reader).
#   bash docs/two-legs/bench-demo.sh GAIT.json [OUT_DIR]
# GAIT.json: a gait evolved with `cpgwalk evolve --robot robots/two-legs.toml`.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
gait=${1:?usage: bench-demo.sh GAIT.json [OUT_DIR]}
out=${2:-$(mktemp -d)}
cpgwalk=${CPGWALK:-target/ci/cpgwalk}
python=${PYTHON:-python/.venv/bin/python}
mkdir -p "$out"
# The IR sensor 0.55 m ahead of the start (room for a gait that walks 0.4 m in the 5 s, and
# the body at rest reads about 63 cm, clear of the Sharp's 80 cm edge), and the Dynamixel bus
# at 1 Mbps: at the stock
# 57600 baud one cycle's four-servo SYNC READ and WRITE do not fit in 10 ms.
printf '[rail]\nir_sensor_x_m = 0.55\n[dynamixel]\nbaud = 1000000\n' >"$out/calibration.toml"
for protocol in firmata dynamixel; do
    "$cpgwalk" emulate --protocol "$protocol" --robot robots/two-legs.toml \
        --calibration "$out/calibration.toml" --seed 3 >"$out/emulate-$protocol.txt" 2>&1 &
    emulator=$!
    for _ in $(seq 100); do
        pty=$(grep -o '/dev/pts/[0-9]*' "$out/emulate-$protocol.txt" | head -1 || true)
        [ -n "$pty" ] && break
        sleep 0.1
    done
    "$cpgwalk" run --device "$pty" --protocol "$protocol" --robot robots/two-legs.toml \
        --calibration "$out/calibration.toml" --params "$gait" --duration 5 \
        --log "$out/$protocol.mcap" 2>&1 | tee "$out/run-$protocol.txt"
    kill "$emulator" 2>/dev/null || true
    wait "$emulator" 2>/dev/null || true
    "$python" - "$out/$protocol.mcap" <<'PY'
import sys
import numpy as np
import cpgwalk

log = cpgwalk.read_mcap(sys.argv[1])
print(f"{sys.argv[1]}: channels {sorted(log)}")
for topic in sorted(t for t in log if t.startswith("/bench/leg/")):
    leg = log[topic]
    cols = ", ".join(f"{k} {np.nanmin(v):.3f}..{np.nanmax(v):.3f}"
                     for k, v in leg.items() if k.endswith("_cmd_rad") or k in ("hip_rad", "knee_rad"))
    stance = np.nanmean(leg["stance"]) if "stance" in leg else float("nan")
    print(f"  {topic}: {len(leg['t'])} messages, stance {stance:.2f} of cycles; {cols}")
sample = log["/bench/sample"]
x = [k for k in sample if k.startswith("body_x")]
for k in x:
    print(f"  /bench/sample {k}: {np.nanmin(sample[k]):.3f}..{np.nanmax(sample[k]):.3f} m")
PY
done
