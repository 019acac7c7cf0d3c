//! A bench log read back as a summary (what `cpgwalk inspect LOG.mcap` prints): the
//! channels and their message counts, the cycles and the time they span, the distance the IR
//! body estimate moved, and the warnings and errors of `/log`. A log cut short by a crash is
//! summarised up to its last whole record, and a record the reader refuses ends the summary
//! there instead of failing it.

use std::collections::BTreeMap;

use mcap_read::McapLog;
use serde_json::Value;

use crate::schema::{LOG_TOPIC, SAMPLE_TOPIC, level};

/// One warning or error of `/log`.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggedEvent {
    /// Its log time (s).
    pub time_s: f64,
    /// An error (level [`level::ERROR`] or above), else a warning.
    pub error: bool,
    /// What it says.
    pub text: String,
}

/// What a bench log holds, counted from its messages.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LogSummary {
    /// Every topic and its number of messages.
    pub channels: BTreeMap<String, u64>,
    /// The `/bench/sample` messages: one a cycle.
    pub cycles: u64,
    /// From the first cycle's log time to the last's (s); 0 without cycles.
    pub duration_s: f64,
    /// The IR body estimate (m) at its first and last finite value, if any.
    pub body_m: Option<(f64, f64)>,
    /// The warnings and errors, in order.
    pub events: Vec<LoggedEvent>,
    /// The reader's refusal of a record, where the messages stop.
    pub damaged: Option<String>,
}

/// A `/log` message that is not JSON (a log this crate did not write).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the /log message at {log_time_ns} ns is not JSON")]
pub struct NotJson {
    /// The message's log time.
    pub log_time_ns: u64,
}

impl LogSummary {
    /// Reads every message of `log`.
    ///
    /// # Errors
    /// [`NotJson`]: a `/log` message that is not JSON.
    pub fn read(log: &McapLog<'_>) -> Result<Self, NotJson> {
        let mut summary = Self::default();
        let (mut first_ns, mut last_ns) = (None, 0u64);
        let (mut x_first, mut x_last) = (None, None);
        for message in log.messages() {
            let message = match message {
                Ok(m) => m,
                Err(e) => {
                    summary.damaged = Some(e.to_string());
                    break;
                }
            };
            *summary
                .channels
                .entry(message.channel.topic.clone())
                .or_default() += 1;
            let value = || serde_json::from_slice::<Value>(&message.data).ok();
            match message.channel.topic.as_str() {
                SAMPLE_TOPIC => {
                    summary.cycles += 1;
                    first_ns.get_or_insert(message.log_time);
                    last_ns = message.log_time;
                    if let Some(x) = value()
                        .and_then(|v| v.get("x_body_m").and_then(Value::as_f64))
                        .filter(|x| x.is_finite())
                    {
                        x_first.get_or_insert(x);
                        x_last = Some(x);
                    }
                }
                LOG_TOPIC => {
                    let v = value().ok_or(NotJson {
                        log_time_ns: message.log_time,
                    })?;
                    let at = v.get("level").and_then(Value::as_u64).unwrap_or(0);
                    if at >= u64::from(level::WARNING) {
                        summary.events.push(LoggedEvent {
                            time_s: message.log_time as f64 * 1e-9,
                            error: at >= u64::from(level::ERROR),
                            text: v
                                .get("message")
                                .and_then(Value::as_str)
                                .unwrap_or("")
                                .to_owned(),
                        });
                    }
                }
                _ => {}
            }
        }
        summary.duration_s = first_ns.map_or(0.0, |t0| (last_ns - t0) as f64 * 1e-9);
        summary.body_m = x_first.zip(x_last);
        Ok(summary)
    }
}
