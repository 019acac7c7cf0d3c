#!/usr/bin/env bash
# Runs every check and test of cpgwalk, installing what it needs: formatting, clippy with
# -D warnings, rustdoc with -D warnings, the no_std canary, the Rust tests (the fuzz corpus
# replay among them), and the Python package's checks (pytest, ruff, the stub check, mypy). `.ci/run` calls
# exactly this.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# Cargo's target-info probe reads rustc's source from /dev/null. If anything has turned
# /dev/null into a regular file (a program that, as root, renamed a file over it: one CI run
# had a rustc error message there by the time rustdoc ran, after a clean start), every
# later cargo command fails with "failed to run `rustc` to learn about target-specific
# information". Each step first puts the device back, or at least empties the file.
repair_dev_null() {
    [ -c /dev/null ] && return 0
    echo "warning: /dev/null is not a character device ($(stat -c '%F, %s bytes, modified %y' /dev/null 2>&1)); recreating it. It held:" >&2
    head -c 400 /dev/null 2>&1 | cat -v >&2 || true
    echo >&2
    if ! { rm -f /dev/null && mknod -m 666 /dev/null c 1 3; } 2>/dev/null; then
        echo "warning: could not recreate /dev/null; emptying the file instead" >&2
        : >/dev/null || true
    fi
}

step() {
    repair_dev_null
    printf '\n==> %s\n' "$*"
}

# The batched kernels (`crates/kernels`, most of a build's time) have no features, so the
# Rust tests' build and the Python extension's share one compile of them: both build into
# one target directory with the `ci` profile. The Python build starts in the background
# (cargo's lock on the target directory makes the two take turns, each using both cores);
# every test runs after both builds have finished, so no test shares the processor with a
# compiler.
target="${CARGO_TARGET_DIR:-$PWD/target}"
logs="$target/all-logs"
mkdir -p "$logs"
declare -A builds=()
build_in_background() {
    local name=$1
    shift
    repair_dev_null
    printf '\n==> %s build started in the background (log: %s)\n' "$name" "$logs/$name.log"
    ("$@") >"$logs/$name.log" 2>&1 &
    builds[$name]=$!
}
wait_for_build() {
    local name=$1 status=0
    wait "${builds[$name]}" || status=$?
    step "$name build (background), its output"
    cat "$logs/$name.log"
    if [ "$status" -ne 0 ]; then
        echo "error: the $name build failed (exit $status); its output is above" >&2
        exit "$status"
    fi
}
trap 'jobs -p | xargs -r kill 2>/dev/null || true' EXIT

export PYTHON_TARGET_DIR="$target"
build_in_background python env CARGO_TARGET_DIR="$PYTHON_TARGET_DIR" \
    bash python/run-tests.sh --build-only

step "rustfmt"
rustup component add rustfmt clippy >/dev/null 2>&1 || true
cargo fmt --all -- --check
cargo fmt --manifest-path fuzz/Cargo.toml -- --check

step "Rust tests: build"
cargo test --workspace --exclude cpgwalk-python --all-features --profile ci --no-run

step "clippy (-D warnings)"
cargo clippy --workspace --all-targets --all-features --profile ci -- -D warnings
# The fuzz crate is its own workspace (cargo-fuzz's layout); its corpus replay runs with the
# Rust tests (`crates/cli/tests/fuzz_corpus.rs`).
CARGO_TARGET_DIR="$target" \
    cargo clippy --manifest-path fuzz/Cargo.toml --lib --tests --profile ci -- -D warnings

step "rustdoc (-D warnings)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --all-features --profile ci

step "no_std canary: cpg, kinematics, dynamics, gait and bench-io link without std and without an allocator"
# The dev profile: the checks are at compile time (E0152, the missing allocator), and an
# optimised build of gait here took 10 min of a CI run.
(cd canary && cargo build --quiet)

wait_for_build python

step "Rust tests"
cargo test --workspace --exclude cpgwalk-python --all-features --profile ci

step "Python package"
CARGO_TARGET_DIR="$PYTHON_TARGET_DIR" bash python/run-tests.sh
