//! The oscillators of one leg, one per [`Joint`] (a hip CPG and a knee CPG) sharing one
//! pulse timing.

use lanes::Lane;

use joints::{Joint, Joints};

use crate::neuron::{NeuronLanes, NeuronState, RowatSelverston};
use crate::pulse::PulseTrain;

/// The CPGs of one leg, one per joint (hip and knee), each driven by its own pulse train; both trains share
/// one timing. Its outputs `V` are the commanded joint angles (rad).
///
/// ```
/// use cpg::{Joints, LegCpg, PulseTrain, RowatSelverston};
/// let cell = RowatSelverston::new(0.5, 1.0, 0.1, 2.0, 5.0)?;
/// let timing = PulseTrain::from_seconds(0.0, 1.0, 0.1, 1e-3)?;
/// let mut cpg = LegCpg::new(
///     Joints { hip: cell, knee: cell },
///     Joints { hip: timing.with_amplitude(0.4), knee: timing.with_amplitude(0.9) },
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
    neurons: Joints<RowatSelverston>,
    pulses: Joints<PulseTrain>,
    state: Joints<NeuronState>,
    dt: f64,
    steps: u64,
}

impl LegCpg {
    /// Two CPGs at rest (`V = q = 0`) stepping by `dt` seconds.
    pub fn new(neurons: Joints<RowatSelverston>, pulses: Joints<PulseTrain>, dt: f64) -> Self {
        Self {
            neurons,
            pulses,
            state: Joints::default(),
            dt,
            steps: 0,
        }
    }

    /// Advances both neurons by one RK4 step, each with its pulse level at the step's start.
    #[inline(always)]
    pub fn step(&mut self) {
        let k = self.steps;
        for j in Joint::ALL {
            self.state[j] = self.neurons[j].step(self.state[j], self.pulses[j].level(k), self.dt);
        }
        self.steps += 1;
    }

    /// The commanded angles `V` (rad).
    #[inline(always)]
    pub fn output(&self) -> Joints<f64> {
        self.state.map(|s| s.v)
    }

    /// Both neuron states.
    #[inline(always)]
    pub fn state(&self) -> Joints<NeuronState> {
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
    pub fn neurons(&self) -> &Joints<RowatSelverston> {
        &self.neurons
    }

    /// The pulse trains.
    pub fn pulses(&self) -> &Joints<PulseTrain> {
        &self.pulses
    }
}

/// [`LegCpg`]s stepped together, one per lane of `L`, sharing one pulse timing (the
/// simulator's settings) with per-lane amplitudes.
///
/// Stepping it gives lane by lane the same bits as stepping each [`LegCpg`] alone.
///
/// ```
/// use cpg::{Joints, LegCpg, LegCpgLanes, PulseTrain, RowatSelverston};
/// use lanes::{Lane, Lanes};
/// let timing = PulseTrain::from_seconds(0.0, 1.0, 0.1, 1e-3)?;
/// let leg = |a: f64, tau_m: f64| -> Result<LegCpg, cpg::ParamError> {
///     let cell = RowatSelverston::new(0.5, 1.0, tau_m, 2.0, 5.0)?;
///     let pulse = timing.with_amplitude(a);
///     Ok(LegCpg::new(Joints { hip: cell, knee: cell }, Joints { hip: pulse, knee: pulse }, 1e-3))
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
    neurons: Joints<NeuronLanes<L>>,
    amplitude: Joints<L>,
    timing: PulseTrain,
    v: Joints<L>,
    q: Joints<L>,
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
                && c.pulses.iter().all(|(_, p)| same_timing(p))
        });
        if !shared {
            return None;
        }
        let last = cpgs.len() - 1;
        let cpg = |i: usize| &cpgs[i.min(last)];
        let lanes = |f: &dyn Fn(&LegCpg, Joint) -> f64| {
            Joints::from_fn(|j| L::from_fn(token, |i| f(cpg(i), j)))
        };
        Some(Self {
            neurons: Joints::from_fn(|j| NeuronLanes::from_fn(token, |i| cpg(i).neurons[j])),
            amplitude: lanes(&|c, j| c.pulses[j].amplitude()),
            timing,
            v: lanes(&|c, j| c.state[j].v),
            q: lanes(&|c, j| c.state[j].q),
            dt: first.dt,
            steps: first.steps,
        })
    }

    /// Advances every lane by one RK4 step, each with its pulse level at the step's start.
    #[inline(always)]
    pub fn step(&mut self) {
        let high = self.timing.is_high(self.steps);
        let level = |a: L| if high { a } else { a.splat(0.0) };
        for j in Joint::ALL {
            let (v, q) =
                self.neurons[j].step(self.v[j], self.q[j], level(self.amplitude[j]), self.dt);
            (self.v[j], self.q[j]) = (v, q);
        }
        self.steps += 1;
    }

    /// The commanded angles `V` (rad) per lane.
    #[inline(always)]
    pub fn output(&self) -> Joints<L> {
        self.v
    }

    /// The slow currents `q` per lane.
    #[inline(always)]
    pub fn slow_current(&self) -> Joints<L> {
        self.q
    }

    /// Steps taken since rest.
    pub fn steps(&self) -> u64 {
        self.steps
    }
}
