//! The bench runtime on a host: what runs a gait on the test bench, apart from any command
//! line, so that the CLI, a second binary, a ROS node or Python can all drive the bench.
//!
//! - [`time`]: the loop's one time abstraction, [`Pacer`]: simulated time ([`SimulatedTime`],
//!   the mock's physics moved by each sleep), the wall clock ([`WallClock`], `clock_nanosleep`
//!   on absolute deadlines) and simulated time at the wall clock's pace ([`WallPaced`]); the
//!   set-up's [`SetupClock`], which gives up on Ctrl-C. [`realtime`]: the OS part
//!   (`mlockall`, `SCHED_FIFO`, the FTDI latency check).
//! - [`device`]: the serial port ([`Serial`]), opening the mock or a device of any protocol
//!   ([`open_device`], [`Device`]), and reading what a run needs (the gait, the calibration,
//!   the robot on the bench).
//! - [`cycle`]: [`drive`], the one cycle loop every back-end uses (deadlines, skipped cycles,
//!   read → step → write, device faults, release), and what it measured ([`LoopStats`], with
//!   the fixed-memory [`Histogram`] of [`jitter`]).
//! - [`text`]: what each event, fault, end and release says; [`report`]: the end of a run
//!   (the log's last event and result metadata).
//! - [`log`]: the bench log ([`BenchLog`]: MCAP written on its own thread, with a
//!   [`LogTap`] that sees each message, e.g. a live view), whose channels are defined once in
//!   [`schema`]; [`log_summary`]: a written log read back as a summary.
//!
//! - [`trials`]: trials as a session any optimiser drives ([`trials::BenchTrials`]: reset,
//!   health check, trial, score, the records, `trials.csv` and the checkpoint), and
//!   [`trials::run_gait`], one gait scored without a session.
//! - [`transfer`]: the sim-to-real loop in one run (probe trials, identification, evolution
//!   on the identified bench, validation trials; `cpgwalk transfer`).
//! - [`emulate`]: the emulated bench apart from its pty (the mock a robot and a plant choice
//!   give, the faults of a test, the varying bench).
//! - [`files`]: bounded reads and atomic writes; [`run_dir`]: a run's output directory,
//!   locked for its lifetime.
//!
//! The control logic itself (phases, limits, watchdogs, the safe stop) is
//! `bench_io::controller::Controller`, which does no I/O.

pub mod adapt;
pub mod cycle;
pub mod device;
pub mod emulate;
pub mod files;
pub mod jitter;
pub mod log;
pub mod log_summary;
pub mod realtime;
pub mod report;
pub mod run_dir;
pub mod schema;
pub mod text;
pub mod time;
pub mod transfer;
pub mod trials;

pub use cycle::{LoopStats, StanceStats, drive};
pub use device::{Device, Serial, SetupError, open_device};
pub use jitter::{Histogram, Jitter};
pub use log::{BenchLog, LogCounts, LogError, LogEvent, LogTap};
pub use report::{ClosedLog, finish_log};
pub use schema::level;
pub use time::{Pacer, SetupClock, SimulatedTime, WallClock, WallPaced};
