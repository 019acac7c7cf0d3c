//! MCAP logs of a rollout: one channel per concern, JSON messages with a JSON schema on every
//! channel, `log_time = publish_time =` the simulated time in ns, chunked and indexed with a
//! summary section, so Foxglove and PlotJuggler open and plot them. Chunks are LZ4: a 10 s
//! log is 2.4 MB written in ~15 ms, where zstd took ~40 ms for 1.9 MB (the end of every
//! `evolve` writes one).
//!
//! | topic | schema | fields |
//! | --- | --- | --- |
//! | `/joints` | `cpgwalk.Joints` | `theta2`, `theta3` (actual), `theta2_cmd`, `theta3_cmd` (rad) |
//! | `/cpg` | `cpgwalk.Cpg` | `V2`, `q2`, `V3`, `q3` |
//! | `/body` | `cpgwalk.Body` | `x_b`, `x_foot`, `y_foot` (m) |
//! | `/contact` | `cpgwalk.Contact` | `stance` (bool) |
//! | `/dynamics` | `cpgwalk.Dynamics` | `dx_b` (m/s), `dtheta2`, `dtheta3` (rad/s), `f_normal`, `f_tangential` (N), `tau2`, `tau3` (N·m); dynamic model only |
//!
//! The fields are the trace's columns (`gait::columns`).
//! Every message also carries `timestamp: {sec, nsec}` (Foxglove's time) and the sample
//! index `k`. The metadata record `cpgwalk.gait` holds the gait file (genome, settings,
//! costs) as JSON under the key `gait`.

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use anyhow::{Context, Result, bail};
use gait::Trace;
use gait::file::GaitFile;
use mcap_read::McapLog;
use serde_json::{Map, Value, json};

/// The channels: topic, schema name, and the fields after `timestamp` and `k`; the last one
/// only with the dynamic model.
const CHANNELS: [(&str, &str, &[&str]); 5] = [
    (
        "/joints",
        "cpgwalk.Joints",
        &["theta2", "theta3", "theta2_cmd", "theta3_cmd"],
    ),
    ("/cpg", "cpgwalk.Cpg", &["V2", "q2", "V3", "q3"]),
    ("/body", "cpgwalk.Body", &["x_b", "x_foot", "y_foot"]),
    ("/contact", "cpgwalk.Contact", &["stance"]),
    (
        "/dynamics",
        "cpgwalk.Dynamics",
        &[
            "dx_b",
            "dtheta2",
            "dtheta3",
            "f_normal",
            "f_tangential",
            "tau2",
            "tau3",
        ],
    ),
];

/// A two-leg robot's second leg's channel (`gait::columns::SECOND_LEG_COLUMNS`).
const SECOND_LEG: Channel = (
    "/leg2",
    "cpgwalk.Leg",
    &[
        "leg2.theta2",
        "leg2.theta3",
        "leg2.theta2_cmd",
        "leg2.theta3_cmd",
        "leg2.V2",
        "leg2.q2",
        "leg2.V3",
        "leg2.q3",
        "leg2.x_foot",
        "leg2.y_foot",
        "leg2.stance",
    ],
);

/// A channel: topic, schema name, fields.
type Channel = (&'static str, &'static str, &'static [&'static str]);

/// The channels a trace has: all but `/dynamics` for a kinematic one, and `/leg2` for a
/// two-leg robot's.
fn channels(dynamic: bool, two_legs: bool) -> Vec<Channel> {
    let mut c = if dynamic {
        CHANNELS.to_vec()
    } else {
        CHANNELS[..4].to_vec()
    };
    if two_legs {
        c.push(SECOND_LEG);
    }
    c
}

/// The JSON schema of a channel's messages.
fn schema(name: &str, fields: &[&str]) -> Value {
    let mut props = Map::new();
    props.insert(
        "timestamp".into(),
        json!({
            "type": "object", "title": "time",
            "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}},
            "required": ["sec", "nsec"]
        }),
    );
    props.insert(
        "k".into(),
        json!({"type": "integer", "minimum": 0, "description": "sample index"}),
    );
    for f in fields {
        let kind = if *f == gait::columns::STANCE {
            "boolean"
        } else {
            "number"
        };
        props.insert((*f).into(), json!({ "type": kind }));
    }
    let mut required = vec!["timestamp".to_string(), "k".to_string()];
    required.extend(fields.iter().map(|f| (*f).to_string()));
    json!({"title": name, "type": "object", "properties": props, "required": required})
}

/// The simulated time of sample `t` (s) in ns.
fn nanos(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

/// A message field: its name and its column (`None` for the boolean `stance`).
type Field<'a> = (&'static str, Option<&'a [f64]>);

/// Writes `trace` (the rollout of `gait`) as an MCAP log to `w`.
pub fn write_rollout<W: Write + Seek>(w: W, trace: &Trace, gait: &GaitFile) -> Result<()> {
    let mut writer = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Lz4))
        .chunk_size(Some(256 * 1024))
        .profile("")
        .create(w)?;
    let mut ids = Vec::new();
    let channels = channels(trace.is_dynamic(), trace.has_two_legs());
    for &(topic, name, fields) in &channels {
        let schema_id = writer.add_schema(
            name,
            "jsonschema",
            &serde_json::to_vec(&schema(name, fields))?,
        )?;
        ids.push(writer.add_channel(schema_id, topic, "json", &BTreeMap::new())?);
    }
    // Each message is written straight into one buffer (no JSON tree per sample); numbers go
    // through serde_json, so they print as shortest round-trip floats and NaN as null.
    let channels: Vec<Vec<Field<'_>>> = channels
        .iter()
        .map(|(_, _, fields)| fields.iter().map(|f| (*f, trace.column(f))).collect())
        .collect();
    let mut buf = Vec::with_capacity(256);
    for i in 0..trace.len() {
        let ns = nanos(trace.t()[i]);
        for (c, fields) in channels.iter().enumerate() {
            buf.clear();
            write!(
                buf,
                "{{\"timestamp\":{{\"sec\":{},\"nsec\":{}}},\"k\":{i}",
                ns / 1_000_000_000,
                ns % 1_000_000_000
            )?;
            for (name, values) in fields {
                write!(buf, ",\"{name}\":")?;
                match values {
                    Some(values) => serde_json::to_writer(&mut buf, &values[i])?,
                    None => {
                        buf.extend_from_slice(if trace.stance()[i] { b"true" } else { b"false" })
                    }
                }
            }
            buf.push(b'}');
            writer.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ids[c],
                    sequence: i as u32,
                    log_time: ns,
                    publish_time: ns,
                },
                &buf,
            )?;
        }
    }
    writer.write_metadata(&mcap::records::Metadata {
        name: "cpgwalk.gait".into(),
        metadata: BTreeMap::from([("gait".to_string(), gait.to_json())]),
    })?;
    writer.finish()?;
    Ok(())
}

/// A rollout log read back: the trace and, if present, the gait it came from.
pub struct RolloutLog {
    /// Every sample.
    pub trace: Trace,
    /// The gait file stored in the metadata.
    pub gait: Option<GaitFile>,
}

/// The most messages a rollout log may hold: one per channel and sample of the longest
/// rollout allowed (`gait::limits::MAX_STEPS`); more is not a cpgwalk log, and is refused
/// before its columns fill memory.
const MAX_MESSAGES: u64 = (gait::limits::MAX_STEPS + 1) * (CHANNELS.len() as u64 + 1);

/// Reads a log written by [`write_rollout`] from its checked records
/// ([`mcap_read::McapLog`], which named any corrupt record already).
pub fn read_rollout(log: &McapLog<'_>) -> Result<RolloutLog> {
    if let Some(at) = log.cut_at() {
        bail!(
            "the file ends mid-record at byte {at}: a rollout log is written whole, so this one \
             is cut short or corrupt"
        );
    }
    if log.message_count() > MAX_MESSAGES {
        bail!(
            "the log has {} messages, more than the {MAX_MESSAGES} of the longest rollout \
             allowed: it is not a cpgwalk rollout log",
            log.message_count()
        );
    }
    let mut columns: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    let mut stance = Vec::new();
    let mut times = Vec::new();
    let mut seen = 0usize;
    for message in log.messages() {
        let message = message?;
        let topic = message.channel.topic.as_str();
        let known = CHANNELS.iter().chain([&SECOND_LEG]);
        let Some((_, _, fields)) = known.into_iter().find(|(t, _, _)| *t == topic) else {
            continue;
        };
        seen += 1;
        let value: Value = serde_json::from_slice(&message.data)
            .with_context(|| format!("message on {topic} is not JSON"))?;
        for f in *fields {
            let v = value
                .get(f)
                .with_context(|| format!("message on {topic} lacks `{f}`"))?;
            if *f == gait::columns::STANCE {
                stance.push(v.as_bool().context("`stance` is not a boolean")?);
            } else {
                let x = v
                    .as_f64()
                    .with_context(|| format!("`{f}` is not a number"))?;
                columns.entry(f).or_default().push(x);
            }
        }
        if topic == "/joints" {
            times.push(message.log_time as f64 * 1e-9);
        }
    }
    if seen == 0 {
        bail!(
            "the log has no /joints, /cpg, /body or /contact messages: it is not a cpgwalk rollout log"
        );
    }
    let dynamic = columns.contains_key("f_normal");
    columns.insert("t", times);
    let trace = Trace::from_columns(|name| columns.remove(name), stance, dynamic)
        .context("the log's channels do not make a trace")?;
    let gait = log
        .metadata("cpgwalk.gait")
        .and_then(|m| m.get("gait"))
        .map(|text| GaitFile::from_json(text))
        .transpose()
        .context("the log's stored gait file is invalid")?;
    Ok(RolloutLog { trace, gait })
}
