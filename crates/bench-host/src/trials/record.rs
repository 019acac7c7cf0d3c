//! What a session keeps of its trials: one [`TrialRecord`] per trial, the gaits they ran
//! (every trial of the same genes one gait), the incumbent, and the files `trials.csv` and
//! `gaits.csv`.

use std::fmt::Write as _;

use gait::{Costs, Objective};
use serde::{Deserialize, Serialize};

/// What a trial is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Purpose {
    /// A starting gait (`evolve --init`).
    Init,
    /// A gait an optimiser asked for.
    Candidate,
    /// A gait tried again (the incumbent, whose costs are noisy).
    Reevaluation,
    /// A gait run to learn the bench from its log (`transfer`).
    Probe,
    /// A gait evolved on an identified bench, run to see whether it keeps its promise
    /// (`transfer`).
    Validation,
}

impl Purpose {
    /// The name `trials.csv` and the logs give it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Init => "init",
            Self::Candidate => "candidate",
            Self::Reevaluation => "reevaluation",
            Self::Probe => "probe",
            Self::Validation => "validation",
        }
    }

    /// The purpose of `name` ([`Purpose::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        [
            Self::Init,
            Self::Candidate,
            Self::Reevaluation,
            Self::Probe,
            Self::Validation,
        ]
        .into_iter()
        .find(|p| p.name() == name)
    }
}

/// One trial, as the checkpoint and `trials.csv` keep it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialRecord {
    /// Its index in the session (0, 1, …): its log is `trials/NNNN.mcap`.
    pub index: u64,
    /// What it was for.
    pub purpose: Purpose,
    /// The optimiser's generation it belongs to (the driver's count).
    pub generation: u64,
    /// The CPG genes it ran.
    pub genes: Vec<f64>,
    /// The bench costs (`None`: the trial failed).
    pub costs: Option<Costs>,
    /// The model's distance for the same gait and duration (m), where it could be simulated.
    pub sim_distance_m: Option<f64>,
    /// Where the walk began (m, IR).
    pub x_start_m: Option<f64>,
    /// Where it ended (m, IR).
    pub x_end_m: Option<f64>,
    /// When the walk was stopped at the IR window's edge (s into the walk), if it was.
    pub edge_stop_s: Option<f64>,
    /// What stopped it early, in words.
    pub fault: Option<String>,
    /// Its wall-clock time, health check and walk (s).
    pub wall_s: f64,
}

impl TrialRecord {
    /// Its cost of `objective` (`None` for a failed trial).
    pub fn cost(&self, objective: Objective) -> Option<f64> {
        self.costs.map(|c| objective_cost(objective, &c))
    }

    /// Its cost of `objective` as a ranking sees it: infeasible or failed is `+inf`.
    fn ranked_cost(&self, objective: Objective) -> f64 {
        match self.costs {
            Some(c) if c.feasible() => objective_cost(objective, &c),
            _ => f64::INFINITY,
        }
    }

    /// Its log's path relative to the session's folder.
    pub fn log_name(&self) -> String {
        trial_log_name(self.index)
    }
}

/// Trial `index`'s log, relative to the session's folder.
pub fn trial_log_name(index: u64) -> String {
    format!("trials/{index:04}.mcap")
}

/// `objective`'s cost of `c`.
pub fn objective_cost(objective: Objective, c: &Costs) -> f64 {
    match objective {
        Objective::J1 => c.j1,
        Objective::J2 => c.j2,
    }
}

/// One gait the session has trialled: the indices of its trials.
#[derive(Debug, Clone, PartialEq)]
pub struct Gait {
    /// Its CPG genes.
    pub genes: Vec<f64>,
    /// Its trials (indices into the session's records).
    pub trials: Vec<u64>,
}

/// The mean and the sample sd of `xs` (NaN for none; sd 0 for one).
pub fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// The trials grouped by gait: every trial of the same genes is one gait, in the order each
/// gait was first trialled.
#[derive(Debug, Clone, Default)]
pub struct Gaits {
    gaits: Vec<Gait>,
    by_genes: std::collections::HashMap<Vec<u64>, usize>,
}

impl Gaits {
    /// The gaits of `records`.
    pub fn of(records: &[TrialRecord]) -> Self {
        let mut gaits = Self::default();
        for r in records {
            gaits.add(&r.genes, r.index);
        }
        gaits
    }

    /// Books trial `index` of `genes`.
    pub fn add(&mut self, genes: &[f64], index: u64) {
        let key: Vec<u64> = genes.iter().map(|g| g.to_bits()).collect();
        match self.by_genes.get(&key) {
            Some(&i) => self.gaits[i].trials.push(index),
            None => {
                self.by_genes.insert(key, self.gaits.len());
                self.gaits.push(Gait {
                    genes: genes.to_vec(),
                    trials: vec![index],
                });
            }
        }
    }

    /// The gaits.
    pub fn all(&self) -> &[Gait] {
        &self.gaits
    }

    /// The incumbent: the lowest mean cost among the gaits whose every trial was feasible,
    /// more trials first on a tie. Where no gait has been feasible on the bench (a compliant
    /// servo's measured angles dip below a bound its references keep, so a gait from the
    /// kinematic model can violate on every trial), the lowest mean violation among the gaits
    /// none of whose trials failed: the constrained ranking an optimiser is told (feasible
    /// first, then by violation).
    pub fn incumbent(&self, records: &[TrialRecord], objective: Objective) -> Option<usize> {
        let by = |key: &dyn Fn(&TrialRecord) -> f64| {
            self.gaits
                .iter()
                .enumerate()
                .map(|(i, g)| {
                    let xs: Vec<f64> = g
                        .trials
                        .iter()
                        .map(|&t| key(&records[t as usize]))
                        .collect();
                    (i, mean_sd(&xs).0, g.trials.len())
                })
                .filter(|(_, m, _)| m.is_finite())
                .min_by(|a, b| a.1.total_cmp(&b.1).then(b.2.cmp(&a.2)))
                .map(|(i, _, _)| i)
        };
        by(&|r| r.ranked_cost(objective))
            .or_else(|| by(&|r| r.costs.map_or(f64::INFINITY, |c| c.violation)))
    }

    /// A gait's summary over its trials.
    pub fn summary(&self, i: usize, records: &[TrialRecord], objective: Objective) -> GaitSummary {
        let g = &self.gaits[i];
        let of = |t: &u64| &records[*t as usize];
        let costs: Vec<f64> = g
            .trials
            .iter()
            .map(|t| of(t).ranked_cost(objective))
            .collect();
        let distances: Vec<f64> = g
            .trials
            .iter()
            .filter_map(|t| of(t).costs.map(|c| c.distance))
            .collect();
        let (cost_mean, cost_sd) = mean_sd(&costs);
        let (distance_mean_m, distance_sd_m) = mean_sd(&distances);
        let measured: Vec<Costs> = g.trials.iter().filter_map(|t| of(t).costs).collect();
        GaitSummary {
            trials: g.trials.len(),
            failed: g.trials.len() - measured.len(),
            cost_mean,
            cost_sd,
            distance_mean_m,
            distance_sd_m,
            sim_distance_m: g.trials.first().and_then(|t| of(t).sim_distance_m),
            mean_costs: (!measured.is_empty()).then(|| {
                let n = measured.len() as f64;
                let mean = |f: fn(&Costs) -> f64| measured.iter().map(f).sum::<f64>() / n;
                Costs {
                    j1: mean(|c| c.j1),
                    j2: mean(|c| c.j2),
                    energy: mean(|c| c.energy),
                    violation: mean(|c| c.violation),
                    distance: mean(|c| c.distance),
                }
            }),
        }
    }
}

/// A gait over its trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitSummary {
    /// Trials run.
    pub trials: usize,
    /// Of them, failed.
    pub failed: usize,
    /// The mean cost (`+inf` when a trial failed or was infeasible).
    pub cost_mean: f64,
    /// Its sd.
    pub cost_sd: f64,
    /// The mean distance over the trials that were scored (m).
    pub distance_mean_m: f64,
    /// Its sd (m).
    pub distance_sd_m: f64,
    /// The model's distance (m).
    pub sim_distance_m: Option<f64>,
    /// The mean of each cost over the scored trials.
    pub mean_costs: Option<Costs>,
}

/// `trials.csv`'s header.
pub fn trials_header() -> String {
    let mut h = String::from("trial,purpose,generation");
    for n in gait::GENE_NAMES {
        h.push(',');
        h.push_str(n);
    }
    h.push_str(
        ",cost,j1,j2,energy,violation,distance_m,sim_distance_m,x_start_m,x_end_m,edge_stop,\
         edge_stop_s,failed,fault,wall_s,log",
    );
    h
}

fn fmt_f(x: Option<f64>) -> String {
    match x {
        Some(x) if x.is_finite() => format!("{x}"),
        _ => String::new(),
    }
}

fn csv_text(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// A trial's `trials.csv` row (with its newline).
pub fn trials_row(r: &TrialRecord, objective: Objective) -> String {
    let mut row = format!("{},{},{}", r.index, r.purpose.name(), r.generation);
    for g in &r.genes {
        let _ = write!(row, ",{g}");
    }
    let c = |f: fn(&Costs) -> f64| r.costs.as_ref().map(f);
    let _ = writeln!(
        row,
        ",{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3},{}",
        fmt_f(r.cost(objective)),
        fmt_f(c(|c| c.j1)),
        fmt_f(c(|c| c.j2)),
        fmt_f(c(|c| c.energy)),
        fmt_f(c(|c| c.violation)),
        fmt_f(c(|c| c.distance)),
        fmt_f(r.sim_distance_m),
        fmt_f(r.x_start_m),
        fmt_f(r.x_end_m),
        u8::from(r.edge_stop_s.is_some()),
        fmt_f(r.edge_stop_s),
        u8::from(r.costs.is_none()),
        csv_text(r.fault.as_deref().unwrap_or("")),
        r.wall_s,
        csv_text(&r.log_name()),
    );
    row
}

/// `gaits.csv`: every gait's trials, mean ± sd of cost and distance, and genes.
pub fn gaits_csv(gaits: &Gaits, records: &[TrialRecord], objective: Objective) -> String {
    let mut text = String::from(
        "gait,trials,cost_mean,cost_sd,distance_mean_m,distance_sd_m,sim_distance_m,failed",
    );
    for n in gait::GENE_NAMES {
        text.push(',');
        text.push_str(n);
    }
    text.push('\n');
    for (i, g) in gaits.all().iter().enumerate() {
        let s = gaits.summary(i, records, objective);
        let _ = write!(
            text,
            "{i},{},{},{},{},{},{},{}",
            s.trials,
            fmt_f(Some(s.cost_mean)),
            fmt_f(Some(s.cost_sd)),
            fmt_f(Some(s.distance_mean_m)),
            fmt_f(Some(s.distance_sd_m)),
            fmt_f(s.sim_distance_m),
            s.failed
        );
        for x in &g.genes {
            let _ = write!(text, ",{x}");
        }
        text.push('\n');
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(index: u64, genes: [f64; 2], j1: Option<f64>) -> TrialRecord {
        TrialRecord {
            index,
            purpose: Purpose::Candidate,
            generation: 0,
            genes: genes.to_vec(),
            costs: j1.map(|j1| Costs {
                j1,
                j2: j1,
                energy: 1.0,
                violation: 0.0,
                distance: -j1 / 10.0,
            }),
            sim_distance_m: Some(0.5),
            x_start_m: Some(0.2),
            x_end_m: Some(0.4),
            edge_stop_s: None,
            fault: None,
            wall_s: 3.0,
        }
    }

    #[test]
    fn the_incumbent_is_the_lowest_mean_over_a_gaits_trials() {
        let records = vec![
            record(0, [1.0, 2.0], Some(-5.0)),
            record(1, [3.0, 4.0], Some(-4.0)),
            record(2, [1.0, 2.0], Some(-1.0)),
        ];
        let gaits = Gaits::of(&records);
        assert_eq!(gaits.all().len(), 2);
        assert_eq!(gaits.all()[0].trials, vec![0, 2]);
        // Gait 0's mean is -3, gait 1's -4.
        assert_eq!(gaits.incumbent(&records, Objective::J1), Some(1));
        let s = gaits.summary(0, &records, Objective::J1);
        assert_eq!((s.trials, s.failed), (2, 0));
        assert!((s.cost_mean + 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_failed_trial_keeps_its_gait_from_being_the_incumbent() {
        let records = vec![
            record(0, [1.0, 2.0], Some(-5.0)),
            record(1, [1.0, 2.0], None),
            record(2, [3.0, 4.0], Some(-1.0)),
        ];
        let gaits = Gaits::of(&records);
        assert_eq!(gaits.incumbent(&records, Objective::J1), Some(1));
        assert_eq!(gaits.summary(0, &records, Objective::J1).failed, 1);
    }

    #[test]
    fn a_row_has_a_field_for_every_header_column() {
        let mut r = record(7, [0.5; 2], None);
        r.genes = vec![0.5; 12];
        r.fault = Some("the \"IR\" sensor, out of range".into());
        let row = trials_row(&r, Objective::J1);
        // Quoted fields hold commas; count outside quotes.
        let mut fields = 1;
        let mut quoted = false;
        for ch in row.trim_end().chars() {
            match ch {
                '"' => quoted = !quoted,
                ',' if !quoted => fields += 1,
                _ => {}
            }
        }
        assert_eq!(fields, trials_header().split(',').count());
        assert!(row.starts_with("7,candidate,0,"));
        assert!(row.trim_end().ends_with("\"trials/0007.mcap\""));
    }

    #[test]
    fn purposes_round_trip_by_name() {
        for p in [Purpose::Init, Purpose::Candidate, Purpose::Reevaluation] {
            assert_eq!(Purpose::from_name(p.name()), Some(p));
        }
        assert_eq!(Purpose::from_name("other"), None);
    }
}
