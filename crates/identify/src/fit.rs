//! The staged fit: the identification as a `ga::Problem`, CMA-ES within a budget, and the
//! stages ([`PLAN`]).

use std::ops::ControlFlow;

use dynamics::Bench;
use ga::{Bound, CmaEs, CmaEsConfig, Evaluation, Problem, RunOptions, StopCriteria};

use crate::log::Log;
use crate::params::{Param, snap_frame};
use crate::replay::score;
use crate::{IdentifyError, Progress};

/// The fit as a `ga::Problem`: a genome is the fitted parameters' values.
pub(crate) struct Identification<'a> {
    pub(crate) logs: &'a [Log],
    pub(crate) start: Bench,
    pub(crate) params: &'a [Param],
    pub(crate) bounds: Vec<Bound>,
}

impl Identification<'_> {
    pub(crate) fn bench(&self, genome: &[f64]) -> Bench {
        let mut bench = self.start;
        for (p, &v) in self.params.iter().zip(genome) {
            p.set(&mut bench, v);
        }
        bench
    }
}

impl Problem for Identification<'_> {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }

    fn evaluate(&self, genome: &[f64]) -> Evaluation {
        match score(self.logs, &self.bench(genome)) {
            Ok(s) if s.cost.is_finite() => Evaluation::new(s.cost),
            _ => Evaluation::INVALID,
        }
    }
}

/// How far the zoomed-in CMA-ES stage's boxes reach around the best bench so far, as a factor
/// either way (log-scaled, within the whole boxes).
pub const ZOOM: f64 = 1.5;

/// `bounds` narrowed to `ZOOM` either way around `best` (a linear box, an effect's: to a
/// quarter of its width either way).
fn zoom(bounds: &[Bound], best: &[f64]) -> Vec<Bound> {
    bounds
        .iter()
        .zip(best)
        .map(|(b, &v)| match b.scale {
            ga::Scale::Log => {
                let (lo, hi) = ((v / ZOOM).max(b.min), (v * ZOOM).min(b.max));
                Bound::log(lo.min(hi), hi.max(lo))
            }
            ga::Scale::Linear => {
                let reach = (b.max - b.min) / 4.0;
                let (lo, hi) = ((v - reach).max(b.min), (v + reach).min(b.max));
                Bound::linear(lo.min(hi), hi.max(lo))
            }
        })
        .collect()
}

/// One CMA-ES run (`ga::CmaEs`, its defaults: λ = 4 + ⌊3 ln n⌋, σ0 = 0.3 of the box, IPOP
/// restarts) of at most `budget` evaluations on `problem`: the best genome, its cost, the
/// evaluations made. The last generation's members beyond the budget are not evaluated (they
/// rank last), so a budget smaller than a generation is kept too.
fn search(
    problem: &Identification<'_>,
    seed: u64,
    budget: u64,
    threads: usize,
    progress: &mut dyn Progress,
) -> Result<(Vec<f64>, f64, u64), IdentifyError> {
    let mut strategy = CmaEs::new(CmaEsConfig::default(), problem.bounds.clone(), seed)
        .map_err(|e| IdentifyError::Search(e.to_string()))?;
    let options = RunOptions {
        threads,
        chunk_size: None,
        stop: StopCriteria {
            max_generations: None,
            max_evaluations: Some(budget),
            ..StopCriteria::default()
        },
    };
    let evaluator =
        ga::ParallelEvaluator::new(threads).map_err(|e| IdentifyError::Search(e.to_string()))?;
    let mut made = 0u64;
    let mut failed = None;
    let mut observer = |stats: &ga::GenerationStats, best: Option<&ga::Individual>| {
        progress.generation(
            stats.generation,
            stats.evaluations,
            best.map_or(f64::NAN, |b| b.evaluation.cost),
        );
        ControlFlow::Continue(())
    };
    let run = ga::run_with(&mut strategy, &options, &mut observer, |genomes, out| {
        let room = usize::try_from(budget.saturating_sub(made))
            .unwrap_or(usize::MAX)
            .min(genomes.len());
        if let (Some(g), Some(o)) = (genomes.get(..room), out.get_mut(..room))
            && let Err(e) = evaluator.evaluate(problem, g, o)
        {
            failed.get_or_insert(e);
        }
        made += room as u64;
    })
    .map_err(|e| IdentifyError::Search(e.to_string()))?;
    if let Some(e) = failed {
        return Err(IdentifyError::Search(e.to_string()));
    }
    Ok(match run.best {
        Some(best) if best.evaluation.is_valid() => (best.genome, best.evaluation.cost, made),
        _ => (Vec::new(), f64::INFINITY, made),
    })
}

/// What a search may spend, and how.
pub(crate) struct Budget {
    pub(crate) evaluations: u64,
    pub(crate) seed: u64,
    pub(crate) threads: usize,
}

/// How many servo frames the fit tries.
pub const FRAME_SCAN: usize = 16;

/// Which parameters a CMA-ES stage of the fit searches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// The servos' but the frame, over their whole boxes.
    Servo,
    /// The others (the carriage's, the contact's), over their whole boxes.
    Rest,
    /// Every one, within [`ZOOM`] of the best so far.
    Zoom,
}

impl Group {
    fn has(self, p: &Param) -> bool {
        let servo = p.name().starts_with("servo.");
        match self {
            Self::Servo => servo && p.name() != "servo.frame",
            Self::Rest => !servo,
            Self::Zoom => true,
        }
    }
}

/// One stage of the search.
#[derive(Debug, Clone, Copy)]
pub enum Stage {
    /// CMA-ES over a group with this percentage of the budget (`Zoom`: what is left).
    CmaEs(Group, u64),
    /// The frame scan.
    Frames,
}

/// The stages of the fit, in order.
pub const PLAN: [Stage; 4] = [
    Stage::CmaEs(Group::Servo, 25),
    Stage::Frames,
    Stage::CmaEs(Group::Rest, 25),
    Stage::CmaEs(Group::Zoom, 0),
];

/// The search, from `problem`'s start bench (whose cost is `start_cost`) over its parameters
/// and boxes, in the stages of [`PLAN`], each from the best bench so far:
///
/// 1. CMA-ES over the servos' parameters (but the frame), a quarter of the budget: the joint
///    angles, the most precise channel, depend on them most;
/// 2. [`FRAME_SCAN`] frames spread (log-scaled) over the frame's box: the cost is a comb in the
///    frame (every frame that divides the control period latches each command at once, so
///    they all replay alike, and those in between do not), whose teeth trap a search;
/// 3. CMA-ES over the rest (the carriage's and the foot's), a quarter: the body position
///    depends on them most;
/// 4. CMA-ES over every parameter within [`ZOOM`] of the best so far, the rest of the budget:
///    what the stages traded against each other (the servos' gain against the rail's
///    friction, say). Searching everything at once from the start lands in local minima far
///    more often (`docs/identify.md`).
///
/// Returns the best bench (the start bench unless one is better) and the evaluations made.
pub(crate) fn fit(
    problem: &Identification<'_>,
    start_cost: f64,
    budget: &Budget,
    progress: &mut dyn Progress,
) -> Result<(Bench, u64), IdentifyError> {
    // A start bench the model cannot replay (a NaN cost) is beaten by any valid one.
    let start_cost = if start_cost.is_finite() {
        start_cost
    } else {
        f64::INFINITY
    };
    let (mut best, mut best_cost, mut used) = (problem.start, start_cost, 0u64);
    for (i, stage) in PLAN.into_iter().enumerate() {
        match stage {
            Stage::CmaEs(group, percent) => {
                let left = budget.evaluations.saturating_sub(used);
                let n = if group == Group::Zoom {
                    left
                } else {
                    (budget.evaluations * percent).div_ceil(100).min(left)
                };
                let values: Vec<f64> = problem.params.iter().map(|p| p.get(&best)).collect();
                let whole = if group == Group::Zoom {
                    zoom(&problem.bounds, &values)
                } else {
                    problem.bounds.clone()
                };
                let (params, bounds): (Vec<Param>, Vec<Bound>) = problem
                    .params
                    .iter()
                    .zip(whole)
                    .filter(|(p, _)| group.has(p))
                    .map(|(p, b)| (*p, b))
                    .unzip();
                if params.is_empty() || n == 0 {
                    continue;
                }
                progress.stage(&format!(
                    "CMA-ES over {}{}: {n} evaluations",
                    if group == Group::Zoom {
                        "(zoomed in) "
                    } else {
                        ""
                    },
                    params
                        .iter()
                        .map(|p| p.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
                let stage = Identification {
                    logs: problem.logs,
                    start: best,
                    params: &params,
                    bounds,
                };
                let (genome, cost, made) = search(
                    &stage,
                    budget.seed.wrapping_add(i as u64),
                    n,
                    budget.threads,
                    progress,
                )?;
                used += made;
                if !genome.is_empty() && cost < best_cost {
                    (best, best_cost) = (stage.bench(&genome), cost);
                }
            }
            Stage::Frames => {
                let Some((frame, b)) = problem
                    .params
                    .iter()
                    .zip(&problem.bounds)
                    .find(|(p, _)| p.name() == "servo.frame")
                else {
                    continue;
                };
                let mut genomes: Vec<Vec<f64>> = (0..FRAME_SCAN)
                    .map(|i| vec![snap_frame(b.from_unit(i as f64 / (FRAME_SCAN - 1) as f64))])
                    .collect();
                genomes.dedup();
                // Within the budget: the frames spread over the box, fewer for a small one.
                let left =
                    usize::try_from(budget.evaluations.saturating_sub(used)).unwrap_or(usize::MAX);
                if left < genomes.len() {
                    let all = genomes;
                    genomes = (0..left)
                        .filter_map(|i| all.get(i * all.len() / left).cloned())
                        .collect();
                }
                if genomes.is_empty() {
                    continue;
                }
                progress.stage(&format!("{} servo frames", genomes.len()));
                let params = [*frame];
                let stage = Identification {
                    logs: problem.logs,
                    start: best,
                    params: &params,
                    bounds: vec![*b],
                };
                let mut out = vec![Evaluation::INVALID; genomes.len()];
                ga::ParallelEvaluator::new(budget.threads)
                    .and_then(|e| e.evaluate(&stage, &genomes, &mut out))
                    .map_err(|e| IdentifyError::Search(format!("evaluating the frames: {e}")))?;
                used += genomes.len() as u64;
                for (genome, e) in genomes.iter().zip(&out) {
                    if e.is_valid() && e.cost < best_cost {
                        (best, best_cost) = (stage.bench(genome), e.cost);
                    }
                }
            }
        }
    }
    Ok((best, used))
}
