#!/usr/bin/env bash
# Runs cpgwalk's fuzz targets under libFuzzer (cargo fuzz) for a given number of executions
# each, growing the saved corpus (fuzz/corpus/<target>/), then minimises the corpus.
#
#   bash fuzz/run.sh [RUNS] [TARGET...]     # default: 10 000 000 runs, every target
#
# Needs cargo-fuzz (`cargo install cargo-fuzz`); libFuzzer's flags need a nightly compiler,
# which RUSTC_BOOTSTRAP=1 unlocks on the stable toolchain. A crash leaves its input in
# fuzz/artifacts/<target>/ and stops the script; `cargo fuzz run TARGET FILE` replays it.
# CI does not fuzz: it replays the saved corpus (crates/cli/tests/fuzz_corpus.rs). The file
# targets' seeds come from `fuzz/seeds.sh`; fuzz/README.md has the targets and the figures.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
export RUSTC_BOOTSTRAP=1

runs="${1:-10000000}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    mapfile -t targets < <(cargo fuzz list)
fi

for t in "${targets[@]}"; do
    mkdir -p "corpus/$t"
    echo "==> $t: $runs runs"
    start=$(date +%s)
    # -max_len: the gait, config and checkpoint seeds are a few kB; wire frames are short.
    if ! cargo fuzz run --features libfuzzer --release "$t" "corpus/$t" -- \
        -runs="$runs" -max_len=16384 -print_final_stats=1 >"/tmp/cpgwalk-fuzz-$t.log" 2>&1; then
        tail -40 "/tmp/cpgwalk-fuzz-$t.log" >&2
        echo "$t: libFuzzer found a failure; see /tmp/cpgwalk-fuzz-$t.log and fuzz/artifacts/$t/" >&2
        exit 1
    fi
    grep -E '^#[0-9]+\s+DONE|^stat::number_of_executed_units|^stat::peak_rss_mb' "/tmp/cpgwalk-fuzz-$t.log" || true
    echo "$t: $(( $(date +%s) - start )) s"
    # Keep the corpus small: only inputs that add coverage.
    cargo fuzz cmin --features libfuzzer --release "$t" "corpus/$t" >/dev/null 2>&1 || true
done
