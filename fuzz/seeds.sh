#!/usr/bin/env bash
# Writes the file targets' seed inputs from the real files: the repository's gait files,
# bench, robot and configuration files, and short `cpgwalk evolve` runs with today's fields
# (the kinetic model, randomised benches, feedback, the CPG kinds, two-leg robots, the
# optimisers), and a few bench and calibration files with the tables the repository's files
# leave out, into fuzz/corpus/<target>/seed-*. `fuzz/run.sh` then grows and minimises the
# corpus.
#
#   bash fuzz/seeds.sh [CPGWALK]       # default: target/release/cpgwalk (cargo build --release)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
cpgwalk="${1:-../target/release/cpgwalk}"
corpus=corpus
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

seed() { # target name file
    mkdir -p "$corpus/$1"
    cp "$3" "$corpus/$1/seed-$2"
}

# The repository's own files.
for f in ../robots/*.toml; do seed robot_file "$(basename "$f" .toml)" "$f"; done
seed bench_file perturbed "../docs/feedback/perturbed_bench.toml"
for f in ../benches/damage/*.toml; do seed bench_file "damage-$(basename "$f" .toml)" "$f"; done
for f in ../docs/reproduction/*_best.json; do seed gait_file "$(basename "$f" .json)" "$f"; done
# The calibration file of crates/bench-io/README.md (its first TOML block: every table).
awk '/^```toml$/ && !done {f=1; next} /^```$/ && f {f=0; done=1} f' \
    ../crates/bench-io/README.md >"$tmp/readme-calibration.toml"
seed calibration readme "$tmp/readme-calibration.toml"
"$cpgwalk" config >"$tmp/default.toml"
seed evolve_config default "$tmp/default.toml"

# Short runs, one per new field: each leaves best.json, checkpoint.json and config.toml.
run() { # name flags...
    local name=$1
    shift
    "$cpgwalk" evolve --generations 2 --pop 8 --seed 1 --threads 1 -q \
        --out "$tmp/$name" "$@" >/dev/null
    seed gait_file "$name" "$tmp/$name/best.json"
    seed checkpoint "$name" "$tmp/$name/checkpoint.json"
    seed evolve_config "$name" "$tmp/$name/config.toml"
}
run dynamic --model dynamic
run randomize --model dynamic --randomize 3 --aggregate worst
run bench --model dynamic --bench ../docs/feedback/perturbed_bench.toml --randomize 2
run feedback --feedback gate,load,slow,stretch,speed,reset
run dynamic-feedback --model dynamic --feedback load,reset
run hopf --cpg hopf
run matsuoka --cpg matsuoka --feedback stretch
run two-legs --robot ../robots/two-legs.toml
run two-legs-phase --robot ../robots/two-legs-phase.toml --model dynamic
run cma-es --strategy cma_es
run nsga2 --cost j2 --strategy nsga2
run nsga2-dynamic --cost j2 --model dynamic --randomize 2 --cpg hopf

# Bench and calibration files with what the repository's files do not show.
mkdir -p "$corpus/bench_file" "$corpus/calibration"
cat >"$corpus/bench_file/seed-randomize" <<'EOF'
gravity = 9.81
[carriage]
mass = 0.7
one_sided = true
rail_stiffness = 20000.0
rail_damping = 2.0
[servo]
kp = 12.0
frame = 0.02
[stops]
stiffness = 2000.0
damping = 0.5
[randomize]
servo_kp = [3.0, 30.0]
contact_friction = [0.6, 1.0]
carriage_viscous = [0.2, 2.0]
carriage_mass = [0.5, 1.0]
servo_frame = [0.001, 0.02]
EOF
cat >"$corpus/bench_file/seed-partial" <<'EOF'
[links]
hip_height = 0.17
hip_range = [-1.2, 1.4]
knee_range = [0.0, 2.2]
[contact]
friction = 0.5
stiffness = 5e3
stance_force = 0.1
[randomize]
servo_frame = [0.02, 0.02]
EOF
cat >"$corpus/calibration/seed-dynamixel-two-legs" <<'EOF'
[hip]
direction = "reversed"
zero_offset_rad = 0.1
min_rad = -1.2
max_rad = 1.3
[leg2.knee]
min_rad = 0.0
max_rad = 2.4
max_rate_rad_s = 6.0
[leg2.safe_pose]
hip_rad = 0.2
knee_rad = 1.2
[rail]
ir_sensor_x_m = 0.55
[dynamixel]
baud = 1000000
hip_id = 7
knee_id = 8
sensor_id = 200
hip_tick_offset = -100
knee_tick_offset = 250
[dynamixel.leg2]
hip_id = 9
knee_id = 10
EOF
cat >"$corpus/calibration/seed-firmata-two-legs" <<'EOF'
[firmata]
sampling_interval_ms = 8
baud = 115200
[firmata.leg2]
hip_pin = 5
knee_pin = 6
fsr_channels = [3, 4]
[firmata.leg2.knee_servo]
min_us = 600
max_us = 2300
center_us = 1450.0
us_per_rad = 560.0
EOF
: >"$corpus/calibration/seed-empty"
