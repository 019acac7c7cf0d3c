//! What an optimisation problem is: bounds, and a genome's cost and constraint
//! violation.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::{Bound, GaError};

/// The most objectives an [`Evaluation`] can carry (NSGA-II's crowding distance
/// is meant for two or three).
pub const MAX_OBJECTIVES: usize = 4;

/// The most measures (behaviour descriptors) an [`Evaluation`] can carry, the
/// most dimensions of a quality-diversity [`Archive`](crate::Archive): 8.
///
/// Why: measures are stored inline so that [`Evaluation`] stays `Copy`; a map
/// of gaits is searched over two to four descriptors, and a grid of more than
/// eight dimensions has too many cells to fill anyway (use a CVT archive).
pub const MAX_MEASURES: usize = 8;

/// The objective vector of a multi-objective evaluation, stored inline (so
/// [`Evaluation`] stays `Copy`): up to [`MAX_OBJECTIVES`] values, each
/// minimised. Empty for a single-objective evaluation, whose only objective is
/// its `cost`.
///
/// Serialised as a JSON array of numbers (NaN and infinities as strings, like
/// every float of a checkpoint).
#[derive(Clone, Copy)]
pub struct Objectives {
    len: u8,
    values: [f64; MAX_OBJECTIVES],
}

impl Objectives {
    /// No objective vector (a single-objective evaluation).
    pub const NONE: Self = Self {
        len: 0,
        values: [0.0; MAX_OBJECTIVES],
    };

    /// An objective vector.
    ///
    /// # Errors
    /// [`GaError::TooManyObjectives`] for more than [`MAX_OBJECTIVES`] values.
    pub fn new(values: &[f64]) -> Result<Self, GaError> {
        if values.len() > MAX_OBJECTIVES {
            return Err(GaError::TooManyObjectives {
                got: values.len(),
                max: MAX_OBJECTIVES,
            });
        }
        let mut out = Self::NONE;
        out.values[..values.len()].copy_from_slice(values);
        out.len = values.len() as u8; // <= MAX_OBJECTIVES
        Ok(out)
    }

    /// The values.
    #[must_use]
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..usize::from(self.len)]
    }

    /// The number of objectives (0 for a single-objective evaluation).
    #[must_use]
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// Whether there is no objective vector.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl Default for Objectives {
    fn default() -> Self {
        Self::NONE
    }
}

impl PartialEq for Objectives {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl core::fmt::Debug for Objectives {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_list().entries(self.as_slice()).finish()
    }
}

#[derive(Serialize, Deserialize)]
#[serde(transparent)]
struct Float(#[serde(with = "crate::float_serde")] f64);

impl Serialize for Objectives {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.as_slice().iter().map(|&v| Float(v)))
    }
}

impl<'de> Deserialize<'de> for Objectives {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let values: Vec<Float> = Vec::deserialize(deserializer)?;
        let values: Vec<f64> = values.into_iter().map(|v| v.0).collect();
        Self::new(&values).map_err(serde::de::Error::custom)
    }
}

/// The measures (behaviour descriptors) of an evaluation, for the
/// quality-diversity strategies ([`MapElites`](crate::MapElites),
/// [`CmaMe`](crate::CmaMe)): where in the map of behaviours the genome lies.
/// Stored inline (so [`Evaluation`] stays `Copy`): up to [`MAX_MEASURES`]
/// values. Empty for the other strategies, which ignore them.
///
/// Serialised as a JSON array of numbers (NaN and infinities as strings).
#[derive(Clone, Copy)]
pub struct Measures {
    len: u8,
    values: [f64; MAX_MEASURES],
}

impl Measures {
    /// No measures.
    pub const NONE: Self = Self {
        len: 0,
        values: [0.0; MAX_MEASURES],
    };

    /// A measure vector.
    ///
    /// # Errors
    /// [`GaError::TooManyMeasures`] for more than [`MAX_MEASURES`] values.
    pub fn new(values: &[f64]) -> Result<Self, GaError> {
        if values.len() > MAX_MEASURES {
            return Err(GaError::TooManyMeasures {
                got: values.len(),
                max: MAX_MEASURES,
            });
        }
        let mut out = Self::NONE;
        out.values[..values.len()].copy_from_slice(values);
        out.len = values.len() as u8; // <= MAX_MEASURES
        Ok(out)
    }

    /// The values.
    #[must_use]
    pub fn as_slice(&self) -> &[f64] {
        &self.values[..usize::from(self.len)]
    }

    /// The number of measures.
    #[must_use]
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// Whether there is none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl Default for Measures {
    fn default() -> Self {
        Self::NONE
    }
}

impl PartialEq for Measures {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl core::fmt::Debug for Measures {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_list().entries(self.as_slice()).finish()
    }
}

impl Serialize for Measures {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.as_slice().iter().map(|&v| Float(v)))
    }
}

impl<'de> Deserialize<'de> for Measures {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let values: Vec<Float> = Vec::deserialize(deserializer)?;
        let values: Vec<f64> = values.into_iter().map(|v| v.0).collect();
        Self::new(&values).map_err(serde::de::Error::custom)
    }
}

/// The result of evaluating one genome.
///
/// `cost` is minimised. `violation` is the total constraint violation: `0` (or
/// less, which counts as `0`) for a feasible genome, positive otherwise; a
/// problem without constraints returns `0`. A usual choice for inequality
/// constraints `g_i(x) <= 0` is `violation = Σ max(0, g_i(x))`.
///
/// A multi-objective problem (for [`Nsga2`](crate::Nsga2)) also fills
/// `objectives` ([`Evaluation::multi`]); its `cost` is then the first
/// objective, which is what the single-objective strategies minimise and what
/// [`Strategy::best`](crate::Strategy::best) ranks by.
///
/// An evaluation with a NaN or infinite cost, violation or objective is
/// *invalid*: it ranks below every valid one, whatever the constraint
/// handling, and is counted in
/// [`GenerationStats::invalid`](crate::GenerationStats::invalid).
///
/// A quality-diversity problem also fills `measures`
/// ([`Evaluation::with_measures`]): the genome's behaviour descriptors, which
/// pick its cell of the [`Archive`](crate::Archive).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Evaluation {
    /// The cost to minimise.
    #[serde(with = "crate::float_serde")]
    pub cost: f64,
    /// Total constraint violation, `<= 0` when feasible.
    #[serde(with = "crate::float_serde", default)]
    pub violation: f64,
    /// The objective vector of a multi-objective evaluation, empty otherwise
    /// (left out of the JSON when empty, so single-objective checkpoints are
    /// unchanged). NSGA-II ranks by it; `cost`, which the single-objective
    /// strategies and [`Strategy::best`](crate::Strategy::best) use, is its
    /// first value when built with [`Evaluation::multi`].
    #[serde(default, skip_serializing_if = "Objectives::is_empty")]
    pub objectives: Objectives,
    /// The measures (behaviour descriptors) for the quality-diversity
    /// strategies, empty otherwise (and then left out of the JSON, so other
    /// checkpoints are unchanged). The other strategies ignore them.
    #[serde(default, skip_serializing_if = "Measures::is_empty")]
    pub measures: Measures,
}

impl Evaluation {
    /// An evaluation of an unconstrained problem (violation `0`).
    #[must_use]
    pub const fn new(cost: f64) -> Self {
        Self {
            cost,
            violation: 0.0,
            objectives: Objectives::NONE,
            measures: Measures::NONE,
        }
    }

    /// An evaluation with a constraint violation.
    #[must_use]
    pub const fn constrained(cost: f64, violation: f64) -> Self {
        Self {
            cost,
            violation,
            objectives: Objectives::NONE,
            measures: Measures::NONE,
        }
    }

    /// A multi-objective evaluation of `M` objectives (`1 <= M <=`
    /// [`MAX_OBJECTIVES`], checked at compile time), all minimised, with a
    /// constraint violation (`0` when unconstrained). Its `cost` is the first
    /// objective.
    ///
    /// ```
    /// let (j1, energy, violation) = (-3200.0, 850.0, 0.0);
    /// let e = ga::Evaluation::multi([j1, energy], violation);
    /// assert_eq!((e.cost, e.objective_values()), (j1, &[j1, energy][..]));
    /// ```
    #[must_use]
    pub fn multi<const M: usize>(objectives: [f64; M], violation: f64) -> Self {
        const {
            assert!(
                M >= 1 && M <= MAX_OBJECTIVES,
                "1 to MAX_OBJECTIVES objectives"
            )
        };
        let mut values = [0.0; MAX_OBJECTIVES];
        values[..M].copy_from_slice(&objectives);
        Self {
            cost: objectives[0],
            violation,
            objectives: Objectives {
                len: M as u8, // <= MAX_OBJECTIVES
                values,
            },
            measures: Measures::NONE,
        }
    }

    /// [`multi`](Self::multi) for a number of objectives known only at run
    /// time (from Python, say).
    ///
    /// # Errors
    /// [`GaError::TooManyObjectives`] for more than [`MAX_OBJECTIVES`]
    /// objectives, [`GaError::NoObjectives`] for none.
    pub fn try_multi(objectives: &[f64], violation: f64) -> Result<Self, GaError> {
        let Some(&cost) = objectives.first() else {
            return Err(GaError::NoObjectives);
        };
        Ok(Self {
            cost,
            violation,
            objectives: Objectives::new(objectives)?,
            measures: Measures::NONE,
        })
    }

    /// This evaluation with `D` measures (`D <=` [`MAX_MEASURES`], checked at
    /// compile time): the behaviour descriptors the quality-diversity
    /// strategies file it under.
    ///
    /// ```
    /// let (j1, violation, duty_factor, stride_hz) = (-3200.0, 0.0, 0.6, 1.2);
    /// let e = ga::Evaluation::constrained(j1, violation).with_measures([duty_factor, stride_hz]);
    /// assert_eq!(e.measures.as_slice(), &[duty_factor, stride_hz]);
    /// ```
    #[must_use]
    pub fn with_measures<const D: usize>(mut self, measures: [f64; D]) -> Self {
        const { assert!(D <= MAX_MEASURES, "at most MAX_MEASURES measures") };
        let mut values = [0.0; MAX_MEASURES];
        values[..D].copy_from_slice(&measures);
        self.measures = Measures {
            len: D as u8, // <= MAX_MEASURES
            values,
        };
        self
    }

    /// [`with_measures`](Self::with_measures) for a number of measures known
    /// only at run time (from Python, say).
    ///
    /// # Errors
    /// [`GaError::TooManyMeasures`] for more than [`MAX_MEASURES`] measures.
    pub fn try_with_measures(mut self, measures: &[f64]) -> Result<Self, GaError> {
        self.measures = Measures::new(measures)?;
        Ok(self)
    }

    /// The objectives: the `objectives` vector, or `[cost]` for a
    /// single-objective evaluation.
    #[must_use]
    pub fn objective_values(&self) -> &[f64] {
        if self.objectives.is_empty() {
            core::slice::from_ref(&self.cost)
        } else {
            self.objectives.as_slice()
        }
    }

    /// The evaluation given to genomes not evaluated yet and to failures:
    /// NaN cost and violation (so it is invalid).
    pub const INVALID: Self = Self {
        cost: f64::NAN,
        violation: f64::NAN,
        objectives: Objectives::NONE,
        measures: Measures::NONE,
    };

    /// Whether cost, violation, every objective and every measure are finite.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.cost.is_finite()
            && self.violation.is_finite()
            && self.objectives.as_slice().iter().all(|v| v.is_finite())
            && self.measures.as_slice().iter().all(|v| v.is_finite())
    }

    /// Whether the evaluation is valid and satisfies the constraints.
    #[must_use]
    pub fn is_feasible(&self) -> bool {
        self.is_valid() && self.violation <= 0.0
    }

    /// The violation, with negative values counted as `0`.
    #[must_use]
    pub fn violation_or_zero(&self) -> f64 {
        self.violation.max(0.0)
    }
}

/// A genome and its evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Individual {
    /// The genes, in problem units (inside the bounds).
    pub genome: Vec<f64>,
    /// How the genome scored.
    pub evaluation: Evaluation,
}

/// An optimisation problem: a bounded real genome, a cost to minimise and an
/// optional constraint violation.
///
/// Strategies never hold the problem: they only need its bounds. `run` takes
/// the problem by reference, so a problem that does not implement this trait
/// (a Python callable, a remote cluster, the physical bench) can drive a
/// strategy through [`Strategy::ask`](crate::Strategy::ask) and
/// [`Strategy::tell`](crate::Strategy::tell) instead.
pub trait Problem {
    /// The bounds of each gene; its length is the dimension.
    fn bounds(&self) -> &[Bound];

    /// The number of genes; by default `self.bounds().len()`.
    fn dimension(&self) -> usize {
        self.bounds().len()
    }

    /// Evaluates one genome. The genome is always inside the bounds.
    ///
    /// Must be a pure function of the genome for runs to be reproducible.
    fn evaluate(&self, genome: &[f64]) -> Evaluation;

    /// Evaluates a contiguous batch of genomes, writing `out[i]` for
    /// `genomes[i]` (`out.len() == genomes.len()`).
    ///
    /// The default loops over [`evaluate`](Problem::evaluate). Parallel
    /// evaluation hands each rayon task one contiguous chunk through this
    /// method, so an implementation can evaluate a whole chunk at once (a
    /// batched SIMD simulator, say).
    fn evaluate_batch(&self, genomes: &[Vec<f64>], out: &mut [Evaluation]) {
        for (genome, slot) in genomes.iter().zip(out.iter_mut()) {
            *slot = self.evaluate(genome);
        }
    }
}

impl<P: Problem + ?Sized> Problem for &P {
    fn bounds(&self) -> &[Bound] {
        (**self).bounds()
    }
    fn dimension(&self) -> usize {
        (**self).dimension()
    }
    fn evaluate(&self, genome: &[f64]) -> Evaluation {
        (**self).evaluate(genome)
    }
    fn evaluate_batch(&self, genomes: &[Vec<f64>], out: &mut [Evaluation]) {
        (**self).evaluate_batch(genomes, out);
    }
}
