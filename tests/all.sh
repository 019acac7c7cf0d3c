#!/usr/bin/env bash
# Runs every check and test of cpgwalk, installing what it needs: formatting, clippy with
# -D warnings, rustdoc with -D warnings, the no_std canary, the Rust tests, the fuzz corpus
# replay, and the Python package's checks (pytest, ruff, the stub check, mypy). `.ci/run` calls
# exactly this.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

step() { printf '\n==> %s\n' "$*"; }

# Right after a from-scratch build, cargo's target-info probe (`rustc - --print=cfg ...`) has
# been seen to fail for a few seconds with "failed to run rustc to learn about target-specific
# information" (its stdin holding another rustc's error text), caching the failure in
# target/.rustc_info.json; the same command passes moments later. `retry` reruns a cargo command
# up to three times with a fresh probe; a real error fails all three.
retry() {
    local attempt
    for attempt in 1 2 3; do
        "$@" && return 0
        echo "attempt $attempt failed; retrying with a fresh target-info probe" >&2
        rm -f target/.rustc_info.json canary/target/.rustc_info.json
        sleep 10
    done
    return 1
}

step "rustfmt"
rustup component add rustfmt clippy >/dev/null 2>&1 || true
cargo fmt --all -- --check

step "clippy (-D warnings)"
cargo clippy --workspace --all-targets --all-features --profile ci -- -D warnings

step "no_std canary: cpg, kinematics, dynamics, gait and bench-io link without std and without an allocator"
retry bash -c 'cd canary && cargo build --release --quiet'

step "Rust tests"
cargo test --workspace --exclude cpgwalk-python --all-features --profile ci

step "rustdoc (-D warnings)"
retry env RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --all-features --profile ci

step "fuzz targets: the saved corpus replayed through every target's properties"
# The fuzz crate is its own workspace (cargo-fuzz's layout); it shares the build directory.
cargo fmt --manifest-path fuzz/Cargo.toml -- --check
CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}" \
    cargo clippy --manifest-path fuzz/Cargo.toml --lib --tests --profile ci -- -D warnings
CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}" \
    cargo test --manifest-path fuzz/Cargo.toml --profile ci

step "Python package"
bash python/run-tests.sh
