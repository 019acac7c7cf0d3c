//! The gait descriptors a quality-diversity search maps gaits by, chosen by name.
//!
//! The simulator tallies them in the same pass as the costs, on the scalar path
//! ([`Simulator::score_described`](crate::Simulator::score_described)) and in the batched
//! kernels ([`Simulator::score_batch_described`](crate::Simulator::score_batch_described)),
//! with the same bits; they are what [`MetricsSink`](crate::MetricsSink) computes over the
//! rollout's samples (`crates/gait/tests/descriptors.rs`).

pub use kernels::{DescriptorTally, Descriptors};

/// One gait descriptor. Its [`range`](Self::range) is the archive's default range for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Descriptor {
    /// The first leg's fraction of samples in stance ([`crate::GaitMetrics::duty_factor`]).
    DutyFactor,
    /// The first leg's steps per second ([`crate::GaitMetrics::stride_frequency`], Hz).
    StrideFrequency,
    /// The body's mean travel per step ([`crate::GaitMetrics::mean_step_length`], m).
    StepLength,
    /// A two-leg robot's second leg's fraction of samples in stance
    /// ([`crate::LegMetrics::duty_factor`]).
    SecondDutyFactor,
    /// The phase lag of the second leg's touchdowns after the first leg's, a fraction of the
    /// first leg's stride ([`crate::LegMetrics::phase_lag`]); undefined (NaN, so the gait
    /// enters no archive) without a touchdown of the second leg within a stride.
    PhaseLag,
}

impl Descriptor {
    /// Every descriptor, in the order they are listed to users.
    pub const ALL: [Self; 5] = [
        Self::DutyFactor,
        Self::StrideFrequency,
        Self::StepLength,
        Self::SecondDutyFactor,
        Self::PhaseLag,
    ];

    /// Its name in files, on the command line and in Python.
    pub const fn name(self) -> &'static str {
        match self {
            Self::DutyFactor => "duty_factor",
            Self::StrideFrequency => "stride_frequency",
            Self::StepLength => "step_length",
            Self::SecondDutyFactor => "second_duty_factor",
            Self::PhaseLag => "phase_lag",
        }
    }

    /// The descriptor called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|d| d.name() == name)
    }

    /// The descriptors of a comma-separated list of names (`"duty_factor,stride_frequency"`),
    /// at most [`ga::MAX_MEASURES`] and none twice.
    ///
    /// # Errors
    /// A sentence naming the unknown or repeated name, or saying the list is empty or too long.
    #[cfg(feature = "ga")]
    pub fn parse_list(list: &str) -> Result<std::vec::Vec<Self>, std::string::String> {
        use std::string::ToString;
        let mut out = std::vec::Vec::new();
        for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
            let d = Self::from_name(name).ok_or_else(|| {
                std::format!(
                    "unknown descriptor {name:?}: expected one of {}",
                    Self::ALL.map(Self::name).join(", ")
                )
            })?;
            if out.contains(&d) {
                return Err(std::format!("descriptor {name:?} is listed twice"));
            }
            out.push(d);
        }
        if out.is_empty() {
            return Err("no descriptor given: name at least one, e.g. duty_factor".to_string());
        }
        if out.len() > ga::MAX_MEASURES {
            return Err(std::format!("at most {} descriptors", ga::MAX_MEASURES));
        }
        Ok(out)
    }

    /// One line on what it is.
    pub const fn description(self) -> &'static str {
        match self {
            Self::DutyFactor => "fraction of samples the (first) foot is in stance",
            Self::StrideFrequency => "steps of the (first) leg per second (Hz)",
            Self::StepLength => "mean forward travel of the body per step (m)",
            Self::SecondDutyFactor => "fraction of samples the second foot is in stance",
            Self::PhaseLag => "lag of the second leg's touchdowns, a fraction of a stride",
        }
    }

    /// Its documented range `[low, high]`, the archive's default for it: `[0, 1]` for the
    /// duty factors and the phase lag (their whole range), `[0, 4]` Hz for the stride
    /// frequency (the default 1 s pulse period steps at about 1 Hz; a CPG may step on every
    /// half-cycle and more), `[0, 0.1]` m for the step length (the default leg's
    /// longest steps are a few centimetres). Values outside it fall in the edge cells.
    pub const fn range(self) -> [f64; 2] {
        match self {
            Self::DutyFactor | Self::SecondDutyFactor | Self::PhaseLag => [0.0, 1.0],
            Self::StrideFrequency => [0.0, 4.0],
            Self::StepLength => [0.0, 0.1],
        }
    }

    /// Whether it needs a two-leg robot.
    pub const fn needs_two_legs(self) -> bool {
        matches!(self, Self::SecondDutyFactor | Self::PhaseLag)
    }

    /// Its value in `descriptors` (NaN where it is undefined: a second-leg descriptor of one
    /// leg, or a phase lag without one).
    pub fn value(self, descriptors: &Descriptors) -> f64 {
        match self {
            Self::DutyFactor => descriptors.duty_factor,
            Self::StrideFrequency => descriptors.stride_frequency,
            Self::StepLength => descriptors.step_length,
            Self::SecondDutyFactor => descriptors.second_duty_factor.unwrap_or(f64::NAN),
            Self::PhaseLag => descriptors.phase_lag.unwrap_or(f64::NAN),
        }
    }

    /// Its value in `metrics` (NaN where it is undefined), for a trace's metrics.
    pub fn of_metrics(self, metrics: &crate::GaitMetrics) -> f64 {
        let second = metrics.second_leg.as_ref();
        match self {
            Self::DutyFactor => metrics.duty_factor,
            Self::StrideFrequency => metrics.stride_frequency,
            Self::StepLength => metrics.mean_step_length,
            Self::SecondDutyFactor => second.map_or(f64::NAN, |l| l.duty_factor),
            Self::PhaseLag => second.and_then(|l| l.phase_lag).unwrap_or(f64::NAN),
        }
    }
}

impl core::fmt::Display for Descriptor {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}
