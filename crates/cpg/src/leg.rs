//! The oscillators of one leg, one per [`Joint`] (a hip CPG and a knee CPG, of any
//! [`CpgKind`]) sharing one pulse timing.

use lanes::Lane;

use joints::{Joint, Joints};

use crate::feedback::{CONTACT_LOAD, Feedback, FeedbackError, GainLanes, Senses};
use crate::neuron::{NeuronInput, NeuronState, RowatSelverston};
use crate::oscillator::{CpgKind, Oscillator, OscillatorBatch, RowatSelverstonBatch};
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
    oscillators: Joints<Oscillator>,
    pulses: Joints<PulseTrain>,
    dt: f64,
    steps: u64,
    feedback: Feedback,
    /// The pulse trains' step: `steps` until a phase reset moves it.
    pulse_step: u64,
    /// Whether the foot was in contact at the last fed step.
    contact: bool,
}

impl LegCpg {
    /// Two Rowat-Selverston CPGs at rest (`V = q = 0`) stepping by `dt` seconds.
    pub fn new(neurons: Joints<RowatSelverston>, pulses: Joints<PulseTrain>, dt: f64) -> Self {
        Self::from_oscillators(neurons.map(Oscillator::from), pulses, dt)
    }

    /// Two CPGs of any kind, in the states they hold, stepping by `dt` seconds.
    pub fn from_oscillators(
        oscillators: Joints<Oscillator>,
        pulses: Joints<PulseTrain>,
        dt: f64,
    ) -> Self {
        Self {
            oscillators,
            pulses,
            dt,
            steps: 0,
            feedback: Feedback::NONE,
            pulse_step: 0,
            contact: false,
        }
    }

    /// The same CPGs with sensory feedback (see [`Feedback`]); step them with
    /// [`step_fed`](Self::step_fed).
    ///
    /// # Errors
    /// A gain that is not finite or out of range ([`Feedback::validate`]).
    pub fn with_feedback(self, feedback: Feedback) -> Result<Self, FeedbackError> {
        feedback.validate()?;
        Ok(Self { feedback, ..self })
    }

    /// The feedback ([`Feedback::NONE`] for open-loop CPGs).
    pub fn feedback(&self) -> &Feedback {
        &self.feedback
    }

    /// Whether the CPGs have any feedback (else [`step`](Self::step) is all they need).
    pub fn has_feedback(&self) -> bool {
        !self.feedback.is_none()
    }

    /// Advances both neurons by one RK4 step, each with its pulse level at the step's start:
    /// open loop, the feedback (if any) ignored.
    #[inline(always)]
    pub fn step(&mut self) {
        let k = self.pulse_step;
        for j in Joint::ALL {
            self.oscillators[j].step(self.pulses[j].level(k), self.dt);
        }
        self.steps += 1;
        self.pulse_step += 1;
    }

    /// Advances both neurons by one RK4 step with the feedback of what the leg sensed before
    /// it (see [`Feedback`]): at a touchdown the pulse phase resets first, then each joint's
    /// current is its gated pulse, load and stretch terms. With no feedback it is
    /// [`step`](Self::step), bit for bit.
    ///
    /// ```
    /// use cpg::{Feedback, JointFeedback, Joints, LegCpg, PulseTrain, RowatSelverston, Senses};
    /// let cell = RowatSelverston::new(0.5, 1.0, 0.1, 2.0, 5.0)?;
    /// let timing = PulseTrain::from_seconds(0.8, 1.0, 0.1, 1e-3)?;
    /// let open = LegCpg::new(Joints { hip: cell, knee: cell }, Joints { hip: timing, knee: timing }, 1e-3);
    /// let gate = JointFeedback { gate: 1.0, ..JointFeedback::NONE };
    /// let mut gated = open.with_feedback(Feedback { joints: Joints { hip: gate, knee: gate }, reset: None })?;
    /// // In flight a fully gated pulse does not pass: the neurons stay at rest.
    /// gated.step_fed(&Senses::NONE);
    /// assert_eq!(gated.output().hip, 0.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[inline(always)]
    pub fn step_fed(&mut self, senses: &Senses<f64>) {
        let contact = senses.load > CONTACT_LOAD;
        // The reset phase in steps is worked out only at a touchdown.
        if contact
            && !self.contact
            && let Some(at) = self.feedback.reset_steps(self.pulses.hip.period_steps())
        {
            self.pulse_step = at;
        }
        self.contact = contact;
        let sign = if contact { 1.0 } else { -1.0 };
        let k = self.pulse_step;
        for j in Joint::ALL {
            let gains = GainLanes::<f64>::from_fn((), |_| self.feedback.joints[j]);
            let input = NeuronInput {
                i_inj: gains.current(self.pulses[j].level(k), sign, senses),
                stretch: gains.stretch,
                theta: senses.angles[j],
                slow_in: gains.slow * senses.load,
            };
            self.oscillators[j].step_fed(&input, self.dt);
        }
        self.steps += 1;
        self.pulse_step += 1;
    }

    /// [`step`](Self::step) with `coupling` added to each joint's injected current: the
    /// synaptic input from another leg's neurons (`w V_other`, computed by the caller from
    /// the other leg's state before this step).
    #[inline(always)]
    pub fn step_coupled(&mut self, coupling: Joints<f64>) {
        let k = self.pulse_step;
        for j in Joint::ALL {
            self.oscillators[j].step(self.pulses[j].level(k) + coupling[j], self.dt);
        }
        self.steps += 1;
        self.pulse_step += 1;
    }

    /// [`step_fed`](Self::step_fed) with `coupling` added to each joint's injected current
    /// after the feedback's terms (the gate acts on the pulse only).
    #[inline(always)]
    pub fn step_fed_coupled(&mut self, senses: &Senses<f64>, coupling: Joints<f64>) {
        let contact = senses.load > CONTACT_LOAD;
        if contact
            && !self.contact
            && let Some(at) = self.feedback.reset_steps(self.pulses.hip.period_steps())
        {
            self.pulse_step = at;
        }
        self.contact = contact;
        let sign = if contact { 1.0 } else { -1.0 };
        let k = self.pulse_step;
        for j in Joint::ALL {
            let gains = GainLanes::<f64>::from_fn((), |_| self.feedback.joints[j]);
            let input = NeuronInput {
                i_inj: gains.current(self.pulses[j].level(k), sign, senses) + coupling[j],
                stretch: gains.stretch,
                theta: senses.angles[j],
                slow_in: gains.slow * senses.load,
            };
            self.oscillators[j].step_fed(&input, self.dt);
        }
        self.steps += 1;
        self.pulse_step += 1;
    }

    /// Steps two legs' CPGs together, each neuron getting `w V` of the other leg's neuron of
    /// its joint (both outputs taken before the step), open loop or, with `senses` (each
    /// leg's, sensed before the step), with feedback. What the simulator's two-leg walker and
    /// the bench's two-leg controller both step.
    ///
    /// ```
    /// use cpg::{Joints, LegCpg, PulseTrain, RowatSelverston};
    /// let cell = RowatSelverston::new(0.5, 1.0, 0.1, 2.0, 5.0)?;
    /// let timing = PulseTrain::from_seconds(0.4, 1.0, 0.1, 1e-3)?;
    /// let front = LegCpg::new(Joints { hip: cell, knee: cell }, Joints { hip: timing, knee: timing }, 1e-3);
    /// let (mut a, mut b) = (front, front.with_pulse_lag(500));
    /// LegCpg::step_pair(&mut a, &mut b, 0.0, None);
    /// assert!(a.output().hip > 0.0 && b.output().hip == 0.0); // b's first pulse is 0.5 s later
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[inline(always)]
    pub fn step_pair(a: &mut Self, b: &mut Self, w: f64, senses: Option<[&Senses<f64>; 2]>) {
        let (va, vb) = (a.output(), b.output());
        let (into_a, into_b) = (vb.map(|v| w * v), va.map(|v| w * v));
        match senses {
            Some([sa, sb]) => {
                a.step_fed_coupled(sa, into_a);
                b.step_fed_coupled(sb, into_b);
            }
            None => {
                a.step_coupled(into_a);
                b.step_coupled(into_b);
            }
        }
    }

    /// The same CPGs with their pulse trains started `lag` steps late: the train's step is
    /// `period − lag` at rest, so the first pulse comes `lag` steps after the unlagged one's
    /// (the second leg's phase offset).
    #[must_use]
    pub fn with_pulse_lag(self, lag: u64) -> Self {
        let period = self.pulses.hip.period_steps().max(1);
        let lag = lag % period;
        let pulse_step = if lag == 0 { 0 } else { period - lag };
        Self { pulse_step, ..self }
    }

    /// The commanded angles `V` (rad).
    #[inline(always)]
    pub fn output(&self) -> Joints<f64> {
        self.oscillators.map(|o| o.output())
    }

    /// Both oscillators' states as traces record them ([`Oscillator::trace_state`]).
    #[inline(always)]
    pub fn state(&self) -> Joints<NeuronState> {
        self.oscillators.map(|o| o.trace_state())
    }

    /// Whether both oscillators' states are finite.
    #[inline(always)]
    pub fn is_finite(&self) -> bool {
        self.oscillators.hip.is_finite() & self.oscillators.knee.is_finite()
    }

    /// The oscillators' kind (the hip's; a genome gives both joints one kind).
    pub fn kind(&self) -> CpgKind {
        self.oscillators.hip.kind()
    }

    /// Steps taken since rest.
    #[inline]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The pulse trains' step count: [`steps`](Self::steps) until a phase reset sets it.
    #[inline]
    pub fn pulse_step(&self) -> u64 {
        self.pulse_step
    }

    /// The time step (s).
    #[inline]
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The oscillators, in their current states.
    pub fn oscillators(&self) -> &Joints<Oscillator> {
        &self.oscillators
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
pub struct LegCpgLanes<L: Lane, O = RowatSelverstonBatch<L>> {
    oscillators: Joints<O>,
    amplitude: Joints<L>,
    timing: PulseTrain,
    dt: f64,
    steps: u64,
    gains: Joints<GainLanes<L>>,
    /// The reset phase in steps, or −1: no reset.
    reset: L,
    /// The pulse trains' step within the period, per lane.
    phase: L,
    contact: L::Mask,
}

impl<L: Lane, O: OscillatorBatch<L>> LegCpgLanes<L, O> {
    /// Lane `i` is `cpgs[i]`, in its current state and with its feedback; lanes past the end
    /// of `cpgs` repeat its last one. `None` if `cpgs` is empty, or unless all of them share
    /// one `dt`, one step count and one pulse timing (period and width, both joints), and
    /// every oscillator is of `O`'s kind; the amplitudes, the parameters, the feedback and the
    /// pulse phases may differ.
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
        let lane = |f: &dyn Fn(&LegCpg) -> f64| L::from_fn(token, |i| f(cpg(i)));
        let joint = |j: Joint| O::gather(token, |i| cpg(i).oscillators[j]);
        let oscillators = Joints {
            hip: joint(Joint::Hip)?,
            knee: joint(Joint::Knee)?,
        };
        let period = timing.period_steps();
        let reset = lane(&|c| c.feedback.reset_steps(period).map_or(-1.0, |s| s as f64));
        let contact = lane(&|c| if c.contact { 1.0 } else { 0.0 });
        Some(Self {
            oscillators,
            amplitude: Joints::from_fn(|j| L::from_fn(token, |i| cpg(i).pulses[j].amplitude())),
            timing,
            dt: first.dt,
            steps: first.steps,
            gains: Joints::from_fn(|j| GainLanes::from_fn(token, |i| cpg(i).feedback.joints[j])),
            reset,
            phase: lane(&|c| (c.pulse_step % period) as f64),
            contact: contact.gt(contact.splat(0.5)),
        })
    }

    /// Advances every lane by one RK4 step with the feedback of what it sensed: lane for lane
    /// the same bits as [`LegCpg::step_fed`].
    #[inline(always)]
    pub fn step_fed(&mut self, senses: &Senses<L>) {
        self.step_fed_with(senses, None);
    }

    /// [`step_fed`](Self::step_fed) with `coupling` added to each joint's injected current
    /// after the feedback's terms: lane for lane the same bits as
    /// [`LegCpg::step_fed_coupled`].
    #[inline(always)]
    pub fn step_fed_coupled(&mut self, senses: &Senses<L>, coupling: Joints<L>) {
        self.step_fed_with(senses, Some(coupling));
    }

    #[inline(always)]
    fn step_fed_with(&mut self, senses: &Senses<L>, coupling: Option<Joints<L>>) {
        let load = senses.load;
        let zero = load.splat(0.0);
        let contact = load.gt(load.splat(CONTACT_LOAD));
        let touchdown = contact & !self.contact & self.reset.ge(zero);
        self.phase = L::select(touchdown, self.reset, self.phase);
        self.contact = contact;
        let sign = L::select(contact, load.splat(1.0), load.splat(-1.0));
        let high = self.phase.lt(load.splat(self.timing.width_steps() as f64));
        for j in Joint::ALL {
            let gains = &self.gains[j];
            let level = L::select(high, self.amplitude[j], zero);
            let current = gains.current(level, sign, senses);
            let input = NeuronInput {
                i_inj: match coupling {
                    Some(c) => current + c[j],
                    None => current,
                },
                stretch: gains.stretch,
                theta: senses.angles[j],
                slow_in: gains.slow * load,
            };
            self.oscillators[j].step_fed(&input, self.dt);
        }
        self.steps += 1;
        let period = load.splat(self.timing.period_steps() as f64);
        let next = self.phase + 1.0;
        self.phase = L::select(next.ge(period), next - period, next);
    }

    /// Advances every lane by one RK4 step open loop, with `coupling` added to each joint's
    /// pulse (the synaptic input from another leg's neurons), each lane at its own pulse
    /// phase (a second leg's pulses lag): lane for lane the same bits as
    /// [`LegCpg::step_coupled`].
    #[inline(always)]
    pub fn step_coupled(&mut self, coupling: Joints<L>) {
        let zero = self.phase.splat(0.0);
        let high = self.phase.lt(zero.splat(self.timing.width_steps() as f64));
        for j in Joint::ALL {
            let level = L::select(high, self.amplitude[j], zero);
            self.oscillators[j].step(level + coupling[j], self.dt);
        }
        self.steps += 1;
        let period = zero.splat(self.timing.period_steps() as f64);
        let next = self.phase + 1.0;
        self.phase = L::select(next.ge(period), next - period, next);
    }

    /// Advances every lane by one RK4 step, each with its pulse level at the step's start.
    #[inline(always)]
    pub fn step(&mut self) {
        // Open loop: every lane's pulse phase is the step count (no resets).
        let high = self.timing.is_high(self.steps);
        let level = |a: L| if high { a } else { a.splat(0.0) };
        for j in Joint::ALL {
            self.oscillators[j].step(level(self.amplitude[j]), self.dt);
        }
        self.steps += 1;
    }

    /// The commanded angles (rad) per lane: [`LegCpg::output`].
    #[inline(always)]
    pub fn output(&self) -> Joints<L> {
        Joints::from_fn(|j| self.oscillators[j].output())
    }

    /// The second state variables the traces record per lane ([`LegCpg::state`]'s `q`: the
    /// slow currents of Rowat-Selverston neurons).
    #[inline(always)]
    pub fn trace_q(&self) -> Joints<L> {
        Joints::from_fn(|j| self.oscillators[j].trace_q())
    }

    /// Per lane, whether the outputs, the traced states and every state variable are finite:
    /// the test [`LegCpg`]'s rollout stops at.
    #[inline(always)]
    pub fn is_finite(&self) -> L::Mask {
        let (v, q) = (self.output(), self.trace_q());
        (v.hip + q.hip + v.knee + q.knee).is_finite()
            & self.oscillators.hip.is_finite()
            & self.oscillators.knee.is_finite()
    }

    /// Steps taken since rest.
    pub fn steps(&self) -> u64 {
        self.steps
    }
}
