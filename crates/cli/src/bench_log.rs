//! The MCAP log of a bench run, written by its own thread so the control loop never waits on
//! the disk: the loop hands each cycle's [`CycleRecord`] (plain numbers, `Copy`) to a bounded
//! channel allocated up front, and the writer turns them into JSON messages.
//!
//! Same conventions as the rollout logs (`mcap_log.rs`): `log_time = publish_time =` ns since
//! the run started, a JSON schema on every channel, flat numeric fields (`null` where a value
//! does not exist, e.g. measured angles of hobby servos or an IR reading out of range),
//! zstd chunks of 64 KiB (a crash loses at most one), and the summary written at the end.
//!
//! | topic | schema | what |
//! | --- | --- | --- |
//! | `/bench/sample` | `cpgwalk.BenchSample` | one message per control cycle |
//! | `/log` | `foxglove.Log` | start, phase changes, warnings, the fault that stopped the run |
//!
//! Metadata: `cpgwalk.bench` (device, protocol, rate, calibration TOML, gait JSON) at the
//! start, `cpgwalk.bench_result` (outcome, message, counts, timing) at the end.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use anyhow::{Context, Result};
pub use bench_io::controller::CycleRecord;
use serde_json::{Value, json};

/// What the loop sends to the writer.
enum Item {
    Sample(CycleRecord),
    Event { t_ns: u64, level: u8, text: String },
    Finish(BTreeMap<String, String>),
}

/// Log levels, as `foxglove.Log` numbers them.
pub mod level {
    /// Information.
    pub const INFO: u8 = 2;
    /// A warning.
    pub const WARNING: u8 = 3;
    /// An error.
    pub const ERROR: u8 = 4;
}

/// What the writer wrote.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LogCounts {
    /// `/bench/sample` messages.
    pub samples: u64,
    /// `/log` messages.
    pub events: u64,
}

/// The log of a run: the sending end, and the writer thread.
pub struct BenchLog {
    tx: Option<SyncSender<Item>>,
    writer: Option<JoinHandle<Result<LogCounts>>>,
    dropped: u64,
}

const SAMPLE_FIELDS: [&str; 25] = [
    "cycle",
    "t_s",
    "mode_id",
    "hip_cpg_rad",
    "knee_cpg_rad",
    "hip_cmd_rad",
    "knee_cmd_rad",
    "hip_rad",
    "knee_rad",
    "ir_counts",
    "ir_v",
    "ir_m",
    "fsr0_counts",
    "fsr1_counts",
    "fsr0_v",
    "fsr1_v",
    "fsr0_n",
    "fsr1_n",
    "x_body_raw_m",
    "x_body_m",
    "stance",
    "sensors_ok",
    "wake_latency_us",
    "work_us",
    "missed",
];

fn time_schema() -> Value {
    json!({
        "type": "object", "title": "time",
        "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}},
        "required": ["sec", "nsec"]
    })
}

fn sample_schema() -> Value {
    let mut props = serde_json::Map::new();
    props.insert("timestamp".into(), time_schema());
    for f in SAMPLE_FIELDS {
        let kind = match f {
            "stance" | "sensors_ok" => json!("boolean"),
            "cycle" | "mode_id" | "ir_counts" | "fsr0_counts" | "fsr1_counts" | "missed" => {
                json!("integer")
            }
            _ => json!(["number", "null"]),
        };
        props.insert(f.into(), json!({ "type": kind }));
    }
    props.insert(
        "mode".into(),
        json!({"type": "string", "enum": ["approach", "walk", "safe"]}),
    );
    let mut required: Vec<&str> = vec!["timestamp", "mode"];
    required.extend(SAMPLE_FIELDS);
    json!({"title": "cpgwalk.BenchSample", "type": "object", "properties": props, "required": required})
}

fn log_schema() -> Value {
    json!({
        "title": "foxglove.Log", "type": "object",
        "properties": {
            "timestamp": time_schema(),
            "level": {"type": "integer", "minimum": 0, "maximum": 5},
            "message": {"type": "string"},
            "name": {"type": "string"},
            "file": {"type": "string"},
            "line": {"type": "integer", "minimum": 0}
        },
        "required": ["timestamp", "level", "message", "name", "file", "line"]
    })
}

fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn sample_json(r: &CycleRecord) -> Value {
    json!({
        "timestamp": stamp(r.t_ns),
        "cycle": r.cycle,
        "t_s": r.t_ns as f64 * 1e-9,
        "mode": r.mode.name(),
        "mode_id": r.mode.id(),
        "hip_cpg_rad": num(r.hip_cpg_rad),
        "knee_cpg_rad": num(r.knee_cpg_rad),
        "hip_cmd_rad": num(r.hip_cmd_rad),
        "knee_cmd_rad": num(r.knee_cmd_rad),
        "hip_rad": num(r.hip_rad),
        "knee_rad": num(r.knee_rad),
        "ir_counts": r.ir_counts,
        "ir_v": num(r.ir_v),
        "ir_m": num(r.ir_m),
        "fsr0_counts": r.fsr_counts[0],
        "fsr1_counts": r.fsr_counts[1],
        "fsr0_v": num(r.fsr_v[0]),
        "fsr1_v": num(r.fsr_v[1]),
        "fsr0_n": num(r.fsr_n[0]),
        "fsr1_n": num(r.fsr_n[1]),
        "x_body_raw_m": num(r.x_body_raw_m),
        "x_body_m": num(r.x_body_m),
        "stance": r.stance,
        "sensors_ok": r.sensors_ok,
        "wake_latency_us": num(r.wake_latency_us),
        "work_us": num(r.work_us),
        "missed": r.missed,
    })
}

fn write_all(file: File, start: BTreeMap<String, String>, rx: Receiver<Item>) -> Result<LogCounts> {
    let mut writer = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(64 * 1024))
        .profile("")
        .create(BufWriter::new(file))?;
    let sample_schema = writer.add_schema(
        "cpgwalk.BenchSample",
        "jsonschema",
        &serde_json::to_vec(&sample_schema())?,
    )?;
    let samples = writer.add_channel(sample_schema, "/bench/sample", "json", &BTreeMap::new())?;
    let log_schema = writer.add_schema(
        "foxglove.Log",
        "jsonschema",
        &serde_json::to_vec(&log_schema())?,
    )?;
    let log = writer.add_channel(log_schema, "/log", "json", &BTreeMap::new())?;
    writer.write_metadata(&mcap::records::Metadata {
        name: "cpgwalk.bench".into(),
        metadata: start,
    })?;
    let mut counts = LogCounts::default();
    let mut buf = Vec::with_capacity(1024);
    let mut result = BTreeMap::new();
    // Ends when the loop sends Finish or drops its sender (then the log still closes).
    for item in rx {
        let (channel, sequence, ns, value) = match item {
            Item::Sample(r) => {
                counts.samples += 1;
                (samples, counts.samples, r.t_ns, sample_json(&r))
            }
            Item::Event { t_ns, level, text } => {
                counts.events += 1;
                let value = json!({
                    "timestamp": stamp(t_ns), "level": level, "message": text,
                    "name": "cpgwalk run", "file": "", "line": 0
                });
                (log, counts.events, t_ns, value)
            }
            Item::Finish(meta) => {
                result = meta;
                break;
            }
        };
        buf.clear();
        serde_json::to_writer(&mut buf, &value)?;
        writer.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: sequence as u32,
                log_time: ns,
                publish_time: ns,
            },
            &buf,
        )?;
    }
    result.insert("samples".into(), counts.samples.to_string());
    writer.write_metadata(&mcap::records::Metadata {
        name: "cpgwalk.bench_result".into(),
        metadata: result,
    })?;
    writer.finish()?;
    let mut inner = writer.into_inner();
    inner.flush()?;
    Ok(counts)
}

impl BenchLog {
    /// Creates the log file and starts its writer; `capacity` records can wait in the
    /// channel (allocated now) before the loop starts dropping them.
    pub fn create(path: &Path, start: BTreeMap<String, String>, capacity: usize) -> Result<Self> {
        let file = File::create(path)
            .with_context(|| format!("cannot create the log {}", path.display()))?;
        let (tx, rx) = sync_channel(capacity.max(16));
        let writer = std::thread::Builder::new()
            .name("bench-log".into())
            .spawn(move || write_all(file, start, rx))
            .context("cannot start the log writer thread")?;
        Ok(Self {
            tx: Some(tx),
            writer: Some(writer),
            dropped: 0,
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

    /// Queues a log message (rare: phase changes and faults), waiting if the queue is full.
    pub fn event(&mut self, t_ns: u64, level: u8, text: impl Into<String>) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(Item::Event {
                t_ns,
                level,
                text: text.into(),
            });
        }
    }

    /// Records dropped because the writer fell behind.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Writes the result metadata and the summary, and closes the file.
    pub fn finish(mut self, mut result: BTreeMap<String, String>) -> Result<LogCounts> {
        result.insert("dropped_samples".into(), self.dropped.to_string());
        if let Some(tx) = self.tx.take() {
            let _ = tx.send(Item::Finish(result));
        }
        match self.writer.take() {
            Some(handle) => match handle.join() {
                Ok(r) => r.context("writing the MCAP log"),
                Err(_) => anyhow::bail!("the log writer thread panicked"),
            },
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
