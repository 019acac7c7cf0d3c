//! A trial as a session's trials run it (the same controller: approach in the air, the walk's
//! rate and joint limits, the edge stop at the IR window, the brake, the score), on the mock
//! bench in simulated time: what a gait is predicted to do in a trial on a bench the model
//! describes. `adapt`'s prior and `transfer`'s evolutions score gaits with it, so what they
//! predict is on the trial's footing, not a rollout's from the model's start pose.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::AtomicU32;

use bench_io::controller::ControllerConfig;
use bench_io::mock::{MockBench, MockConfig};
use gait::{Costs, Genome};

use super::trial_controller;
use super::{Note, Outcome, Rig, Scoring, TrialError, TrialsSetup, drive_scored, genome_of};

/// Mock trials of `setup`'s gaits: see the module's docs.
#[derive(Debug)]
pub struct MockTrial {
    setup: TrialsSetup,
    config: ControllerConfig,
    sim: gait::Simulator,
    scoring: Scoring,
    base: Genome,
}

impl MockTrial {
    /// Mock trials as `setup`'s run: its calibration, protocol, rate, duration and the mock's
    /// noise from its seed.
    ///
    /// # Errors
    /// A set-up the controller refuses, or a base gait whose settings do not simulate.
    pub fn new(setup: &TrialsSetup) -> Result<Self, TrialError> {
        let config = setup.controller_config()?;
        let settings = setup.base.settings;
        let sim = gait::Simulator::new(settings)
            .map_err(|e| TrialError::Invalid(format!("the base gait's settings: {e}")))?;
        Ok(Self {
            setup: setup.clone(),
            config,
            scoring: Scoring::of(&settings, &sim),
            sim,
            base: setup.base.genome,
        })
    }

    /// Checks that the mock takes `bench` (to fail once, naming the cause, rather than once
    /// per gait).
    ///
    /// # Errors
    /// [`TrialError::Invalid`] with the mock's reason.
    pub fn check(&self, bench: dynamics::Bench) -> Result<(), TrialError> {
        MockBench::new(self.setup.calibration, self.mock(bench))
            .map(|_| ())
            .map_err(|e| TrialError::Invalid(format!("the mock bench: {e}")))
    }

    fn mock(&self, bench: dynamics::Bench) -> MockConfig {
        MockConfig::for_protocol(self.setup.protocol, self.setup.seed).with_dynamics(bench)
    }

    /// A trial of `genes` (on the base gait's kind of CPG) on a mock of `bench`, from the
    /// mock's start; `None` where the CPGs or the mock refuse it.
    pub fn run(&self, genes: &[f64], bench: dynamics::Bench) -> Option<Outcome> {
        let cpg = genome_of(&self.base, genes).and_then(|g| self.sim.cpg(&g).ok())?;
        let mut device = MockBench::new(self.setup.calibration, self.mock(bench)).ok()?;
        let rig = Rig {
            device_name: "mock".into(),
            calibration: self.setup.calibration,
            protocol: self.setup.protocol,
            rate_hz: self.setup.rate_hz,
            interrupts: Arc::new(AtomicU32::new(0)),
            simulated: true,
        };
        let leg = self.setup.base.settings.leg;
        let ctrl = trial_controller(self.setup.calibration, self.config, cpg, &leg, 0.0);
        let mut ignore = |_: Note| {};
        drive_scored(
            &mut device,
            &rig,
            ctrl,
            None,
            BTreeMap::new(),
            self.scoring,
            &mut ignore,
        )
        .ok()
    }

    /// The costs of a completed trial of `genes` on `bench` (`None`: it failed or faulted).
    pub fn costs(&self, genes: &[f64], bench: dynamics::Bench) -> Option<Costs> {
        match self.run(genes, bench)? {
            Outcome {
                costs: Some(c),
                fault: None,
                ..
            } => Some(c),
            _ => None,
        }
    }
}
