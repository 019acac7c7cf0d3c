#!/usr/bin/env bash
# Runs every check and test of cpgwalk, installing what it needs: formatting, clippy with
# -D warnings, rustdoc with -D warnings, the no_std canary, the Rust tests, the fuzz corpus
# replay, and the Python package's checks (pytest, ruff, the stub check, mypy). `.ci/run` calls
# exactly this.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

step() { printf '\n==> %s\n' "$*"; }

step "rustfmt"
rustup component add rustfmt clippy >/dev/null 2>&1 || true
cargo fmt --all -- --check

step "clippy (-D warnings)"
cargo clippy --workspace --all-targets --all-features --profile ci -- -D warnings

step "rustdoc (-D warnings)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --all-features --profile ci

step "no_std canary: cpg, kinematics, dynamics, gait and bench-io link without std and without an allocator"
(cd canary && cargo build --release --quiet)

step "Rust tests"
cargo test --workspace --exclude cpgwalk-python --all-features --profile ci

step "fuzz targets: the saved corpus replayed through every target's properties"
# The fuzz crate is its own workspace (cargo-fuzz's layout); it shares the build directory.
cargo fmt --manifest-path fuzz/Cargo.toml -- --check
CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}" \
    cargo clippy --manifest-path fuzz/Cargo.toml --lib --tests --profile ci -- -D warnings
CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}" \
    cargo test --manifest-path fuzz/Cargo.toml --profile ci

step "Python package"
bash python/run-tests.sh
