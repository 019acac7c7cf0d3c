//! The MCAP log of a bench run, written by its own thread so the control loop never waits on
//! the disk: the loop hands each cycle's [`CycleRecord`] (plain numbers, `Copy`) to a bounded
//! channel allocated up front, and the writer turns them into JSON messages. With `--live` the
//! writer also hands each message, the same bytes, to the live view (`live.rs`), whose channels
//! are the ones listed here ([`channels`]); a run may have either or both.
//!
//! Same conventions as the rollout logs (`mcap_log.rs`): `log_time = publish_time =` ns since
//! the run started, a JSON schema on every channel, flat numeric fields (`null` where a value
//! does not exist, e.g. measured angles of hobby servos or an IR reading out of range),
//! zstd chunks of 64 KiB (a crash loses at most one), and the summary written at the end.
//!
//! | topic | schema | what |
//! | --- | --- | --- |
//! | `/bench/sample` | `cpgwalk.BenchSample` | one message per control cycle, the sensory feedback's signals included |
//! | `/log` | `foxglove.Log` | start, phase changes, warnings, the fault that stopped the run |
//! | `/bench/leg/<name>` | `cpgwalk.BenchLeg` | a two-leg run only: one message per cycle and leg, named from the robot's legs (`/bench/leg/front`, `/bench/leg/rear`) |
//!
//! A one-leg run's log has the first two channels only, as it always had. A two-leg run's
//! `/bench/sample` is the first leg's and the bench's (the same fields), and each leg's own
//! channel has its CPG outputs, references, measured angles, FSRs, stance and what its CPGs
//! were fed ([`LEG_FIELDS`]), the first leg's repeating `/bench/sample`'s.
//!
//! The feedback's signals are fields of `/bench/sample` (added after the older ones, which are
//! unchanged): `feedback` (whether the CPG steps of the cycle were fed the senses: a walk cycle
//! of a gait with feedback), `fed_load` (the foot load fed, as a fraction of the body's weight)
//! and `hip_fed_rad`, `knee_fed_rad` (the angles fed: measured, or the references last written
//! where the servos measure nothing), `fed_speed_mps` (the body speed fed, from the IR
//! estimate), `null` when nothing was fed.
//!
//! Metadata: `cpgwalk.bench` (device, protocol, rate, calibration TOML, gait JSON, `feedback`
//! `on` or `off`; for two legs the `robot` and its `legs`) at the start,
//! `cpgwalk.bench_result` (outcome, message, counts, timing; for two legs each leg's stance)
//! at the end.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;

use anyhow::{Context, Result};
pub use bench_io::controller::{CycleRecord, LegRecord};
use serde_json::{Value, json};

use crate::live::LiveServer;

/// What the loop sends to the writer.
#[expect(
    clippy::large_enum_variant,
    reason = "records go by value through the channel allocated up front: boxing one would \
              allocate every cycle"
)]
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

/// One channel of the log: the same in the MCAP file and in the live view.
pub struct ChannelSpec {
    /// The topic.
    pub topic: String,
    /// The schema's name.
    pub schema_name: &'static str,
    /// The schema's encoding.
    pub schema_encoding: &'static str,
    /// The schema.
    pub schema: Vec<u8>,
    /// The messages' encoding.
    pub message_encoding: &'static str,
}

/// Index of `/bench/sample` in [`channels`].
const SAMPLES: usize = 0;
/// Index of `/log` in [`channels`].
const LOG: usize = 1;
/// Index of the first leg's channel in [`channels`] (a two-leg run's), the second's after it.
const FIRST_LEG: usize = 2;

/// The names of a robot's per-leg channels: none for one leg (its log keeps the one-leg
/// channels), else its legs' names.
pub fn leg_channels(robot: &gait::Robot) -> Vec<String> {
    if robot.is_one_leg() {
        return Vec::new();
    }
    robot
        .legs()
        .iter()
        .map(|m| m.name.as_str().to_string())
        .collect()
}

/// The topic of a leg's channel.
pub fn leg_topic(name: &str) -> String {
    format!("/bench/leg/{name}")
}

/// The log's channels, the one list: `/bench/sample` ([`SAMPLES`]), `/log` ([`LOG`]) and,
/// for each of `legs` ([`leg_channels`]: none for one leg), `/bench/leg/<name>` from
/// [`FIRST_LEG`] on.
pub fn channels(legs: &[String]) -> Vec<ChannelSpec> {
    let json = |value: Value| serde_json::to_vec(&value).unwrap_or_default();
    let mut specs = vec![
        ChannelSpec {
            topic: "/bench/sample".into(),
            schema_name: "cpgwalk.BenchSample",
            schema_encoding: "jsonschema",
            schema: json(sample_schema()),
            message_encoding: "json",
        },
        ChannelSpec {
            topic: "/log".into(),
            schema_name: "foxglove.Log",
            schema_encoding: "jsonschema",
            schema: json(log_schema()),
            message_encoding: "json",
        },
    ];
    specs.extend(legs.iter().map(|name| ChannelSpec {
        topic: leg_topic(name),
        schema_name: "cpgwalk.BenchLeg",
        schema_encoding: "jsonschema",
        schema: json(leg_schema()),
        message_encoding: "json",
    }));
    specs
}

/// The log of a run: the sending end, and the writer thread.
pub struct BenchLog {
    tx: Option<SyncSender<Item>>,
    writer: Option<JoinHandle<Result<LogCounts>>>,
    dropped: u64,
    has_file: bool,
}

const SAMPLE_FIELDS: [&str; 30] = [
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
    "feedback",
    "fed_load",
    "hip_fed_rad",
    "knee_fed_rad",
    "fed_speed_mps",
];

/// The fields of a leg's message (`/bench/leg/<name>`), besides `timestamp`, `mode` and `leg`.
pub const LEG_FIELDS: [&str; 20] = [
    "cycle",
    "t_s",
    "mode_id",
    "hip_cpg_rad",
    "knee_cpg_rad",
    "hip_cmd_rad",
    "knee_cmd_rad",
    "hip_rad",
    "knee_rad",
    "fsr0_counts",
    "fsr1_counts",
    "fsr0_v",
    "fsr1_v",
    "fsr0_n",
    "fsr1_n",
    "stance",
    "feedback",
    "fed_load",
    "hip_fed_rad",
    "knee_fed_rad",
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
            "stance" | "sensors_ok" | "feedback" => json!("boolean"),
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

fn leg_schema() -> Value {
    let mut props = serde_json::Map::new();
    props.insert("timestamp".into(), time_schema());
    for f in LEG_FIELDS {
        let kind = match f {
            "stance" | "feedback" => json!("boolean"),
            "cycle" | "mode_id" | "fsr0_counts" | "fsr1_counts" => json!("integer"),
            _ => json!(["number", "null"]),
        };
        props.insert(f.into(), json!({ "type": kind }));
    }
    props.insert(
        "mode".into(),
        json!({"type": "string", "enum": ["approach", "walk", "safe"]}),
    );
    props.insert("leg".into(), json!({"type": "string"}));
    let mut required: Vec<&str> = vec!["timestamp", "mode", "leg"];
    required.extend(LEG_FIELDS);
    json!({"title": "cpgwalk.BenchLeg", "type": "object", "properties": props, "required": required})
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
        "hip_cpg_rad": num(r.cpg_rad.hip),
        "knee_cpg_rad": num(r.cpg_rad.knee),
        "hip_cmd_rad": num(r.cmd_rad.hip),
        "knee_cmd_rad": num(r.cmd_rad.knee),
        "hip_rad": num(r.measured_rad.hip),
        "knee_rad": num(r.measured_rad.knee),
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
        "feedback": r.feedback,
        "fed_load": num(r.fed_load),
        "hip_fed_rad": num(r.fed_rad.hip),
        "knee_fed_rad": num(r.fed_rad.knee),
        "fed_speed_mps": num(r.fed_speed_mps),
    })
}

/// One leg's message: its part of the record, stamped like the record's `/bench/sample`.
fn leg_json(r: &CycleRecord, name: &str, leg: &LegRecord) -> Value {
    json!({
        "timestamp": stamp(r.t_ns),
        "cycle": r.cycle,
        "t_s": r.t_ns as f64 * 1e-9,
        "mode": r.mode.name(),
        "mode_id": r.mode.id(),
        "leg": name,
        "hip_cpg_rad": num(leg.cpg_rad.hip),
        "knee_cpg_rad": num(leg.cpg_rad.knee),
        "hip_cmd_rad": num(leg.cmd_rad.hip),
        "knee_cmd_rad": num(leg.cmd_rad.knee),
        "hip_rad": num(leg.measured_rad.hip),
        "knee_rad": num(leg.measured_rad.knee),
        "fsr0_counts": leg.fsr_counts[0],
        "fsr1_counts": leg.fsr_counts[1],
        "fsr0_v": num(leg.fsr_v[0]),
        "fsr1_v": num(leg.fsr_v[1]),
        "fsr0_n": num(leg.fsr_n[0]),
        "fsr1_n": num(leg.fsr_n[1]),
        "stance": leg.stance,
        "feedback": r.feedback,
        "fed_load": num(leg.fed_load),
        "hip_fed_rad": num(leg.fed_rad.hip),
        "knee_fed_rad": num(leg.fed_rad.knee),
    })
}

/// Where the writer puts each message: the MCAP file, the live view, or both.
struct Sinks {
    /// The file and its channel IDs, in [`channels`]' order.
    mcap: Option<(mcap::Writer<BufWriter<File>>, Vec<u16>)>,
    live: Option<LiveServer>,
}

impl Sinks {
    fn open(file: Option<File>, live: Option<LiveServer>, legs: &[String]) -> Result<Self> {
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
        Ok(Self { mcap, live })
    }

    /// Whether a message of channel `index` goes anywhere (the file, or a subscribed viewer).
    fn wanted(&self, index: usize) -> bool {
        self.mcap.is_some() || self.live.as_ref().is_some_and(|l| l.wanted(index))
    }

    fn write(&mut self, index: usize, sequence: u64, ns: u64, data: &[u8]) -> Result<()> {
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
        if let Some(live) = &self.live {
            live.publish(index, ns, data);
        }
        Ok(())
    }

    fn metadata(&mut self, name: &str, metadata: BTreeMap<String, String>) -> Result<()> {
        if let Some((writer, _)) = &mut self.mcap {
            writer.write_metadata(&mcap::records::Metadata {
                name: name.into(),
                metadata,
            })?;
        }
        Ok(())
    }

    /// Writes the summary and closes the file, and closes the live view.
    fn finish(self) -> Result<()> {
        if let Some(live) = self.live {
            live.stop();
        }
        if let Some((mut writer, _)) = self.mcap {
            writer.finish()?;
            let mut inner = writer.into_inner();
            inner.flush()?;
        }
        Ok(())
    }
}

fn write_all(
    file: Option<File>,
    live: Option<LiveServer>,
    start: BTreeMap<String, String>,
    legs: &[String],
    rx: Receiver<Item>,
) -> Result<LogCounts> {
    let mut sinks = Sinks::open(file, live, legs)?;
    sinks.metadata("cpgwalk.bench", start)?;
    let mut counts = LogCounts::default();
    let mut buf = Vec::with_capacity(1024);
    let mut result = BTreeMap::new();
    // Ends when the loop sends Finish or drops its sender (then the log still closes).
    for item in rx {
        let (channel, sequence, ns, value) = match item {
            Item::Sample(r) => {
                counts.samples += 1;
                // A two-leg run's legs, each on its channel.
                for ((_, part), (i, name)) in r.legs().iter().zip(legs.iter().enumerate()) {
                    let channel = FIRST_LEG + i;
                    if sinks.wanted(channel) {
                        buf.clear();
                        serde_json::to_writer(&mut buf, &leg_json(&r, name, part))?;
                        sinks.write(channel, counts.samples, r.t_ns, &buf)?;
                    }
                }
                if !sinks.wanted(SAMPLES) {
                    continue;
                }
                (SAMPLES, counts.samples, r.t_ns, sample_json(&r))
            }
            Item::Event { t_ns, level, text } => {
                counts.events += 1;
                let value = json!({
                    "timestamp": stamp(t_ns), "level": level, "message": text,
                    "name": "cpgwalk run", "file": "", "line": 0
                });
                (LOG, counts.events, t_ns, value)
            }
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
    sinks.metadata("cpgwalk.bench_result", result)?;
    sinks.finish()?;
    Ok(counts)
}

impl BenchLog {
    /// Creates the log file (when there is a `path`) and starts its writer, which also feeds
    /// the `live` view (when there is one, serving [`channels`] of `legs`); `capacity` records
    /// can wait in the channel (allocated now) before the loop starts dropping them. `legs`
    /// are the per-leg channels' names ([`leg_channels`]: none for one leg).
    pub fn create(
        path: Option<&Path>,
        live: Option<LiveServer>,
        start: BTreeMap<String, String>,
        capacity: usize,
        legs: &[String],
    ) -> Result<Self> {
        let file = match path {
            Some(path) => Some(
                File::create(path)
                    .with_context(|| format!("cannot create the log {}", path.display()))?,
            ),
            None => None,
        };
        let has_file = file.is_some();
        let (tx, rx) = sync_channel(capacity.max(16));
        let legs = legs.to_vec();
        let writer = std::thread::Builder::new()
            .name("bench-log".into())
            .spawn(move || write_all(file, live, start, &legs, rx))
            .context("cannot start the log writer thread")?;
        Ok(Self {
            tx: Some(tx),
            writer: Some(writer),
            dropped: 0,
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

    /// Whether it writes a file (else it only feeds the live view).
    pub fn has_file(&self) -> bool {
        self.has_file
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
