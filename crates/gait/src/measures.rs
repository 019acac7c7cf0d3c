//! The gait problem's measures for the quality-diversity strategies: each evaluation
//! carries the chosen [`Descriptor`]s of its rollout on the nominal bench, and the
//! strategies' archive takes its ranges from theirs.

use std::format;
use std::vec::Vec;

use crate::costs::Costs;
use crate::descriptors::{Descriptor, Descriptors};
use crate::genome::Genome;
use crate::problem::{ConfigError, EvolveConfig, GaitProblem};
use crate::rollout::Simulator;

/// A grid archive over `descriptors`' documented ranges ([`Descriptor::range`]),
/// `cells` intervals per descriptor, QD offset 0 (a gait that goes nowhere scores 0).
pub fn default_archive(descriptors: &[Descriptor], cells: usize) -> ga::ArchiveConfig {
    ga::ArchiveConfig::Grid {
        ranges: descriptors.iter().map(|d| d.range()).collect(),
        cells: std::vec![cells; descriptors.len()],
        qd_offset: 0.0,
    }
}

impl GaitProblem {
    /// Every evaluation carries `descriptors`' values as its measures, in this order
    /// ([`ga::Evaluation::try_with_measures`]), on the batched and the scalar paths alike,
    /// from the rollout on the nominal bench (the randomised benches' costs are aggregated as
    /// without them). An undefined value (a phase lag without one) is NaN, which makes the
    /// evaluation invalid: it enters no archive. Empty: no measures, as by default.
    #[must_use]
    pub fn with_descriptors(mut self, descriptors: Vec<Descriptor>) -> Self {
        self.descriptors = descriptors;
        self
    }

    /// The descriptors its evaluations carry.
    pub fn descriptors(&self) -> &[Descriptor] {
        &self.descriptors
    }

    /// The evaluation from the nominal bench's costs and descriptors (`None`: it could not
    /// run) and the other benches' costs.
    pub(crate) fn described(
        &self,
        nominal: Option<(Costs, Descriptors)>,
        mut other: impl FnMut(&Simulator) -> Option<Costs>,
    ) -> ga::Evaluation {
        let Some((costs, descriptors)) = nominal else {
            return ga::Evaluation::INVALID;
        };
        let per_bench = self
            .simulators()
            .enumerate()
            .map(|(i, sim)| if i == 0 { Some(costs) } else { other(sim) });
        let evaluation = self.evaluation_of(self.combine(per_bench).as_ref());
        self.with_measures(evaluation, &descriptors)
    }

    /// `evaluation` with the descriptors' values as its measures.
    fn with_measures(&self, evaluation: ga::Evaluation, d: &Descriptors) -> ga::Evaluation {
        let values: Vec<f64> = self.descriptors.iter().map(|x| x.value(d)).collect();
        evaluation
            .try_with_measures(&values)
            .unwrap_or(ga::Evaluation::INVALID)
    }

    /// The evaluations of rows of genes with their measures, the nominal bench scored with
    /// the problem's kernel in one batched call ([`Simulator::score_batch_described`]), or
    /// genome by genome without one.
    pub(crate) fn described_batch(&self, rows: &[Vec<f64>]) -> Vec<ga::Evaluation> {
        let parsed: Vec<Option<Genome>> = rows.iter().map(|g| self.genome(g)).collect();
        let valid: Vec<Genome> = parsed.iter().flatten().copied().collect();
        let nominal: Vec<Option<(Costs, Descriptors)>> = match self.kernel() {
            None => valid
                .iter()
                .map(|g| self.simulator().score_described(g).ok())
                .collect(),
            Some(kernel) => {
                let mut costs = std::vec![Ok(Costs::default()); valid.len()];
                let mut descriptors = std::vec![Descriptors::default(); valid.len()];
                self.simulator().score_batch_described(
                    kernel,
                    &valid,
                    &mut costs,
                    &mut descriptors,
                );
                costs
                    .into_iter()
                    .zip(descriptors)
                    .map(|(c, d)| c.ok().map(|c| (c, d)))
                    .collect()
            }
        };
        // The randomised benches, batched as without descriptors.
        let others: Vec<Vec<Option<Costs>>> = self
            .simulators()
            .skip(1)
            .map(|sim| match self.kernel() {
                None => valid.iter().map(|g| sim.score(g).ok()).collect(),
                Some(kernel) => {
                    let mut costs = std::vec![Ok(Costs::default()); valid.len()];
                    sim.score_batch(kernel, &valid, &mut costs);
                    costs.into_iter().map(Result::ok).collect()
                }
            })
            .collect();
        let mut i = 0;
        parsed
            .iter()
            .map(|g| {
                let Some(_) = g else {
                    return ga::Evaluation::INVALID;
                };
                let mut bench = others.iter().map(|b| b[i]);
                let e = self.described(nominal[i], |_| bench.next().flatten());
                i += 1;
                e
            })
            .collect()
    }
}

impl EvolveConfig {
    /// This configuration with `descriptors` as its evaluations' measures; for a
    /// quality-diversity strategy, its archive a grid of `cells` intervals per descriptor
    /// over their documented ranges ([`default_archive`]).
    #[must_use]
    pub fn with_descriptors(mut self, descriptors: Vec<Descriptor>, cells: usize) -> Self {
        let archive = default_archive(&descriptors, cells);
        match &mut self.strategy {
            ga::StrategyConfig::MapElites(c) => c.archive = archive,
            ga::StrategyConfig::CmaMe(c) => c.archive = archive,
            _ => {}
        }
        self.descriptors = descriptors;
        self
    }

    /// The descriptors fit the robot (a second-leg descriptor needs two legs) and the
    /// archive of a quality-diversity strategy (one descriptor per dimension).
    pub(crate) fn validate_descriptors(&self) -> Result<(), ConfigError> {
        let two_legs = !self.settings.robot.is_one_leg();
        if let Some(d) = self
            .descriptors
            .iter()
            .find(|d| d.needs_two_legs() && !two_legs)
        {
            return Err(ConfigError::Descriptors(format!(
                "{d} needs a two-leg robot but robot {} has one leg",
                self.settings.robot.name()
            )));
        }
        if self.descriptors.len() > ga::MAX_MEASURES {
            return Err(ConfigError::Descriptors(format!(
                "{} descriptors: at most {}",
                self.descriptors.len(),
                ga::MAX_MEASURES
            )));
        }
        let archive = match &self.strategy {
            _ if self.descriptors.is_empty() => return Ok(()),
            ga::StrategyConfig::MapElites(c) => &c.archive,
            ga::StrategyConfig::CmaMe(c) => &c.archive,
            _ => return Ok(()),
        };
        if archive.dimensions() != self.descriptors.len() {
            return Err(ConfigError::Descriptors(format!(
                "the {} strategy's archive has {} dimensions but {} descriptors are given: \
                 name one descriptor per dimension",
                self.strategy_name(),
                archive.dimensions(),
                self.descriptors.len()
            )));
        }
        Ok(())
    }
}
