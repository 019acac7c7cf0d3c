//! Parent selection for the GA.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::GaError;

/// How parents are picked from the ranked population.
///
/// In TOML: `selection = { kind = "tournament", size = 2 }`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Selection {
    /// Draw `size` members uniformly (with replacement) and keep the best.
    ///
    /// Default size 2 (binary tournament): the mildest selection pressure
    /// that still favours better genomes, which keeps diversity in a small
    /// population; larger sizes converge faster but risk premature
    /// convergence.
    Tournament {
        /// Number of contestants, `1 <= size <= population`.
        #[serde(default = "default_tournament_size")]
        size: usize,
    },
}

/// The default tournament size, `2`.
#[must_use]
pub const fn default_tournament_size() -> usize {
    2
}

impl Default for Selection {
    fn default() -> Self {
        Self::Tournament {
            size: default_tournament_size(),
        }
    }
}

impl Selection {
    /// Checks the selection against the population size.
    ///
    /// # Errors
    /// [`GaError::TournamentSize`] if the size is 0 or above `population`.
    pub fn validate(&self, population: usize) -> Result<(), GaError> {
        match *self {
            Self::Tournament { size } if size >= 1 && size <= population => Ok(()),
            Self::Tournament { size } => Err(GaError::TournamentSize { size, population }),
        }
    }

    /// Picks one index given `rank[i]`, the rank (0 = best) of member `i`.
    ///
    /// `rank` must not be empty.
    pub fn select<R: Rng + ?Sized>(&self, rank: &[usize], rng: &mut R) -> usize {
        match *self {
            Self::Tournament { size } => {
                let mut winner = rng.random_range(0..rank.len());
                for _ in 1..size {
                    let contestant = rng.random_range(0..rank.len());
                    if rank[contestant] < rank[winner] {
                        winner = contestant;
                    }
                }
                winner
            }
        }
    }
}
