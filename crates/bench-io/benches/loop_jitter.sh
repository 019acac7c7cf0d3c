#!/usr/bin/env bash
# The control loop's timing on this machine: `cpgwalk run` against `cpgwalk emulate` over a
# pseudo-terminal, Firmata, at 100 Hz and 1 kHz (and Dynamixel at 1 Mbps, 100 Hz and
# 500 Hz), printing missed deadlines, wake-up latency and period jitter (p50/p99/max).
# Not a test: the numbers depend on the machine and its load.
#
#   bash crates/bench-io/benches/loop_jitter.sh [SECONDS]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../../.."
secs="${1:-10}"
cargo build --profile ci -p cpgwalk --quiet
bin="${CARGO_TARGET_DIR:-target}/ci/cpgwalk"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cat > "$work/example.json" <<'JSON'
{"genome":{"hip":{"A":0.9931,"A_f":0.1655,"tau_s":0.1315,"tau_m":0.203,"sigma_f":0.6637,"sigma_s":0.01773},
"knee":{"A":0.4289,"A_f":0.7054,"tau_s":0.1099,"tau_m":0.05652,"sigma_f":3.232,"sigma_s":0.0008473}}}
JSON
# The example walks 0.55 m in 10 s: move the IR sensor back so the body stays in its range.
printf '[rail]\nir_sensor_x_m = 0.7\n' > "$work/fw.toml"
printf '[rail]\nir_sensor_x_m = 0.7\n[dynamixel]\nbaud = 1000000\n' > "$work/dx.toml"

measure() { # protocol rate [calibration]
    local protocol="$1" rate="$2" cal=()
    [[ $# -ge 3 ]] && cal=(--calibration "$3")
    "$bin" emulate --protocol "$protocol" "${cal[@]}" > "$work/pty" 2>/dev/null &
    local emulator=$!
    sleep 0.3
    echo "== $protocol at $rate Hz for $secs s"
    "$bin" run --device "$(head -1 "$work/pty")" --protocol "$protocol" "${cal[@]}" \
        --params "$work/example.json" --rate "$rate" --duration "$secs" --stuck-after 0 \
        | grep -E "missed|walked" || true
    kill "$emulator"
    wait "$emulator" 2>/dev/null || true
}

measure firmata 100 "$work/fw.toml"
measure firmata 1000 "$work/fw.toml"
measure dynamixel 100 "$work/dx.toml"
measure dynamixel 500 "$work/dx.toml"
