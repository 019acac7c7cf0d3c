//! Reading a bench log (`cpgwalk run --log`): its metadata (protocol, rate, calibration) and
//! every control cycle's commanded and measured channels, checked.

use std::collections::BTreeMap;
use std::io::Read as _;
use std::ops::Range;
use std::path::{Path, PathBuf};

use bench_io::controller::ControllerConfig;
use bench_io::{Calibration, JointAngles, Protocol};
use serde_json::Value;

use crate::{ANGLE_FLOOR_RAD, IdentifyError, MAX_CYCLES, MAX_GAP_S, MAX_LOG_BYTES, X_FLOOR_M};

/// One logged control cycle.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cycle {
    pub(crate) t_ns: u64,
    pub(crate) cmd: JointAngles,
    /// NaN where not measured.
    pub(crate) measured: JointAngles,
    /// The controller's body estimate (NaN before the first IR reading).
    pub(crate) x_body: f64,
    /// Whether the cycle had an IR reading (the controller fed its median then).
    pub(crate) ir: bool,
    /// Whether that reading is a new one: its ADC counts differ from the cycle before's. The
    /// Sharp measures every 38 ms and holds its output in between; the replay samples the
    /// predicted body at these cycles and holds it, as the sensor did.
    pub(crate) ir_new: bool,
    pub(crate) walk: bool,
}

/// A bench log, read and checked.
#[derive(Debug)]
pub struct Log {
    pub(crate) path: PathBuf,
    pub(crate) cal: Calibration,
    pub(crate) protocol: Protocol,
    pub(crate) plant: String,
    pub(crate) median_window: usize,
    pub(crate) cycles: Vec<Cycle>,
    /// Where the replay puts the carriage: the first IR estimate (0 without one).
    pub(crate) x0: f64,
    /// The logged channels' squared deviations from their means, floored (the normalisers).
    pub(crate) ss: Channels,
    /// The cycles the distance walked is measured between: the controller's settle time (0.3
    /// s) before the walk's first cycle, where the leg holds the gait's first pose, and the
    /// log's last as long, where it holds the safe pose (`None` without a walk).
    pub(crate) ends: Option<[Range<usize>; 2]>,
    pub(crate) notes: Vec<String>,
}

/// A number per channel.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Channels {
    pub(crate) x: f64,
    pub(crate) hip: f64,
    pub(crate) knee: f64,
}

fn number(v: &Value, key: &str) -> f64 {
    v.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

/// Squared deviations from the mean of the finite values, floored at `n · floor²`; and `n`.
fn spread(values: impl Iterator<Item = f64>, floor: f64) -> (f64, usize) {
    let v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (0.0, 0);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let ss: f64 = v.iter().map(|x| (x - mean) * (x - mean)).sum();
    (ss.max(n * floor * floor), v.len())
}

/// Reads a file of at most `max` bytes.
fn read_capped(path: &Path, max: u64) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(max + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("the file is larger than {max} bytes, far more than any valid one"),
        ));
    }
    Ok(bytes)
}

impl Log {
    /// Reads and checks the bench log at `path`, counting its cycles off `budget` (the cycles
    /// left of [`MAX_CYCLES`] over all logs).
    ///
    /// # Errors
    /// [`IdentifyError::ReadLog`] when the file cannot be read, [`IdentifyError::BadLog`]
    /// naming the file and what is wrong with it when it is not a one-leg bench log, its
    /// metadata is incomplete, a cycle lacks its commands, time runs backwards or stops
    /// for more than [`MAX_GAP_S`], or `budget` runs out.
    pub fn read(path: &Path, budget: &mut usize) -> Result<Log, IdentifyError> {
        let bytes = read_capped(path, MAX_LOG_BYTES).map_err(|source| IdentifyError::ReadLog {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, &bytes, budget)
    }

    /// [`read`](Self::read) for a log's bytes; `path` names it in errors and reports.
    ///
    /// # Errors
    /// As [`read`](Self::read).
    pub fn parse(path: &Path, bytes: &[u8], budget: &mut usize) -> Result<Log, IdentifyError> {
        let what = |message: String| IdentifyError::BadLog {
            path: path.to_path_buf(),
            message,
        };
        // A bench log may end mid-record (a crashed run): read up to its last whole record.
        let mcap = mcap_read::McapLog::open(bytes, mcap_read::Ending::MayBeCut)
            .map_err(|e| what(e.to_string()))?;
        let mut notes = Vec::new();
        if let Some(at) = mcap.cut_at().filter(|&at| at < bytes.len() as u64) {
            notes.push(format!(
                "the file ends mid-record at byte {at} of {} (a run that stopped uncleanly?); \
             it is read up to there",
                bytes.len()
            ));
        }
        let start = mcap.metadata("cpgwalk.bench").cloned();
        let result = mcap.metadata("cpgwalk.bench_result").cloned();
        let start: BTreeMap<String, String> = start.ok_or_else(|| {
            what(
                "not a bench log: it has no cpgwalk.bench metadata (identify reads the logs of \
             `cpgwalk run --log`)"
                    .into(),
            )
        })?;
        let field = |key: &str| {
            start.get(key).ok_or_else(|| {
                what(format!(
                    "the bench log's metadata has no {key:?}: a log of another version?"
                ))
            })
        };
        if let Some(legs) = start.get("legs").filter(|l| l.contains(',')) {
            return Err(what(format!(
                "a log of a two-leg robot (legs {legs}): identify fits the kinetic model, which has \
             one leg so far; give it one-leg bench logs"
            )));
        }
        let protocol = Protocol::from_name(field("protocol")?)
            .ok_or_else(|| what(format!("unknown protocol {:?}", start["protocol"])))?;
        let rate_hz: f64 = field("rate_hz")?
            .parse()
            .map_err(|_| what(format!("rate_hz = {:?} is not a number", start["rate_hz"])))?;
        let config = ControllerConfig::new(rate_hz, 1.0 / rate_hz, 1.0)
            .map_err(|e| what(format!("rate_hz: {e}")))?;
        let cal = Calibration::from_toml_str_for(field("calibration")?, protocol)
            .map_err(|e| what(format!("its calibration: {e}")))?;
        let plant = start
            .get("plant")
            .cloned()
            .unwrap_or_else(|| "device".into());
        if let Some(dropped) = result
            .as_ref()
            .and_then(|r| r.get("dropped_samples"))
            .and_then(|d| d.parse::<u64>().ok())
            .filter(|&d| d > 0)
        {
            notes.push(format!(
                "{dropped} cycles were dropped from the log; their commands are held over the gaps"
            ));
        }

        let mut cycles = Vec::new();
        let mut last_counts = None;
        for message in mcap.messages() {
            let message = match message {
                Ok(m) => m,
                Err(e) if cycles.is_empty() => {
                    return Err(what(format!("cannot read its messages ({e})")));
                }
                Err(e) => {
                    notes.push(format!(
                        "the file is damaged after {} cycles ({e}); the rest is left out",
                        cycles.len()
                    ));
                    break;
                }
            };
            if message.channel.topic != "/bench/sample" {
                continue;
            }
            let k = cycles.len();
            if *budget == 0 {
                return Err(what(format!(
                    "more than {MAX_CYCLES} cycles over all logs: fit a shorter stretch"
                )));
            }
            *budget -= 1;
            let v: Value = serde_json::from_slice(&message.data)
                .map_err(|e| what(format!("cycle {k} is not a JSON sample ({e})")))?;
            let cmd = JointAngles::new(number(&v, "hip_cmd_rad"), number(&v, "knee_cmd_rad"));
            if !(cmd.hip.is_finite() && cmd.knee.is_finite()) {
                return Err(what(format!(
                    "cycle {k} has no finite commanded angles (hip_cmd_rad, knee_cmd_rad)"
                )));
            }
            let t_ns = message.log_time;
            if let Some(prev) = cycles.last().map(|c: &Cycle| c.t_ns) {
                if t_ns < prev {
                    return Err(what(format!("cycle {k} is earlier than the one before")));
                }
                if (t_ns - prev) as f64 * 1e-9 > MAX_GAP_S {
                    return Err(what(format!(
                        "{:.3} s pass between cycles {} and {k}: more than {MAX_GAP_S} s, which no \
                     bench run logs",
                        (t_ns - prev) as f64 * 1e-9,
                        k - 1
                    )));
                }
            }
            let ir = number(&v, "ir_m").is_finite();
            let counts = v.get("ir_counts").and_then(Value::as_u64);
            let ir_new = counts.is_none() || counts != last_counts;
            last_counts = counts;
            cycles.push(Cycle {
                t_ns,
                cmd,
                measured: JointAngles::new(number(&v, "hip_rad"), number(&v, "knee_rad")),
                x_body: number(&v, "x_body_m"),
                ir,
                ir_new,
                walk: v.get("mode").and_then(Value::as_str) == Some("walk"),
            });
        }
        if cycles.is_empty() {
            return Err(what(
                "the log has no /bench/sample messages: the run stopped before its first cycle"
                    .into(),
            ));
        }
        let x0 = cycles
            .iter()
            .map(|c| c.x_body)
            .find(|x| x.is_finite())
            .unwrap_or(0.0);
        let (x, nx) = spread(cycles.iter().map(|c| c.x_body), X_FLOOR_M);
        let (hip, nh) = spread(cycles.iter().map(|c| c.measured.hip), ANGLE_FLOOR_RAD);
        let (knee, nk) = spread(cycles.iter().map(|c| c.measured.knee), ANGLE_FLOOR_RAD);
        if nx == 0 {
            notes.push("no IR estimate in the whole log: the body position is not compared".into());
        }
        if nh + nk == 0 {
            notes.push("no measured joint angles (hobby servos): only the body is compared".into());
        }
        let settle = usize::try_from(config.settle_cycles).unwrap_or(usize::MAX);
        let ends = cycles.iter().position(|c| c.walk).and_then(|w| {
            let n = cycles.len();
            let ends = [
                w.saturating_sub(settle)..w,
                n.saturating_sub(settle).max(w + 1)..n,
            ];
            let measured = |r: &Range<usize>| {
                cycles
                    .get(r.clone())
                    .is_some_and(|c| c.iter().any(|c| c.x_body.is_finite()))
            };
            ends.iter().all(measured).then_some(ends)
        });
        if ends.is_none() {
            notes.push(
            "no walk, or no IR estimate before or after it: the distance walked is not compared"
                .into(),
        );
        }
        Ok(Log {
            path: path.to_path_buf(),
            cal,
            protocol,
            plant,
            median_window: config.median_window,
            cycles,
            x0,
            ss: Channels { x, hip, knee },
            ends,
            notes,
        })
    }

    /// The time from the first logged cycle to the last (s).
    pub fn span_s(&self) -> f64 {
        match (self.cycles.first(), self.cycles.last()) {
            (Some(a), Some(b)) => (b.t_ns - a.t_ns) as f64 * 1e-9,
            _ => 0.0,
        }
    }

    /// The logged distance walked: the mean body estimate over the end's cycles minus that
    /// over the start's.
    pub fn logged_distance(&self) -> Option<f64> {
        let [a, b] = self.ends.as_ref()?;
        let mean = |r: &Range<usize>| {
            let x: Vec<f64> = self.cycles[r.clone()]
                .iter()
                .map(|c| c.x_body)
                .filter(|x| x.is_finite())
                .collect();
            x.iter().sum::<f64>() / x.len() as f64
        };
        Some(mean(b) - mean(a))
    }

    /// The file it was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The bench's protocol.
    pub fn protocol(&self) -> Protocol {
        self.protocol
    }

    /// The number of logged cycles.
    pub fn cycles(&self) -> usize {
        self.cycles.len()
    }

    /// What was noticed while reading it (a cut file, dropped cycles, a missing channel).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }
}
