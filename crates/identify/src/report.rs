//! The report of an identification: the fitted parameters, and every log's residuals before
//! (the start bench) and after (the fitted one); as JSON (`BENCH.report.json`) and as the
//! terminal's table ([`Report`]'s `Display`).

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::log::Log;
use crate::replay::Fit;

/// One log's residuals on one bench (RMS; `None` where the channel has no data).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Residuals {
    /// The body position's RMS residual (m), its per-log offset removed.
    pub x_body_rms_m: Option<f64>,
    /// The body position's mean residual (m): the first IR reading's error.
    pub x_body_offset_m: Option<f64>,
    /// The hip angle's RMS residual (rad).
    pub hip_rms_rad: Option<f64>,
    /// The knee angle's RMS residual (rad).
    pub knee_rms_rad: Option<f64>,
    /// The distance walked the replay predicts (m).
    pub predicted_distance_m: Option<f64>,
    /// Predicted minus logged distance walked (m).
    pub distance_error_m: Option<f64>,
}

/// One log's report: what it is and its residuals before and after.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogReport {
    /// The log file.
    pub log: String,
    /// Its bench's protocol.
    pub protocol: String,
    /// The plant it was logged on (`device`, or the mock's).
    pub plant: String,
    /// Its logged cycles.
    pub cycles: usize,
    /// Its span (s).
    pub duration_s: f64,
    /// The distance walked it logged (m).
    pub logged_distance_m: Option<f64>,
    /// Its residuals on the start bench.
    pub start: Residuals,
    /// Its residuals on the fitted bench.
    pub fitted: Residuals,
    /// What was noticed reading it.
    pub notes: Vec<String>,
}

/// One fitted parameter: its start and fitted values and its search box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamReport {
    /// Its name in the bench file.
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// Its value on the start bench.
    pub start: f64,
    /// Its fitted value.
    pub fitted: f64,
    /// Its search box's lower end.
    pub min: f64,
    /// Its search box's upper end.
    pub max: f64,
    /// Fitted within 1 % (in log terms) of an end of its box: widen it (`[randomize]`) or
    /// distrust it.
    pub at_bound: bool,
    /// A one-standard-deviation interval from the cost's curvature at the fit (`None` where
    /// the curvature is not positive); see `identify`'s `CURVATURE_STEP`.
    #[serde(default)]
    pub interval: Option<[f64; 2]>,
    /// Whether the logs identify it: `false` where the cost is flat about the fit (it
    /// changes by at most `FLAT_COST` of itself 5 % either way).
    #[serde(default = "yes")]
    pub identifiable: bool,
}

fn yes() -> bool {
    true
}

/// The cost's weights and normaliser floors ([`W_BODY`](crate::W_BODY), ...).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    /// The body position's weight.
    pub x_body: f64,
    /// The hip angle's weight.
    pub hip: f64,
    /// The knee angle's weight.
    pub knee: f64,
    /// The body channel's normaliser floor (m).
    pub x_floor_m: f64,
    /// The angle channels' normaliser floor (rad).
    pub angle_floor_rad: f64,
}

/// The report of an identification (the CLI's `BENCH.report.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The fitted bench file written (`None` where none was).
    pub bench: Option<String>,
    /// The start bench file (`None`: the logs' protocol's mock plant).
    pub start_bench: Option<String>,
    /// The seed.
    pub seed: u64,
    /// The threads the evaluations ran on.
    pub threads: usize,
    /// The evaluations made.
    pub evaluations: u64,
    /// The fit's wall time (s).
    pub wall_time_s: f64,
    /// The cost's weights and floors.
    pub weights: Weights,
    /// The start bench's cost.
    pub cost_start: f64,
    /// The fitted bench's cost.
    pub cost_fitted: f64,
    /// Pooled RMS over the fitted logs, per channel.
    pub pooled_start: Residuals,
    /// pooled fitted.
    pub pooled_fitted: Residuals,
    /// The fitted parameters.
    pub params: Vec<ParamReport>,
    /// The fitted logs.
    pub logs: Vec<LogReport>,
    /// The held-out logs.
    pub holdout: Vec<LogReport>,
}

fn rms(sse: f64, n: usize) -> Option<f64> {
    (n > 0).then(|| (sse / n as f64).sqrt())
}

pub(crate) fn residuals(log: Option<&Log>, fit: &Fit) -> Residuals {
    let logged = log.and_then(Log::logged_distance);
    Residuals {
        x_body_rms_m: rms(fit.sse_x, fit.nx),
        x_body_offset_m: (fit.nx > 0).then_some(fit.offset_x),
        hip_rms_rad: rms(fit.sse_hip, fit.nh),
        knee_rms_rad: rms(fit.sse_knee, fit.nk),
        predicted_distance_m: fit.distance,
        distance_error_m: fit.distance.zip(logged).map(|(p, l)| p - l),
    }
}

pub(crate) fn pooled(fits: &[Fit]) -> Residuals {
    let mut all = Fit::default();
    for f in fits {
        all.nx += f.nx;
        all.sse_x += f.sse_x;
        all.nh += f.nh;
        all.sse_hip += f.sse_hip;
        all.nk += f.nk;
        all.sse_knee += f.sse_knee;
    }
    Residuals {
        x_body_offset_m: None,
        ..residuals(None, &all)
    }
}

pub(crate) fn log_report(log: &Log, start: &Fit, fitted: &Fit) -> LogReport {
    LogReport {
        log: log.path.display().to_string(),
        protocol: log.protocol.name().into(),
        plant: log.plant.clone(),
        cycles: log.cycles.len(),
        duration_s: log.span_s(),
        logged_distance_m: log.logged_distance(),
        start: residuals(Some(log), start),
        fitted: residuals(Some(log), fitted),
        notes: log.notes.clone(),
    }
}

fn fmt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".into(), |x| format!("{x:.5}"))
}

fn print_log(out: &mut fmt::Formatter<'_>, r: &LogReport) -> fmt::Result {
    writeln!(
        out,
        "  {} ({} cycles, {:.2} s, {} on the {} plant)",
        r.log, r.cycles, r.duration_s, r.protocol, r.plant
    )?;
    writeln!(out, "    {:<24} {:>12} {:>12}", "", "start", "fitted")?;
    for (label, a, b) in [
        (
            "body x rms (m)",
            r.start.x_body_rms_m,
            r.fitted.x_body_rms_m,
        ),
        ("hip rms (rad)", r.start.hip_rms_rad, r.fitted.hip_rms_rad),
        (
            "knee rms (rad)",
            r.start.knee_rms_rad,
            r.fitted.knee_rms_rad,
        ),
        (
            "distance predicted (m)",
            r.start.predicted_distance_m,
            r.fitted.predicted_distance_m,
        ),
        (
            "distance error (m)",
            r.start.distance_error_m,
            r.fitted.distance_error_m,
        ),
    ] {
        writeln!(out, "    {label:<24} {:>12} {:>12}", fmt(a), fmt(b))?;
    }
    writeln!(
        out,
        "    logged distance walked: {} m",
        fmt(r.logged_distance_m)
    )?;
    for note in &r.notes {
        writeln!(out, "    note: {note}")?;
    }
    Ok(())
}

/// The report as the terminal shows it.
impl fmt::Display for Report {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        let report = self;
        writeln!(
            out,
            "identify: {} evaluations in {:.1} s on {} thread{}: cost {:.5} (start) -> {:.5} \
         (fitted)",
            report.evaluations,
            report.wall_time_s,
            report.threads,
            if report.threads == 1 { "" } else { "s" },
            report.cost_start,
            report.cost_fitted
        )?;
        writeln!(
            out,
            "{:<22} {:>12} {:>12}   search box",
            "parameter", "start", "fitted"
        )?;
        for p in &report.params {
            writeln!(
                out,
                "{:<22} {:>12.6} {:>12.6}   [{:.6}, {:.6}] {}{}",
                p.name,
                p.start,
                p.fitted,
                p.min,
                p.max,
                p.unit,
                if p.at_bound { "  (at its bound)" } else { "" }
            )?;
        }
        for p in report.params.iter().filter(|p| !p.identifiable) {
            writeln!(
                out,
                "note: the cost is flat in {} about its fit (5 % either way changes it by at \
                 most 0.1 %): these logs do not identify it",
                p.name
            )?;
        }
        writeln!(out, "fitted logs:")?;
        for r in &report.logs {
            print_log(out, r)?;
        }
        if !report.holdout.is_empty() {
            writeln!(out, "held-out logs:")?;
            for r in &report.holdout {
                print_log(out, r)?;
            }
        }
        Ok(())
    }
}
