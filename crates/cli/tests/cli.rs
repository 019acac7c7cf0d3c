//! End-to-end tests of the `cpgwalk` binary: each runs the built executable in a temporary
//! directory and checks the files it leaves and its exit codes.

/// `adapt`: Intelligent Trial and Error over a repertoire on a damaged mock and over a pty,
/// resumed; bad input.
mod adapt;
/// Bad input: each exits 2 with a clear message and no panic.
mod bad_input;
/// `run` and `emulate`: the mock bench, both protocols over a pty, faults, Ctrl-C.
mod bench;
/// `evolve --device`: trials on the emulated bench over a pty, SIGINT and resume, a faulted
/// trial, reproducible trials on the mock.
mod bench_evolve;
/// The damage scenarios of `benches/damage/`: simulate, evolve, the mock and emulate's
/// `bench FILE` on stdin.
mod damage;
/// `evaluate`: randomised benches, their JSON, reproducing `simulate`, seeds and threads.
mod evaluate;
/// `evolve`: the files it writes, determinism across threads, resume, Ctrl-C.
mod evolve;
/// Sensory feedback and randomised benches through evolve, simulate and evaluate.
mod feedback;
/// Hostile files, paths and pipes: corrupt MCAP logs, a closed stdout, `--out` safety,
/// outputs that are inputs (issue 26).
mod files;
/// The fuzz targets' saved corpus through their properties (`fuzz/src/properties.rs`).
mod fuzz_corpus;
/// `identify`: a mismatched mock bench's parameters recovered from its logs, a held-out walk
/// predicted, bad input refused.
mod identify;
/// Issue 26's bad inputs: randomised benches, bench values bounded above, a start bench that
/// cannot be replayed, and the smaller ones; each exit 2 naming the field.
mod input_bounds;
/// The limits on sizes and values (issue 18): each refused as bad input, nothing written.
mod limits;
/// `run --live`: a Foxglove WebSocket client sees the log's channels and their messages, and a
/// stalled or vanished viewer does not delay the loop.
mod live;
/// `--model`, `--bench` and `export mjcf`: the dynamic model through the CLI.
mod model;
/// `repertoire`: the archive, `inspect`, Ctrl-C and resume, bad input.
mod repertoire;
/// `--robot`: the one-leg robot file gives the default bits; a two-leg evolution, its gait
/// file, CSV, MCAP log and per-leg metrics.
mod robots;
/// `simulate` and `inspect`: CSV and MCAP, reproducing recorded costs.
mod simulate;
/// Repository hygiene: module docs on every source file.
mod tidy;
/// `transfer`: a mismatched mock's transfer, its files and report, a resume, bad flags.
mod transfer;
/// `run --robot` and `emulate --robot` with two legs: both protocols over a pty and the mock,
/// a channel per leg in the log, and the two-leg refusals.
mod two_leg_bench;
/// Shared helpers: running the binary, temp dirs, reading outputs.
mod util;
