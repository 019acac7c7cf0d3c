//! The bench log: a run on the mock written to MCAP and read back, every message checked
//! against its channel's schema and against the records the loop produced; the tap; a
//! two-leg run's per-leg channels.

use std::collections::BTreeMap;
use std::sync::atomic::AtomicU32;
use std::sync::{Arc, Mutex};

use bench_host::schema::{
    ChannelSpec, FieldType, LEG_FIELDS, RESULT_METADATA, RUN_METADATA, RunInfo, SAMPLE_FIELDS,
    channels, leg_topic, run_metadata,
};
use bench_host::text::outcome;
use bench_host::{BenchLog, LogTap, SimulatedTime, drive, finish_log};
use bench_io::Protocol;
use bench_io::controller::{CycleRecord, Phase};
use bench_io::mock::MockConfig;
use gait::file::GaitFile;
use gait::{Genome, Settings};
use mcap_read::{Ending, McapLog};
use serde_json::Value;

use crate::common::{config, controller, mock_bench, temp_path};

/// Checks `message` against the JSON schema `schema` of a channel: every required property
/// present, of its declared type, and no property the schema does not declare.
fn conforms(schema: &Value, message: &Value) -> Result<(), String> {
    let props = schema["properties"].as_object().ok_or("no properties")?;
    let object = message.as_object().ok_or("not an object")?;
    for name in schema["required"].as_array().ok_or("no required")? {
        let name = name.as_str().ok_or("a required name")?;
        if !object.contains_key(name) {
            return Err(format!("{name} missing"));
        }
    }
    for (name, value) in object {
        let declared = props.get(name).ok_or(format!("{name} not in the schema"))?;
        let types: Vec<&str> = match &declared["type"] {
            Value::String(t) => vec![t.as_str()],
            Value::Array(ts) => ts.iter().filter_map(Value::as_str).collect(),
            _ => return Err(format!("{name}: no type")),
        };
        let ok = types.iter().any(|t| match *t {
            "integer" => value.is_u64() || value.is_i64(),
            "number" => value.is_number(),
            "null" => value.is_null(),
            "boolean" => value.is_boolean(),
            "string" => value.is_string(),
            "object" => value.is_object(),
            _ => false,
        });
        if !ok {
            return Err(format!("{name} = {value} is not of type {types:?}"));
        }
        if let Some(allowed) = declared["enum"].as_array()
            && !allowed.contains(value)
        {
            return Err(format!("{name} = {value} is not one of {allowed:?}"));
        }
    }
    Ok(())
}

/// The number a message holds for a float the record holds (`null` where not finite).
fn same(logged: &Value, x: f64) -> bool {
    if x.is_finite() {
        logged.as_f64() == Some(x)
    } else {
        logged.is_null()
    }
}

/// A 1 s run on the mock logged to a file: the file's channels are [`channels`]' (topics,
/// schemas, encodings), every message conforms to its schema, `/bench/sample` holds one
/// message per written cycle with the record's numbers (floats exactly), `/log` has the
/// typed events as text in order and the last word, and both metadata records are there.
#[test]
fn a_logged_run_reads_back_as_its_schema_says_and_as_the_loop_recorded() {
    let path = temp_path("run.mcap");
    let gait = GaitFile::new(Genome::EXAMPLE, Settings::default());
    let calibration = bench_io::Calibration::default();
    let mock = MockConfig::for_protocol(Protocol::Firmata, 5);
    let info = RunInfo {
        device: "mock",
        protocol: Protocol::Firmata,
        rate_hz: 100.0,
        duration_s: 1.0,
        seed: 5,
        gait: &gait,
        calibration: &calibration,
        robot: &gait::Robot::ONE_LEG,
        mock: Some(&mock),
    };
    let mut log =
        Some(BenchLog::create(Some(&path), None, run_metadata(&info), 4096, &[]).unwrap());
    let mut bench = mock_bench(Protocol::Firmata, 5);
    let mut ctrl = controller(config(1.0));
    let mut records: Vec<CycleRecord> = Vec::new();
    let stats = drive(
        &mut bench,
        &mut SimulatedTime::default(),
        &mut ctrl,
        &mut log,
        &AtomicU32::new(0),
        &mut |r| records.push(*r),
    );
    let summary = ctrl.summary();
    let t_end = summary.cycles * ctrl.config().period_ns();
    let closed = finish_log(
        log.take().unwrap(),
        t_end,
        None,
        outcome(summary.fault.as_ref()),
        &ctrl,
        &stats,
        &[],
    )
    .unwrap();
    assert_eq!(closed.counts.samples, records.len() as u64);
    assert_eq!(closed.dropped, 0);
    assert!(
        closed
            .to_string()
            .starts_with(&format!("log: {} samples", records.len()))
    );

    let bytes = std::fs::read(&path).unwrap();
    let file = McapLog::open(&bytes, Ending::Complete).unwrap();
    let specs: BTreeMap<String, ChannelSpec> = channels(&[])
        .into_iter()
        .map(|c| (c.topic.clone(), c))
        .collect();
    let mut samples = Vec::new();
    let mut events = Vec::new();
    for message in file.messages() {
        let message = message.unwrap();
        let channel = &message.channel;
        let spec = &specs[&channel.topic];
        let schema = channel.schema.as_ref().expect("every channel has a schema");
        assert_eq!(schema.name, spec.schema_name);
        assert_eq!(schema.encoding, spec.schema_encoding);
        assert_eq!(&schema.data[..], &spec.schema[..]);
        assert_eq!(channel.message_encoding, spec.message_encoding);
        let schema: Value = serde_json::from_slice(&schema.data).unwrap();
        let value: Value = serde_json::from_slice(&message.data).unwrap();
        conforms(&schema, &value).unwrap_or_else(|e| panic!("{}: {e}: {value}", channel.topic));
        match channel.topic.as_str() {
            "/bench/sample" => samples.push((message.log_time, value)),
            "/log" => events.push(value["message"].as_str().unwrap().to_string()),
            other => panic!("unexpected channel {other}"),
        }
    }
    assert_eq!(samples.len(), records.len());
    for ((log_time, s), r) in samples.iter().zip(&records) {
        assert_eq!(*log_time, r.t_ns);
        assert_eq!(s["cycle"].as_u64(), Some(r.cycle));
        assert_eq!(s["mode"].as_str(), Some(r.mode.name()));
        assert_eq!(s["timestamp"]["sec"].as_u64(), Some(r.t_ns / 1_000_000_000));
        assert_eq!(
            s["timestamp"]["nsec"].as_u64(),
            Some(r.t_ns % 1_000_000_000)
        );
        assert!(same(&s["hip_cmd_rad"], r.cmd_rad.hip) && same(&s["knee_cmd_rad"], r.cmd_rad.knee));
        assert!(same(&s["hip_cpg_rad"], r.cpg_rad.hip));
        assert!(same(&s["x_body_m"], r.x_body_m) && same(&s["ir_m"], r.ir_m));
        assert_eq!(s["ir_counts"].as_u64(), Some(u64::from(r.ir_counts)));
        assert_eq!(s["fsr1_counts"].as_u64(), Some(u64::from(r.fsr_counts[1])));
        assert_eq!(s["stance"].as_bool(), Some(r.stance));
        // Every declared field admits its logged value.
        for f in &SAMPLE_FIELDS {
            assert!(f.ty.admits(&s[f.name]), "{} = {}", f.name, s[f.name]);
        }
    }
    assert!(samples.iter().any(|(_, s)| s["mode"] == "walk"));
    assert_eq!(
        events,
        [
            "approach: from the safe pose to the gait's first pose",
            "walk: the CPGs drive the leg",
            "safe: the walk is over",
            "done: the walk is over, the leg is at the safe pose",
        ]
    );
    let start = file.metadata(RUN_METADATA).expect("start metadata");
    assert_eq!(start["device"], "mock");
    assert_eq!(start["plant"], "dynamic");
    assert_eq!(start["feedback"], "off");
    assert_eq!(
        GaitFile::from_json(&start["gait"]).unwrap().genome,
        Genome::EXAMPLE
    );
    let result = file.metadata(RESULT_METADATA).expect("result metadata");
    assert_eq!(result["outcome"], "completed");
    assert_eq!(result["samples"], records.len().to_string());
    assert_eq!(result["walk_cycles"], summary.walk_cycles.to_string());
    assert_eq!(result["dropped_samples"], "0");
}

/// What a tap was handed: (channel, log time, message).
type Tapped = Arc<Mutex<(Vec<(usize, u64, Value)>, bool)>>;

struct Collect(Tapped);

impl LogTap for Collect {
    fn wanted(&self, _index: usize) -> bool {
        true
    }
    fn publish(&self, index: usize, log_time_ns: u64, payload: &[u8]) {
        let value = serde_json::from_slice(payload).unwrap();
        self.0.lock().unwrap().0.push((index, log_time_ns, value));
    }
    fn close(self: Box<Self>) {
        self.0.lock().unwrap().1 = true;
    }
}

/// A log with a tap and no file: the tap gets every message of a two-leg run on its
/// channel's index (the sample, the events, a message per leg and cycle on the legs'
/// channels, each leg's conforming to `cpgwalk.BenchLeg`), then is closed.
#[test]
fn a_tap_sees_every_message_of_a_two_leg_run_on_its_channel() {
    let legs = vec!["front".to_string(), "rear".to_string()];
    let specs = channels(&legs);
    assert_eq!(specs[2].topic, leg_topic("front"));
    assert_eq!(specs[3].topic, "/bench/leg/rear");
    let tapped: Tapped = Arc::default();
    let tap = Box::new(Collect(Arc::clone(&tapped)));
    let mut log = BenchLog::create(None, Some(tap), BTreeMap::new(), 16, &legs).unwrap();
    assert!(!log.has_file());
    // Two walk records of a one-leg run, given a second leg: the first leg's part is the
    // record's own.
    let mut records = Vec::new();
    drive(
        &mut mock_bench(Protocol::Firmata, 6),
        &mut SimulatedTime::default(),
        &mut controller(config(0.5)),
        &mut None,
        &AtomicU32::new(0),
        &mut |r| {
            if r.mode == Phase::Walk && records.len() < 2 {
                records.push(*r);
            }
        },
    );
    let times: Vec<u64> = records.iter().map(|r| r.t_ns).collect();
    for mut record in records {
        record.cmd_rad.hip = 0.25;
        let mut second = record.legs().first;
        second.cmd_rad.hip = -0.5;
        second.stance = true;
        record.stance = false;
        record.second = Some(second);
        log.sample(&record);
    }
    log.message(20_000_000, bench_host::level::ERROR, "the end");
    let counts = log.finish(BTreeMap::new()).unwrap();
    assert_eq!((counts.samples, counts.events), (2, 1));

    let (messages, closed) = &*tapped.lock().unwrap();
    assert!(closed, "the tap was closed");
    let leg_schema: Value = serde_json::from_slice(&specs[2].schema).unwrap();
    let on = |index: usize| messages.iter().filter(move |m| m.0 == index);
    assert_eq!(on(0).count(), 2);
    assert_eq!(on(1).count(), 1);
    for (index, name, hip) in [(2, "front", 0.25), (3, "rear", -0.5)] {
        let leg: Vec<_> = on(index).collect();
        assert_eq!(leg.len(), 2, "{name}");
        assert_eq!(leg[1].1, times[1]);
        for (_, _, value) in &leg {
            conforms(&leg_schema, value).unwrap();
            assert_eq!(value["leg"], name);
            assert_eq!(value["hip_cmd_rad"].as_f64(), Some(hip));
            assert_eq!(value["stance"].as_bool(), Some(name == "rear"));
            for f in &LEG_FIELDS {
                assert!(f.ty.admits(&value[f.name]), "{}", f.name);
            }
        }
    }
    let (_, t, event) = on(1).next().unwrap();
    assert_eq!(
        (*t, event["level"].as_u64(), event["message"].as_str()),
        (20_000_000, Some(4), Some("the end"))
    );
}

/// The declared types: each admits its own kind of value only.
#[test]
fn field_types_admit_their_values() {
    use serde_json::json;
    assert!(FieldType::Integer.admits(&json!(3)) && !FieldType::Integer.admits(&json!(0.5)));
    assert!(FieldType::Number.admits(&json!(0.5)) && FieldType::Number.admits(&Value::Null));
    assert!(!FieldType::Number.admits(&json!(true)));
    assert!(FieldType::Boolean.admits(&json!(false)) && !FieldType::Boolean.admits(&json!(1)));
}

/// A logged run summarised (`LogSummary::read`) as its records say: one cycle a sample over
/// the run's time, the body estimate's first and last finite values, no warning in a clean
/// run; cut short, the log is summarised up to its last whole record.
#[test]
fn a_logged_run_summarises_as_the_loop_recorded_it() {
    use bench_host::log_summary::LogSummary;

    let path = temp_path("summary.mcap");
    let gait = GaitFile::new(Genome::EXAMPLE, Settings::default());
    let calibration = bench_io::Calibration::default();
    let info = RunInfo {
        device: "mock",
        protocol: Protocol::Firmata,
        rate_hz: 100.0,
        duration_s: 1.0,
        seed: 3,
        gait: &gait,
        calibration: &calibration,
        robot: &gait::Robot::ONE_LEG,
        mock: None,
    };
    let mut log =
        Some(BenchLog::create(Some(&path), None, run_metadata(&info), 4096, &[]).unwrap());
    let mut bench = mock_bench(Protocol::Firmata, 3);
    let mut ctrl = controller(config(1.0));
    let mut records: Vec<CycleRecord> = Vec::new();
    let stats = drive(
        &mut bench,
        &mut SimulatedTime::default(),
        &mut ctrl,
        &mut log,
        &AtomicU32::new(0),
        &mut |r| records.push(*r),
    );
    let t_end = ctrl.summary().cycles * ctrl.config().period_ns();
    let fault = ctrl.summary().fault;
    finish_log(
        log.take().unwrap(),
        t_end,
        None,
        outcome(fault.as_ref()),
        &ctrl,
        &stats,
        &[],
    )
    .unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let file = McapLog::open(&bytes, Ending::Complete).unwrap();
    let s = LogSummary::read(&file).unwrap();
    assert_eq!(s.cycles, records.len() as u64);
    assert_eq!(s.channels["/bench/sample"], records.len() as u64);
    assert_eq!(s.channels["/log"], 4, "approach, walk, safe, done");
    let span = (records.last().unwrap().t_ns - records[0].t_ns) as f64 * 1e-9;
    assert_eq!(s.duration_s, span);
    let xs: Vec<f64> = records
        .iter()
        .map(|r| r.x_body_m)
        .filter(|x| x.is_finite())
        .collect();
    assert_eq!(s.body_m, Some((xs[0], *xs.last().unwrap())));
    assert!(s.events.is_empty(), "{:?}", s.events);
    assert_eq!(s.damaged, None);

    let cut = &bytes[..bytes.len() / 2];
    let file = McapLog::open(cut, Ending::MayBeCut).unwrap();
    assert!(file.cut_at().is_some());
    let s = LogSummary::read(&file).unwrap();
    assert!(
        s.cycles > 0 && s.cycles < records.len() as u64,
        "{}",
        s.cycles
    );
}
