//! The two oscillators of one leg: a hip CPG and a knee CPG sharing one pulse timing.

use lanes::Lane;

use crate::neuron::{NeuronLanes, NeuronState, RowatSelverston};
use crate::pulse::PulseTrain;

/// A pair of values, one for the hip (joint 2) and one for the knee (joint 3).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HipKnee<T> {
    /// Hip (joint 2).
    pub hip: T,
    /// Knee (joint 3).
    pub knee: T,
}

/// The hip and knee CPGs of one leg, each driven by its own pulse train; both trains share
/// one timing. Its outputs `V` are the commanded joint angles (rad).
///
/// ```
/// use cpg::{HipKnee, LegCpg, PulseTrain, RowatSelverston};
/// let cell = RowatSelverston::new(0.5, 1.0, 0.1, 2.0, 5.0)?;
/// let timing = PulseTrain::from_seconds(0.0, 1.0, 0.1, 1e-3)?;
/// let mut cpg = LegCpg::new(
///     HipKnee { hip: cell, knee: cell },
///     HipKnee { hip: timing.with_amplitude(0.4), knee: timing.with_amplitude(0.9) },
///     1e-3,
/// );
/// let before = cpg.output();
/// cpg.step();
/// assert_eq!(cpg.steps(), 1);
/// assert!(cpg.output().hip > before.hip);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegCpg {
    neurons: HipKnee<RowatSelverston>,
    pulses: HipKnee<PulseTrain>,
    state: HipKnee<NeuronState>,
    dt: f64,
    steps: u64,
}

impl LegCpg {
    /// Two CPGs at rest (`V = q = 0`) stepping by `dt` seconds.
    pub fn new(neurons: HipKnee<RowatSelverston>, pulses: HipKnee<PulseTrain>, dt: f64) -> Self {
        Self {
            neurons,
            pulses,
            state: HipKnee::default(),
            dt,
            steps: 0,
        }
    }

    /// Advances both neurons by one RK4 step, each with its pulse level at the step's start.
    #[inline(always)]
    pub fn step(&mut self) {
        let k = self.steps;
        self.state.hip = self
            .neurons
            .hip
            .step(self.state.hip, self.pulses.hip.level(k), self.dt);
        self.state.knee =
            self.neurons
                .knee
                .step(self.state.knee, self.pulses.knee.level(k), self.dt);
        self.steps += 1;
    }

    /// The commanded angles `V` (rad).
    #[inline(always)]
    pub fn output(&self) -> HipKnee<f64> {
        HipKnee {
            hip: self.state.hip.v,
            knee: self.state.knee.v,
        }
    }

    /// Both neuron states.
    #[inline(always)]
    pub fn state(&self) -> HipKnee<NeuronState> {
        self.state
    }

    /// Steps taken since rest.
    #[inline]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The time step (s).
    #[inline]
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The neurons.
    pub fn neurons(&self) -> &HipKnee<RowatSelverston> {
        &self.neurons
    }

    /// The pulse trains.
    pub fn pulses(&self) -> &HipKnee<PulseTrain> {
        &self.pulses
    }
}

/// [`LegCpg`]s stepped together, one per lane of `L`, sharing one pulse timing (the
/// simulator's settings) with per-lane amplitudes.
///
/// Stepping it gives lane by lane the same bits as stepping each [`LegCpg`] alone.
///
/// ```
/// use cpg::{HipKnee, LegCpg, LegCpgLanes, PulseTrain, RowatSelverston};
/// use lanes::{Lane, Lanes};
/// let timing = PulseTrain::from_seconds(0.0, 1.0, 0.1, 1e-3)?;
/// let leg = |a: f64, tau_m: f64| -> Result<LegCpg, cpg::ParamError> {
///     let cell = RowatSelverston::new(0.5, 1.0, tau_m, 2.0, 5.0)?;
///     let pulse = timing.with_amplitude(a);
///     Ok(LegCpg::new(HipKnee { hip: cell, knee: cell }, HipKnee { hip: pulse, knee: pulse }, 1e-3))
/// };
/// let mut one = [leg(0.4, 0.1)?, leg(0.9, 0.05)?];
/// let mut both = LegCpgLanes::<Lanes<2>>::new((), &one).expect("one timing and dt");
/// for _ in 0..500 {
///     both.step();
///     one.iter_mut().for_each(LegCpg::step);
/// }
/// assert_eq!(both.output().knee.0, [one[0].output().knee, one[1].output().knee]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct LegCpgLanes<L> {
    neurons: HipKnee<NeuronLanes<L>>,
    amplitude: HipKnee<L>,
    timing: PulseTrain,
    v: HipKnee<L>,
    q: HipKnee<L>,
    dt: f64,
    steps: u64,
}

impl<L: Lane> LegCpgLanes<L> {
    /// Lane `i` is `cpgs[i]`, in its current state; lanes past the end of `cpgs` repeat its
    /// last one. `None` if `cpgs` is empty, or unless all of them share one `dt`, one step
    /// count and one pulse timing (period and width, both joints); the amplitudes may differ.
    pub fn new(token: L::Token, cpgs: &[LegCpg]) -> Option<Self> {
        let first = cpgs.first()?;
        let timing = first.pulses.hip;
        let same_timing = |p: &PulseTrain| {
            p.period_steps() == timing.period_steps() && p.width_steps() == timing.width_steps()
        };
        let shared = cpgs.iter().all(|c| {
            c.dt.to_bits() == first.dt.to_bits()
                && c.steps == first.steps
                && same_timing(&c.pulses.hip)
                && same_timing(&c.pulses.knee)
        });
        if !shared {
            return None;
        }
        let last = cpgs.len() - 1;
        let lanes = |f: &dyn Fn(&LegCpg) -> f64| L::from_fn(token, |i| f(&cpgs[i.min(last)]));
        Some(Self {
            neurons: HipKnee {
                hip: NeuronLanes::from_fn(token, |i| cpgs[i.min(last)].neurons.hip),
                knee: NeuronLanes::from_fn(token, |i| cpgs[i.min(last)].neurons.knee),
            },
            amplitude: HipKnee {
                hip: lanes(&|c| c.pulses.hip.amplitude()),
                knee: lanes(&|c| c.pulses.knee.amplitude()),
            },
            timing,
            v: HipKnee {
                hip: lanes(&|c| c.state.hip.v),
                knee: lanes(&|c| c.state.knee.v),
            },
            q: HipKnee {
                hip: lanes(&|c| c.state.hip.q),
                knee: lanes(&|c| c.state.knee.q),
            },
            dt: first.dt,
            steps: first.steps,
        })
    }

    /// Advances every lane by one RK4 step, each with its pulse level at the step's start.
    #[inline(always)]
    pub fn step(&mut self) {
        let high = self.timing.is_high(self.steps);
        let level = |a: L| if high { a } else { a.splat(0.0) };
        let (v, q) =
            self.neurons
                .hip
                .step(self.v.hip, self.q.hip, level(self.amplitude.hip), self.dt);
        (self.v.hip, self.q.hip) = (v, q);
        let (v, q) = self.neurons.knee.step(
            self.v.knee,
            self.q.knee,
            level(self.amplitude.knee),
            self.dt,
        );
        (self.v.knee, self.q.knee) = (v, q);
        self.steps += 1;
    }

    /// The commanded angles `V` (rad) per lane.
    #[inline(always)]
    pub fn output(&self) -> HipKnee<L> {
        self.v
    }

    /// The slow currents `q` per lane.
    #[inline(always)]
    pub fn slow_current(&self) -> HipKnee<L> {
        self.q
    }

    /// Steps taken since rest.
    pub fn steps(&self) -> u64 {
        self.steps
    }
}
