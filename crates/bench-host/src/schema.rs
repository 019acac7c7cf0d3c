//! The bench log's format, defined once: its channels ([`channels`]: topic, schema,
//! encodings), the fields of each message as typed data ([`SAMPLE_FIELDS`], [`LEG_FIELDS`]:
//! a name, a JSON type and how to read it from the cycle's record), from which both the JSON
//! schemas and the messages are made, and the metadata at the start and the end of a run.
//! The log writer, the live view and the log readers all use these.
//!
//! | topic | schema | what |
//! | --- | --- | --- |
//! | `/bench/sample` | `cpgwalk.BenchSample` | one message per control cycle, the sensory feedback's signals included |
//! | `/log` | `foxglove.Log` | start, phase changes, warnings, the fault that stopped the run |
//! | `/bench/leg/<name>` | `cpgwalk.BenchLeg` | a two-leg run only: one message per cycle and leg, named from the robot's legs (`/bench/leg/front`, `/bench/leg/rear`) |
//!
//! A one-leg run's log has the first two channels only. A two-leg run's `/bench/sample` is
//! the first leg's and the bench's (the same fields), and each leg's own channel has its CPG
//! outputs, references, measured angles, FSRs, stance and what its CPGs were fed
//! ([`LEG_FIELDS`]), the first leg's repeating `/bench/sample`'s.
//!
//! Every message has a `timestamp` (`{sec, nsec}` since the run started) and the phase as
//! `mode` (`approach`, `walk`, `safe`); the other fields are flat: integers, booleans, and
//! numbers that are `null` where a value does not exist (measured angles of hobby servos, an
//! IR reading out of range). The feedback's signals: `feedback` (whether the CPG steps of the
//! cycle were fed the senses), `fed_load` (the foot load fed, as a fraction of the body's
//! weight), `hip_fed_rad`, `knee_fed_rad` (the angles fed) and `fed_speed_mps` (the body
//! speed fed), `null` when nothing was fed.
//!
//! Metadata: `cpgwalk.bench` ([`run_metadata`]) at the start, `cpgwalk.bench_result`
//! (outcome, message, counts, timing; for two legs each leg's stance) at the end.

use std::collections::BTreeMap;

use bench_io::controller::{CycleRecord, LegRecord};
use bench_io::mock::{MockConfig, Plant};
use bench_io::{Calibration, Protocol};
use gait::file::GaitFile;
use serde_json::{Map, Value, json};

/// The topic of every cycle's message.
pub const SAMPLE_TOPIC: &str = "/bench/sample";
/// The topic of the run's events.
pub const LOG_TOPIC: &str = "/log";
/// The start metadata's name.
pub const RUN_METADATA: &str = "cpgwalk.bench";
/// The result metadata's name.
pub const RESULT_METADATA: &str = "cpgwalk.bench_result";

/// Index of `/bench/sample` in [`channels`].
pub const SAMPLE_CHANNEL: usize = 0;
/// Index of `/log` in [`channels`].
pub const LOG_CHANNEL: usize = 1;
/// Index of the first leg's channel in [`channels`] (a two-leg run's), the second's after it.
pub const FIRST_LEG_CHANNEL: usize = 2;

/// Log levels, as `foxglove.Log` numbers them.
pub mod level {
    /// Information.
    pub const INFO: u8 = 2;
    /// A warning.
    pub const WARNING: u8 = 3;
    /// An error.
    pub const ERROR: u8 = 4;
}

/// One channel of the log: the same in the MCAP file and in the live view.
#[derive(Debug, Clone, PartialEq)]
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

/// The JSON type of a message's field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldType {
    /// A whole number.
    Integer,
    /// `true` or `false`.
    Boolean,
    /// A number, or `null` where the value does not exist (not finite).
    Number,
}

impl FieldType {
    /// The field's JSON schema.
    pub fn schema(self) -> Value {
        match self {
            Self::Integer => json!({"type": "integer"}),
            Self::Boolean => json!({"type": "boolean"}),
            Self::Number => json!({"type": ["number", "null"]}),
        }
    }

    /// Whether `value` is of this type.
    pub fn admits(self, value: &Value) -> bool {
        match self {
            Self::Integer => value.is_u64() || value.is_i64(),
            Self::Boolean => value.is_boolean(),
            Self::Number => value.is_number() || value.is_null(),
        }
    }
}

/// One field of a message: its name, its type, and how to read it (`G`: a function of the
/// record).
#[derive(Debug, Clone, Copy)]
pub struct Field<G> {
    /// The field's name.
    pub name: &'static str,
    /// Its JSON type.
    pub ty: FieldType,
    /// Its value in a message.
    pub value: G,
}

/// How a `/bench/sample` field is read from the cycle's record.
pub type SampleValue = fn(&CycleRecord) -> Value;
/// How a `/bench/leg/<name>` field is read from the cycle's record and the leg's part of it.
pub type LegValue = fn(&CycleRecord, &LegRecord) -> Value;

/// A number, or `null` where it is not finite.
fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// `{sec, nsec}` of `ns`.
fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

const fn int<G>(name: &'static str, value: G) -> Field<G> {
    Field {
        name,
        ty: FieldType::Integer,
        value,
    }
}

const fn boolean<G>(name: &'static str, value: G) -> Field<G> {
    Field {
        name,
        ty: FieldType::Boolean,
        value,
    }
}

const fn number<G>(name: &'static str, value: G) -> Field<G> {
    Field {
        name,
        ty: FieldType::Number,
        value,
    }
}

/// The fields of `/bench/sample`, besides `timestamp` and `mode`.
pub const SAMPLE_FIELDS: [Field<SampleValue>; 30] = [
    int("cycle", |r| json!(r.cycle)),
    number("t_s", |r| json!(r.t_ns as f64 * 1e-9)),
    int("mode_id", |r| json!(r.mode.id())),
    number("hip_cpg_rad", |r| num(r.cpg_rad.hip)),
    number("knee_cpg_rad", |r| num(r.cpg_rad.knee)),
    number("hip_cmd_rad", |r| num(r.cmd_rad.hip)),
    number("knee_cmd_rad", |r| num(r.cmd_rad.knee)),
    number("hip_rad", |r| num(r.measured_rad.hip)),
    number("knee_rad", |r| num(r.measured_rad.knee)),
    int("ir_counts", |r| json!(r.ir_counts)),
    number("ir_v", |r| num(r.ir_v)),
    number("ir_m", |r| num(r.ir_m)),
    int("fsr0_counts", |r| json!(r.fsr_counts[0])),
    int("fsr1_counts", |r| json!(r.fsr_counts[1])),
    number("fsr0_v", |r| num(r.fsr_v[0])),
    number("fsr1_v", |r| num(r.fsr_v[1])),
    number("fsr0_n", |r| num(r.fsr_n[0])),
    number("fsr1_n", |r| num(r.fsr_n[1])),
    number("x_body_raw_m", |r| num(r.x_body_raw_m)),
    number("x_body_m", |r| num(r.x_body_m)),
    boolean("stance", |r| json!(r.stance)),
    boolean("sensors_ok", |r| json!(r.sensors_ok)),
    number("wake_latency_us", |r| num(r.wake_latency_us)),
    number("work_us", |r| num(r.work_us)),
    int("missed", |r| json!(r.missed)),
    boolean("feedback", |r| json!(r.feedback)),
    number("fed_load", |r| num(r.fed_load)),
    number("hip_fed_rad", |r| num(r.fed_rad.hip)),
    number("knee_fed_rad", |r| num(r.fed_rad.knee)),
    number("fed_speed_mps", |r| num(r.fed_speed_mps)),
];

/// The fields of a leg's message (`/bench/leg/<name>`), besides `timestamp`, `mode` and `leg`.
pub const LEG_FIELDS: [Field<LegValue>; 20] = [
    int("cycle", |r, _| json!(r.cycle)),
    number("t_s", |r, _| json!(r.t_ns as f64 * 1e-9)),
    int("mode_id", |r, _| json!(r.mode.id())),
    number("hip_cpg_rad", |_, l| num(l.cpg_rad.hip)),
    number("knee_cpg_rad", |_, l| num(l.cpg_rad.knee)),
    number("hip_cmd_rad", |_, l| num(l.cmd_rad.hip)),
    number("knee_cmd_rad", |_, l| num(l.cmd_rad.knee)),
    number("hip_rad", |_, l| num(l.measured_rad.hip)),
    number("knee_rad", |_, l| num(l.measured_rad.knee)),
    int("fsr0_counts", |_, l| json!(l.fsr_counts[0])),
    int("fsr1_counts", |_, l| json!(l.fsr_counts[1])),
    number("fsr0_v", |_, l| num(l.fsr_v[0])),
    number("fsr1_v", |_, l| num(l.fsr_v[1])),
    number("fsr0_n", |_, l| num(l.fsr_n[0])),
    number("fsr1_n", |_, l| num(l.fsr_n[1])),
    boolean("stance", |_, l| json!(l.stance)),
    boolean("feedback", |r, _| json!(r.feedback)),
    number("fed_load", |_, l| num(l.fed_load)),
    number("hip_fed_rad", |_, l| num(l.fed_rad.hip)),
    number("knee_fed_rad", |_, l| num(l.fed_rad.knee)),
];

fn time_schema() -> Value {
    json!({
        "type": "object", "title": "time",
        "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}},
        "required": ["sec", "nsec"]
    })
}

fn mode_schema() -> Value {
    json!({"type": "string", "enum": ["approach", "walk", "safe"]})
}

/// An object schema: `timestamp`, `mode`, the `extra` string fields, then `fields`.
fn record_schema<G>(title: &str, extra: &[&str], fields: &[Field<G>]) -> Value {
    let mut props = Map::new();
    props.insert("timestamp".into(), time_schema());
    props.insert("mode".into(), mode_schema());
    for name in extra {
        props.insert((*name).into(), json!({"type": "string"}));
    }
    for f in fields {
        props.insert(f.name.into(), f.ty.schema());
    }
    let mut required = vec!["timestamp", "mode"];
    required.extend(extra);
    required.extend(fields.iter().map(|f| f.name));
    json!({"title": title, "type": "object", "properties": props, "required": required})
}

/// The JSON schema of `/bench/sample` (`cpgwalk.BenchSample`).
pub fn sample_schema() -> Value {
    record_schema("cpgwalk.BenchSample", &[], &SAMPLE_FIELDS)
}

/// The JSON schema of a leg's channel (`cpgwalk.BenchLeg`).
pub fn leg_schema() -> Value {
    record_schema("cpgwalk.BenchLeg", &["leg"], &LEG_FIELDS)
}

/// The JSON schema of `/log`: Foxglove's `foxglove.Log`.
pub fn log_schema() -> Value {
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

/// The `/bench/sample` message of a cycle.
pub fn sample_message(r: &CycleRecord) -> Value {
    let mut m = Map::new();
    m.insert("timestamp".into(), stamp(r.t_ns));
    m.insert("mode".into(), json!(r.mode.name()));
    for f in &SAMPLE_FIELDS {
        m.insert(f.name.into(), (f.value)(r));
    }
    Value::Object(m)
}

/// One leg's message: its part of the record, stamped like the record's `/bench/sample`.
pub fn leg_message(r: &CycleRecord, name: &str, leg: &LegRecord) -> Value {
    let mut m = Map::new();
    m.insert("timestamp".into(), stamp(r.t_ns));
    m.insert("mode".into(), json!(r.mode.name()));
    m.insert("leg".into(), json!(name));
    for f in &LEG_FIELDS {
        m.insert(f.name.into(), (f.value)(r, leg));
    }
    Value::Object(m)
}

/// A `/log` message.
pub fn log_message(t_ns: u64, level: u8, text: &str) -> Value {
    json!({
        "timestamp": stamp(t_ns), "level": level, "message": text,
        "name": "cpgwalk run", "file": "", "line": 0
    })
}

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

/// The log's channels, the one list: `/bench/sample` ([`SAMPLE_CHANNEL`]), `/log`
/// ([`LOG_CHANNEL`]) and, for each of `legs` ([`leg_channels`]: none for one leg),
/// `/bench/leg/<name>` from [`FIRST_LEG_CHANNEL`] on.
pub fn channels(legs: &[String]) -> Vec<ChannelSpec> {
    let json_spec = |topic: String, schema_name: &'static str, schema: Value| ChannelSpec {
        topic,
        schema_name,
        schema_encoding: "jsonschema",
        schema: serde_json::to_vec(&schema).unwrap_or_default(),
        message_encoding: "json",
    };
    let mut specs = vec![
        json_spec(SAMPLE_TOPIC.into(), "cpgwalk.BenchSample", sample_schema()),
        json_spec(LOG_TOPIC.into(), "foxglove.Log", log_schema()),
    ];
    specs.extend(
        legs.iter()
            .map(|name| json_spec(leg_topic(name), "cpgwalk.BenchLeg", leg_schema())),
    );
    specs
}

/// What a run's start metadata ([`RUN_METADATA`]) records.
#[derive(Debug, Clone, Copy)]
pub struct RunInfo<'a> {
    /// The device: a port's path, or `mock`.
    pub device: &'a str,
    /// The protocol.
    pub protocol: Protocol,
    /// The loop's rate (Hz).
    pub rate_hz: f64,
    /// The walk's duration (s).
    pub duration_s: f64,
    /// The mock's seed.
    pub seed: u64,
    /// The gait.
    pub gait: &'a GaitFile,
    /// The calibration.
    pub calibration: &'a Calibration,
    /// The robot on the bench.
    pub robot: &'a gait::Robot,
    /// The mock's configuration, on the mock.
    pub mock: Option<&'a MockConfig>,
}

/// The start metadata: device, protocol, rate, duration, seed, the gait's JSON, `feedback`
/// (`on` or `off`: whether the CPGs walk closed loop), the calibration's TOML; on the mock
/// its `plant` (and the dynamic `bench` in full); for two legs the `robot` and its `legs`.
pub fn run_metadata(info: &RunInfo<'_>) -> BTreeMap<String, String> {
    let mut meta = BTreeMap::new();
    let mut put = |key: &str, value: String| {
        meta.insert(key.to_string(), value);
    };
    if !info.robot.is_one_leg() {
        put("robot", info.robot.name().as_str().to_string());
        put("legs", leg_channels(info.robot).join(","));
    }
    match info.mock.map(|m| m.plant) {
        Some(Plant::Dynamic(bench)) => {
            put("plant", "dynamic".into());
            put("bench", bench.to_toml());
        }
        Some(Plant::Kinematic(_)) => put("plant", "kinematic".into()),
        None => {}
    }
    put("device", info.device.to_string());
    put("protocol", info.protocol.name().into());
    put("rate_hz", info.rate_hz.to_string());
    put("duration_s", info.duration_s.to_string());
    put("seed", info.seed.to_string());
    put("gait", info.gait.to_json());
    let feedback = if info.gait.genome.feedback.is_none() {
        "off"
    } else {
        "on"
    };
    put("feedback", feedback.into());
    put(
        "calibration",
        info.calibration.to_toml_string().unwrap_or_default(),
    );
    meta
}
