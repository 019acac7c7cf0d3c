//! What the quality-diversity strategies ([`MapElites`](crate::MapElites),
//! [`CmaMe`](crate::CmaMe)) share: the archive, the last batch, the running
//! record and the archive's history, and how a told batch enters them.

use serde::{Deserialize, Serialize};

use crate::archive::check_measures;
use crate::record::Record;
use crate::{
    Archive, ArchiveConfig, ArchiveStats, Bound, ConstraintHandling, Evaluation, GaError,
    GenerationStats, Individual, Insertion,
};

/// The archive after one generation of a quality-diversity strategy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QdGeneration {
    /// 0-based index of the generation, as in [`GenerationStats`].
    pub generation: u64,
    /// Cells filled for the first time this generation.
    pub new_cells: usize,
    /// Occupied cells whose elite was replaced by a cheaper one.
    pub improved_cells: usize,
    /// The archive's figures after the generation.
    pub archive: ArchiveStats,
}

/// The state both QD strategies keep besides their own.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct QdState {
    pub archive: Archive,
    /// One entry per completed generation.
    pub history: Vec<QdGeneration>,
    /// The batch told last, with evaluations.
    pub population: Vec<Individual>,
    pub record: Record,
}

/// The ranking the record and the statistics use: Deb's rules.
const HANDLING: ConstraintHandling = ConstraintHandling::Feasibility;

impl QdState {
    pub fn new(config: &ArchiveConfig) -> Result<Self, GaError> {
        Ok(Self {
            archive: Archive::new(config.clone())?,
            history: Vec::new(),
            population: Vec::new(),
            record: Record::default(),
        })
    }

    /// Checks a deserialised state against the strategy's archive settings
    /// and `n` genes.
    pub fn validate(&self, config: &ArchiveConfig, n: usize) -> Result<(), GaError> {
        if self.archive.config() != config {
            return Err(GaError::Checkpoint(
                "the archive's settings differ from the strategy's".into(),
            ));
        }
        let genomes = self
            .population
            .iter()
            .map(|i| &i.genome)
            .chain(self.archive.elites().iter().map(|e| &e.genome));
        if genomes.clone().any(|g| g.len() != n) {
            return Err(GaError::Checkpoint(format!(
                "a genome of the archive or the last batch does not have {n} genes"
            )));
        }
        Ok(())
    }

    /// Checks the measures of a told batch (before anything changes).
    pub fn check(&self, evaluations: &[Evaluation]) -> Result<(), GaError> {
        check_measures(self.archive.dimensions(), evaluations)
    }

    /// Inserts the told batch into the archive in order (at `learning_rate`),
    /// makes it the population, offers each to the record, and closes the
    /// generation. Returns each genome's insertion.
    pub fn tell(
        &mut self,
        genomes: Vec<Vec<f64>>,
        evaluations: &[Evaluation],
        learning_rate: f64,
    ) -> Vec<Insertion> {
        let before = self.archive.len();
        let mut insertions = Vec::with_capacity(genomes.len());
        self.population.clear();
        for (genome, &evaluation) in genomes.into_iter().zip(evaluations) {
            insertions.push(self.archive.insert_with_learning_rate(
                &genome,
                evaluation,
                learning_rate,
            ));
            self.record.offer(HANDLING, &genome, evaluation);
            self.population.push(Individual { genome, evaluation });
        }
        let new_cells = self.archive.len() - before;
        let stored = insertions.iter().filter(|i| i.stored).count();
        self.history.push(QdGeneration {
            generation: self.record.generation,
            new_cells,
            improved_cells: stored - new_cells,
            archive: self.archive.stats(),
        });
        insertions
    }

    /// Closes the generation told by [`tell`](Self::tell): its statistics.
    pub fn finish(&mut self, bounds: &[Bound], evaluations: &[Evaluation]) -> &GenerationStats {
        let members = self
            .population
            .iter()
            .map(|i| (i.genome.as_slice(), &i.evaluation));
        self.record
            .finish_generation(bounds, HANDLING, evaluations, members)
    }
}
