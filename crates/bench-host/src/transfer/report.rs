//! `report.json`: every gait's predicted and measured distance, every round's fit with its
//! intervals, and the trials used.

use serde::{Deserialize, Serialize};

use super::{Transfer, TransferConfig};
use crate::trials::{BenchTrials, MockTrial, TrialRecord, mean_sd};

/// One trial of a transfer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialReport {
    /// Its index in the session (`trials/NNNN.mcap`).
    pub index: u64,
    /// `probe` or `validation`.
    pub purpose: String,
    /// The round whose gait it ran (0: a probe).
    pub round: u64,
    /// How far the bench measured it walk (m; `None`: the trial failed).
    pub measured_m: Option<f64>,
    /// How long it walked (s): the trial's duration, or to the IR window's edge.
    pub walked_s: f64,
}

/// One gait of a transfer: a probe or a candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaitReport {
    /// Where it came from (`start seed 1`, `round 2 seed 2001`).
    pub source: String,
    /// The round it was evolved in (0: on the start bench).
    pub round: u64,
    /// Its CPG genes.
    pub genes: Vec<f64>,
    /// Its trials.
    pub trials: Vec<u64>,
    /// The mean measured distance (m), a failed trial counting 0 (`None`: not trialled).
    pub measured_mean_m: Option<f64>,
    /// Its sample sd (m).
    pub measured_sd_m: Option<f64>,
    /// What it was evolved to walk (m): a probe the model's rollout on the start bench over
    /// its trials' walks (what `cpgwalk simulate` predicts), a candidate a mock trial on its
    /// round's identified bench (what its evolution optimised); `None` where it does not
    /// simulate.
    pub predicted_m: Option<f64>,
    /// A mock trial of it on the bench it was evolved on (m): for a probe, how much of the
    /// gap the trial's footing (approach, limits, window) explains.
    pub predicted_trial_m: Option<f64>,
    /// A mock trial of it on the last identified bench (m).
    pub predicted_final_m: Option<f64>,
    /// `measured_mean_m / predicted_m`: how much of its promise it kept.
    pub kept: Option<f64>,
}

/// One round: a fit and the gaits evolved on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoundReport {
    /// 1, 2, …
    pub round: u64,
    /// The trials whose logs the fit used.
    pub fitted_trials: Vec<u64>,
    /// The identified bench (a bench file).
    pub bench: String,
    /// The randomisation the candidates evolved over.
    pub ranges: dynamics::BenchRanges,
    /// The identification's report: every parameter with its interval.
    pub fit: identify::Report,
    /// The round's validation trials' mean relative prediction error,
    /// `|predicted − measured| / measured`, on trials the fit had not seen.
    pub heldout_error: Option<f64>,
    /// The best kept fraction of its validated gaits.
    pub best_kept: Option<f64>,
    /// Whether its best validated gait walked at least as far as every probe.
    pub beats_probes: bool,
}

/// A transfer's report (`report.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransferReport {
    /// The run's settings.
    pub config: TransferConfig,
    /// The bench the probes were evolved on (a bench file).
    pub start_bench: String,
    /// The last identified bench (a bench file): `best.json`'s.
    pub final_bench: String,
    /// Each trial's walk (s), before any edge stop.
    pub trial_duration_s: f64,
    /// Trials run.
    pub trials_used: u64,
    /// Every trial.
    pub trials: Vec<TrialReport>,
    /// Every gait, in the order evolved.
    pub gaits: Vec<GaitReport>,
    /// Every round.
    pub rounds: Vec<RoundReport>,
    /// The gait that walked furthest (`best.json`).
    pub best: Option<GaitReport>,
    /// The probe that walked furthest: the gait evolved on the start bench, before the
    /// transfer.
    pub best_probe: Option<GaitReport>,
}

/// The report of `t` on its session.
pub(super) fn build(t: &Transfer, trials: &BenchTrials) -> TransferReport {
    let records = trials.trials();
    let duration = trials.setup().trial_duration_s;
    let final_bench = t.final_bench();
    let walk_s = |r: &TrialRecord| r.edge_stop_s.unwrap_or(duration).min(duration);
    let bench_of_round = |round: u64| match round {
        0 => t.start,
        n => t.rounds.get(n as usize - 1).map_or(t.start, |r| r.bench),
    };
    let mock = MockTrial::new(trials.setup()).ok();
    let mock_distance = |genes: &[f64], bench| {
        mock.as_ref()
            .and_then(|m| m.costs(genes, bench))
            .map(|c| c.distance)
    };
    let trial_reports: Vec<TrialReport> = records
        .iter()
        .map(|r| TrialReport {
            index: r.index,
            purpose: r.purpose.name().into(),
            round: r.generation,
            measured_m: r.costs.map(|c| c.distance),
            walked_s: walk_s(r),
        })
        .collect();
    let gaits: Vec<GaitReport> = t
        .gaits
        .iter()
        .map(|g| {
            let mine: Vec<&TrialRecord> = records.iter().filter(|r| r.genes == g.genes).collect();
            let measured: Vec<f64> = mine
                .iter()
                .map(|r| r.costs.map_or(0.0, |c| c.distance))
                .collect();
            let (mean, sd) = mean_sd(&measured);
            let own = bench_of_round(g.round);
            let predicted_trial = mock_distance(&g.genes, own);
            let predicted = if g.round == 0 {
                let walks: Vec<f64> = mine
                    .iter()
                    .map(|r| t.predict(trials, &g.genes, own, walk_s(r)))
                    .collect();
                if walks.is_empty() {
                    t.predict(trials, &g.genes, own, duration)
                } else {
                    mean_sd(&walks).0
                }
            } else {
                predicted_trial.unwrap_or(f64::NAN)
            };
            GaitReport {
                source: g.source.clone(),
                round: g.round,
                genes: g.genes.clone(),
                trials: mine.iter().map(|r| r.index).collect(),
                measured_mean_m: finite(mean),
                measured_sd_m: finite(sd),
                predicted_m: finite(predicted),
                predicted_trial_m: predicted_trial,
                predicted_final_m: mock_distance(&g.genes, final_bench),
                kept: finite(mean / predicted),
            }
        })
        .collect();
    let trialled = |g: &&GaitReport| !g.trials.is_empty() && g.measured_mean_m.is_some();
    let walked = |g: &GaitReport| g.measured_mean_m.unwrap_or(f64::NEG_INFINITY);
    let furthest = |a: &&GaitReport, b: &&GaitReport| walked(a).total_cmp(&walked(b));
    let best_probe = gaits
        .iter()
        .filter(|g| g.round == 0)
        .filter(trialled)
        .max_by(furthest)
        .cloned();
    let rounds = t
        .rounds
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let round = i as u64 + 1;
            let mine: Vec<&GaitReport> = gaits
                .iter()
                .filter(|g| g.round == round)
                .filter(trialled)
                .collect();
            let errors: Vec<f64> = mine
                .iter()
                .flat_map(|g| {
                    g.trials.iter().filter_map(|&i| {
                        let m = records[i as usize].costs?.distance;
                        let p = g.predicted_m?;
                        (m.abs() > 1e-6).then(|| (p - m).abs() / m.abs())
                    })
                })
                .collect();
            let best = mine.iter().copied().max_by(|a, b| furthest(a, b));
            RoundReport {
                round,
                fitted_trials: r.fitted_trials.clone(),
                bench: r.bench.to_toml(),
                ranges: r.ranges,
                fit: r.fit.clone(),
                heldout_error: (!errors.is_empty())
                    .then(|| errors.iter().sum::<f64>() / errors.len() as f64),
                best_kept: mine.iter().filter_map(|g| g.kept).max_by(f64::total_cmp),
                beats_probes: best
                    .is_some_and(|b| best_probe.as_ref().is_none_or(|p| walked(b) >= walked(p))),
            }
        })
        .collect();
    let best = gaits.iter().filter(trialled).max_by(furthest).cloned();
    TransferReport {
        config: t.config.clone(),
        start_bench: t.start.to_toml(),
        final_bench: final_bench.to_toml(),
        trial_duration_s: duration,
        trials_used: records.len() as u64,
        trials: trial_reports,
        gaits,
        rounds,
        best,
        best_probe,
    }
}

/// `x` where it is finite.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}
