//! The bench runtime on the mock bench in simulated time: no pty, no wall clock.

/// Adaptation: the search on a damaged mock against the best its map holds there, a resume.
mod adapt;
/// Helpers: a controller for the example gait, the mock, reading a log back.
mod common;
/// `drive`: a gait runs, the loop counts its cycles, Ctrl-C and a fault end in a safe stop.
mod cycle;
/// `open_device` for the mock, and reading a run's gait, calibration and robot.
mod device;
/// The emulated bench: the mock plant chosen for a robot, the varying bench.
mod emulate;
/// The bench log: the schema round trip through an MCAP file, the tap, the texts.
mod log;
/// A run's output directory: claimed, locked, refused while another run holds it.
mod run_dir;
/// Evolution on the bench: the search's trials in order, its state in the checkpoint, a resume.
mod search;
/// The transfer: probes, fits, candidates on the trial's footing, the report, a resume.
mod transfer;
/// The trial session: trials booked and scored, the checkpoint reopened, replay, bad genes.
mod trials;
