#!/usr/bin/env bash
# Runs every check and test of cpgwalk, installing what it needs: formatting, clippy with
# -D warnings, rustdoc with -D warnings, the no_std canary, the Rust tests, the fuzz corpus
# replay, and the Python package's checks (pytest, ruff, the stub check, mypy). `.ci/run` calls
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
