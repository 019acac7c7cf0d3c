//! The log of a bench run ([`BenchLog`]), written by its own thread so the control loop never
//! waits on the disk: the loop hands each cycle's [`CycleRecord`] (plain numbers, `Copy`) and
//! each event (a [`LogEvent`], a small `Copy` value) to a bounded channel allocated up front,
//! without blocking, and the writer turns them into JSON messages of the channels of
//! [`crate::schema`]. The writer also hands each message, the same bytes, to a [`LogTap`]
//! when there is one (the CLI's live view); a run may have a file, a tap or both.
//!
//! Same conventions as the rollout logs: `log_time = publish_time =` ns since the run
//! started, a JSON schema on every channel, zstd chunks of 64 KiB (a crash loses at most
//! one), and the summary written at the end. `finish_log` (`report.rs`) writes a run's
//! last event and its result metadata and closes the log.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use bench_io::controller::{CycleRecord, Event};

use crate::schema::{
    FIRST_LEG_CHANNEL, LOG_CHANNEL, RESULT_METADATA, RUN_METADATA, SAMPLE_CHANNEL, channels,
    leg_message, level, log_message, sample_message,
};
use crate::text::event_text;

/// The log level and text of an event the loop queues.
pub fn log_event_text(event: LogEvent) -> (u8, &'static str) {
    match event {
        LogEvent::Approach => (
            level::INFO,
            "approach: from the safe pose to the gait's first pose",
        ),
        LogEvent::Controller(e) => event_text(e),
    }
}

/// An event the cycle loop queues: a code, formatted on the writer thread
/// ([`log_event_text`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LogEvent {
    /// Torque is on and the approach from the safe pose begins.
    Approach,
    /// A controller event (a phase change, a release).
    Controller(Event),
}

/// Where the writer thread hands every message besides the file (e.g. a live view). Called
/// on the writer thread only, never by the loop: it must not block for long, or the queue
/// fills and cycles are dropped from the log.
pub trait LogTap: Send {
    /// Whether a message of channel `index` (into [`channels`]) is wanted; if not, the
    /// writer need not make it (when there is no file either).
    fn wanted(&self, index: usize) -> bool;
    /// One message of channel `index`: its log time (ns since the start) and its bytes, the
    /// very ones the file gets.
    fn publish(&self, index: usize, log_time_ns: u64, payload: &[u8]);
    /// The log is closing: nothing more is published.
    fn close(self: Box<Self>);
}

/// Why the log could not be created or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LogError {
    /// The file cannot be created.
    #[error(
        "cannot create the log {} (check that its directory exists and that you may write \
         there)",
        path.display()
    )]
    Create {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The writer thread cannot be started.
    #[error("cannot start the log writer thread")]
    Thread(#[source] std::io::Error),
    /// Writing the MCAP file failed.
    #[error("writing the MCAP log")]
    Mcap(#[source] mcap::McapError),
    /// Writing a message or the file failed (e.g. the disk is full).
    #[error("writing the MCAP log (is the disk full?)")]
    Io(#[source] std::io::Error),
    /// A message could not be made.
    #[error("writing the MCAP log: a message")]
    Json(#[source] serde_json::Error),
    /// The writer thread panicked.
    #[error("the log writer thread panicked")]
    Panicked,
}

impl From<mcap::McapError> for LogError {
    fn from(e: mcap::McapError) -> Self {
        Self::Mcap(e)
    }
}

impl From<std::io::Error> for LogError {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e)
    }
}

impl From<serde_json::Error> for LogError {
    fn from(e: serde_json::Error) -> Self {
        Self::Json(e)
    }
}

/// What the loop sends to the writer.
#[expect(
    clippy::large_enum_variant,
    reason = "records go by value through the channel allocated up front: boxing one would \
              allocate every cycle"
)]
enum Item {
    Sample(CycleRecord),
    Event { t_ns: u64, event: LogEvent },
    Message { t_ns: u64, level: u8, text: String },
    Finish(BTreeMap<String, String>),
}

/// What the writer wrote.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LogCounts {
    /// `/bench/sample` messages.
    pub samples: u64,
    /// `/log` messages.
    pub events: u64,
}

/// Where the writer puts each message: the MCAP file, the tap, or both.
struct Sinks {
    /// The file and its channel IDs, in [`channels`]' order.
    mcap: Option<(mcap::Writer<BufWriter<File>>, Vec<u16>)>,
    tap: Option<Box<dyn LogTap>>,
}

impl Sinks {
    fn open(
        file: Option<File>,
        tap: Option<Box<dyn LogTap>>,
        legs: &[String],
    ) -> Result<Self, LogError> {
        let mcap = match file {
            None => None,
            Some(file) => {
                let mut writer = mcap::WriteOptions::new()
                    .compression(Some(mcap::Compression::Zstd))
                    .chunk_size(Some(64 * 1024))
                    .profile("")
                    .create(BufWriter::new(file))?;
                let mut ids = Vec::new();
                for spec in channels(legs) {
                    let schema =
                        writer.add_schema(spec.schema_name, spec.schema_encoding, &spec.schema)?;
                    ids.push(writer.add_channel(
                        schema,
                        &spec.topic,
                        spec.message_encoding,
                        &BTreeMap::new(),
                    )?);
                }
                Some((writer, ids))
            }
        };
        Ok(Self { mcap, tap })
    }

    /// Whether a message of channel `index` goes anywhere (the file, or the tap).
    fn wanted(&self, index: usize) -> bool {
        self.mcap.is_some() || self.tap.as_ref().is_some_and(|t| t.wanted(index))
    }

    fn write(&mut self, index: usize, sequence: u64, ns: u64, data: &[u8]) -> Result<(), LogError> {
        if let Some((writer, ids)) = &mut self.mcap
            && let Some(&channel_id) = ids.get(index)
        {
            writer.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id,
                    sequence: sequence as u32,
                    log_time: ns,
                    publish_time: ns,
                },
                data,
            )?;
        }
        if let Some(tap) = &self.tap {
            tap.publish(index, ns, data);
        }
        Ok(())
    }

    fn metadata(&mut self, name: &str, metadata: BTreeMap<String, String>) -> Result<(), LogError> {
        if let Some((writer, _)) = &mut self.mcap {
            writer.write_metadata(&mcap::records::Metadata {
                name: name.into(),
                metadata,
            })?;
        }
        Ok(())
    }

    /// Writes the summary and closes the file, and closes the tap.
    fn finish(self) -> Result<(), LogError> {
        if let Some(tap) = self.tap {
            tap.close();
        }
        if let Some((mut writer, _)) = self.mcap {
            writer.finish()?;
            let mut inner = writer.into_inner();
            inner.flush()?;
        }
        Ok(())
    }
}

/// The writer thread: every item to the sinks until `Finish` or the sender is dropped.
fn write_all(
    file: Option<File>,
    tap: Option<Box<dyn LogTap>>,
    start: BTreeMap<String, String>,
    legs: &[String],
    rx: Receiver<Item>,
) -> Result<LogCounts, LogError> {
    let mut sinks = Sinks::open(file, tap, legs)?;
    sinks.metadata(RUN_METADATA, start)?;
    let mut counts = LogCounts::default();
    let mut buf = Vec::with_capacity(1024);
    let mut result = BTreeMap::new();
    let event = |counts: &mut LogCounts, t_ns: u64, level: u8, text: &str| {
        counts.events += 1;
        (
            LOG_CHANNEL,
            counts.events,
            t_ns,
            log_message(t_ns, level, text),
        )
    };
    // Ends when the loop sends Finish or drops its sender (then the log still closes).
    for item in rx {
        let (channel, sequence, ns, value) = match item {
            Item::Sample(r) => {
                counts.samples += 1;
                // A two-leg run's legs, each on its channel.
                for ((_, part), (i, name)) in r.legs().iter().zip(legs.iter().enumerate()) {
                    let channel = FIRST_LEG_CHANNEL + i;
                    if sinks.wanted(channel) {
                        buf.clear();
                        serde_json::to_writer(&mut buf, &leg_message(&r, name, part))?;
                        sinks.write(channel, counts.samples, r.t_ns, &buf)?;
                    }
                }
                if !sinks.wanted(SAMPLE_CHANNEL) {
                    continue;
                }
                (SAMPLE_CHANNEL, counts.samples, r.t_ns, sample_message(&r))
            }
            Item::Event { t_ns, event: e } => {
                let (level, text) = log_event_text(e);
                event(&mut counts, t_ns, level, text)
            }
            Item::Message { t_ns, level, text } => event(&mut counts, t_ns, level, &text),
            Item::Finish(meta) => {
                result = meta;
                break;
            }
        };
        buf.clear();
        serde_json::to_writer(&mut buf, &value)?;
        sinks.write(channel, sequence, ns, &buf)?;
    }
    result.insert("samples".into(), counts.samples.to_string());
    sinks.metadata(RESULT_METADATA, result)?;
    sinks.finish()?;
    Ok(counts)
}

/// The log of a run: the sending end, and the writer thread.
pub struct BenchLog {
    tx: Option<SyncSender<Item>>,
    writer: Option<JoinHandle<Result<LogCounts, LogError>>>,
    dropped: u64,
    dropped_events: u64,
    has_file: bool,
}

impl BenchLog {
    /// Creates the log file (when there is a `path`) and starts its writer, which also feeds
    /// the `tap` (when there is one) with the messages of [`channels`] of `legs`; `start` is
    /// the start metadata ([`crate::schema::run_metadata`]); `capacity` records can wait in
    /// the channel (allocated now) before the loop starts dropping them. `legs` are the
    /// per-leg channels' names ([`crate::schema::leg_channels`]: none for one leg).
    pub fn create(
        path: Option<&Path>,
        tap: Option<Box<dyn LogTap>>,
        start: BTreeMap<String, String>,
        capacity: usize,
        legs: &[String],
    ) -> Result<Self, LogError> {
        let file = match path {
            Some(path) => Some(File::create(path).map_err(|source| LogError::Create {
                path: path.to_path_buf(),
                source,
            })?),
            None => None,
        };
        let has_file = file.is_some();
        let (tx, rx) = sync_channel(capacity.max(16));
        let legs = legs.to_vec();
        let writer = std::thread::Builder::new()
            .name("bench-log".into())
            .spawn(move || write_all(file, tap, start, &legs, rx))
            .map_err(LogError::Thread)?;
        Ok(Self {
            tx: Some(tx),
            writer: Some(writer),
            dropped: 0,
            dropped_events: 0,
            has_file,
        })
    }

    /// Queues one cycle without blocking; a full queue drops it (counted).
    pub fn sample(&mut self, record: &CycleRecord) {
        if let Some(tx) = &self.tx {
            match tx.try_send(Item::Sample(*record)) {
                Ok(()) => {}
                Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => self.dropped += 1,
            }
        }
    }

    /// Queues an event of the loop without blocking or allocating; a full queue drops it
    /// (counted in the result metadata's `dropped_events`).
    pub fn event(&mut self, t_ns: u64, event: LogEvent) {
        if let Some(tx) = &self.tx {
            match tx.try_send(Item::Event { t_ns, event }) {
                Ok(()) => {}
                Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                    self.dropped_events += 1;
                }
            }
        }
    }

    /// Queues a message outside the loop (a set-up note, the run's last word), waiting if the
    /// queue is full.
    pub fn message(&mut self, t_ns: u64, level: u8, text: impl Into<String>) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(Item::Message {
                t_ns,
                level,
                text: text.into(),
            });
        }
    }

    /// Whether it writes a file (else it only feeds the tap).
    pub fn has_file(&self) -> bool {
        self.has_file
    }

    /// Records dropped because the writer fell behind.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Writes the result metadata (with `dropped_samples`, and `dropped_events` when any
    /// were) and the summary, and closes the file.
    pub fn finish(mut self, mut result: BTreeMap<String, String>) -> Result<LogCounts, LogError> {
        result.insert("dropped_samples".into(), self.dropped.to_string());
        if self.dropped_events > 0 {
            result.insert("dropped_events".into(), self.dropped_events.to_string());
        }
        if let Some(tx) = self.tx.take() {
            let _ = tx.send(Item::Finish(result));
        }
        match self.writer.take() {
            Some(handle) => handle.join().map_err(|_| LogError::Panicked)?,
            None => Ok(LogCounts::default()),
        }
    }
}

impl Drop for BenchLog {
    fn drop(&mut self) {
        // Closing the channel lets the writer finish the file even on an early return.
        self.tx.take();
        if let Some(handle) = self.writer.take() {
            let _ = handle.join();
        }
    }
}
