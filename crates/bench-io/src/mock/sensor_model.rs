//! The mock bench's sensors: the Sharp IR sees the body along the rail, the FSRs feel the
//! foot's load, both with seeded noise and then the calibration's ADC.
//!
//! - **IR** (section 3.1 of the bench-hardware guide): the sensor measures once every
//!   38.3 ms and holds its output in between. Each measurement is the calibration's power
//!   fit at the true distance (also outside 10–80 cm, where the host will refuse it), plus
//!   Gaussian noise (σ = 15 mV by default) and, with a small probability, a high outlier (a
//!   read taken during the LED pulse), then quantised by the ADC.
//! - **FSR** (section 3.2): the load on the foot is split between the two FSRs; each part
//!   has a fixed gain error (±6 % part to part, drawn once from the seed) and ±2 % noise per
//!   reading, then the calibration's FSR curve; below the actuation force the divider reads
//!   0 V. The load is the dynamic plant's contact normal force ([`SensorModel::read_load`]),
//!   or with the kinematic plant the body's weight in stance and 0 in flight
//!   ([`SensorModel::read`]). A two-leg bench's second foot has two FSRs of its own
//!   ([`SensorModel::with_second_foot`], [`SensorModel::read_feet`]).
//!
//! Every random number comes from one ChaCha8 stream seeded by the caller, so a seed and a
//! sequence of calls give the same readings on every machine.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::calibration::Calibration;
use crate::sensors::{FOOT_SENSORS, RawSensors};

/// The sensor models' parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorParams {
    /// How often the IR sensor measures (s). Default 0.0383 (data sheet: 38.3 ± 9.6 ms).
    pub ir_period_s: f64,
    /// The IR output's noise (V, standard deviation). Default 0.015.
    pub ir_noise_v: f64,
    /// The chance of an outlier per IR measurement. Default 0.01.
    pub ir_outlier_probability: f64,
    /// The largest outlier (V, added; uniform from 0). Default 0.3.
    pub ir_outlier_v: f64,
    /// The load on the foot in stance (N) with the kinematic plant, the body's weight on the
    /// rail. Default 4.0. (The dynamic plant reads its contact force instead.)
    pub stance_force_n: f64,
    /// The FSRs' part-to-part gain spread (fraction, uniform ±). Default 0.06.
    pub fsr_gain_spread: f64,
    /// The FSRs' reading-to-reading noise (fraction, standard deviation). Default 0.02.
    pub fsr_noise: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            ir_period_s: 0.0383,
            ir_noise_v: 0.015,
            ir_outlier_probability: 0.01,
            ir_outlier_v: 0.3,
            stance_force_n: 4.0,
            fsr_gain_spread: 0.06,
            fsr_noise: 0.02,
        }
    }
}

impl SensorParams {
    /// No noise, no outliers, no gain error: readings are the curves quantised by the ADC.
    pub fn noiseless() -> Self {
        Self {
            ir_noise_v: 0.0,
            ir_outlier_probability: 0.0,
            fsr_gain_spread: 0.0,
            fsr_noise: 0.0,
            ..Self::default()
        }
    }
}

/// The sensors' state: the IR's held reading, the FSR gains, the random stream.
#[derive(Debug, Clone)]
pub struct SensorModel {
    params: SensorParams,
    rng: ChaCha8Rng,
    fsr_gain: [f64; FOOT_SENSORS],
    /// A two-leg bench's second foot's FSR gains.
    second_gain: Option<[f64; FOOT_SENSORS]>,
    ir_counts: u16,
    to_ir_update: f64,
    ir_updates: u64,
    stuck: bool,
}

/// A standard normal number (Box–Muller with `libm`, so every platform gives the same bits).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    let r = libm::sqrt(-2.0 * libm::log(1.0 - u1));
    r * libm::cos(core::f64::consts::TAU * u2)
}

impl SensorModel {
    /// Sensors with `params`, their randomness from `seed`.
    pub fn new(params: SensorParams, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut fsr_gain = [1.0; FOOT_SENSORS];
        for g in &mut fsr_gain {
            let u: f64 = rng.random::<f64>();
            *g = 1.0 + params.fsr_gain_spread * (2.0 * u - 1.0);
        }
        let phase: f64 = rng.random::<f64>();
        Self {
            params,
            rng,
            fsr_gain,
            second_gain: None,
            ir_counts: 0,
            to_ir_update: 0.0,
            ir_updates: 0,
            stuck: false,
        }
        .with_phase(phase)
    }

    fn with_phase(mut self, phase: f64) -> Self {
        self.to_ir_update = phase * self.params.ir_period_s;
        self
    }

    /// The same sensors with a second foot's two FSRs (a two-leg bench), their gain errors
    /// drawn next from the stream (the first foot's and the IR's draws are unchanged).
    #[must_use]
    pub fn with_second_foot(mut self) -> Self {
        let mut gains = [1.0; FOOT_SENSORS];
        for g in &mut gains {
            let u: f64 = self.rng.random::<f64>();
            *g = 1.0 + self.params.fsr_gain_spread * (2.0 * u - 1.0);
        }
        self.second_gain = Some(gains);
        self
    }

    /// The parameters.
    pub fn params(&self) -> &SensorParams {
        &self.params
    }

    /// Freezes (or releases) the IR reading, as a failed sensor or a broken wire would.
    pub fn set_proximity_stuck(&mut self, stuck: bool) {
        self.stuck = stuck;
    }

    /// How many IR measurements have been taken.
    pub fn ir_updates(&self) -> u64 {
        self.ir_updates
    }

    /// A fresh IR measurement of the body at `x_b`.
    fn measure_ir(&mut self, cal: &Calibration, x_b: f64) -> u16 {
        let distance_cm = cal.rail.distance_m(x_b) * 100.0;
        let c = &cal.proximity;
        // The fit outside its range too: the real sensor gives *some* voltage there.
        let clean = if distance_cm > 0.0 {
            libm::pow(distance_cm / c.coefficient, 1.0 / c.exponent)
        } else {
            c.volts_range().1
        };
        let p = self.params;
        let mut v = clean + p.ir_noise_v * normal(&mut self.rng);
        if p.ir_outlier_probability > 0.0 && self.rng.random::<f64>() < p.ir_outlier_probability {
            v += p.ir_outlier_v * self.rng.random::<f64>();
        }
        cal.adc.counts(v.max(0.0)).unwrap_or(0)
    }

    /// Advances the IR's sample-and-hold by `h` seconds with the body at `x_b`.
    pub fn step(&mut self, h: f64, cal: &Calibration, x_b: f64) {
        if self.ir_updates == 0 {
            // Power-on: the first measurement is there from the start.
            self.ir_counts = self.measure_ir(cal, x_b);
            self.ir_updates = 1;
        }
        self.to_ir_update -= h;
        if self.to_ir_update <= 0.0 {
            let period = self.params.ir_period_s.max(1e-4);
            while self.to_ir_update <= 0.0 {
                self.to_ir_update += period;
            }
            let counts = self.measure_ir(cal, x_b);
            if !self.stuck {
                self.ir_counts = counts;
            }
            self.ir_updates = self.ir_updates.saturating_add(1);
        }
    }

    /// The ADC counts of every sensor now, with the foot `stance` or not: in stance the
    /// foot carries `stance_force_n` ([`read_load`](Self::read_load) with that load, or 0).
    pub fn read(&mut self, cal: &Calibration, stance: bool) -> RawSensors {
        let load = if stance {
            self.params.stance_force_n
        } else {
            0.0
        };
        self.read_load(cal, load)
    }

    /// The ADC counts of every sensor now, with `load_n` newtons pressing the foot on the
    /// ground (split between the FSRs, each with its gain error and fresh noise, through the
    /// calibration's FSR curve; a load that is not positive and finite reads 0 V). The IR
    /// gives its held measurement.
    pub fn read_load(&mut self, cal: &Calibration, load_n: f64) -> RawSensors {
        let foot_counts = self.foot_counts(cal, load_n, self.fsr_gain);
        RawSensors {
            proximity_counts: self.ir_counts,
            foot_counts,
        }
    }

    /// [`read_load`](Self::read_load) of a two-leg bench: the IR and the first foot under
    /// `loads_n[0]`, then the second foot (its own FSRs, gains and noise) under `loads_n[1]`.
    /// Without [`with_second_foot`](Self::with_second_foot) the second foot's gains are 1.
    pub fn read_feet(
        &mut self,
        cal: &Calibration,
        loads_n: [f64; 2],
    ) -> (RawSensors, [u16; FOOT_SENSORS]) {
        let [first, second] = loads_n;
        let raw = self.read_load(cal, first);
        let gains = self.second_gain.unwrap_or([1.0; FOOT_SENSORS]);
        (raw, self.foot_counts(cal, second, gains))
    }

    /// One foot's FSR counts under `load_n` (split between its FSRs).
    fn foot_counts(
        &mut self,
        cal: &Calibration,
        load_n: f64,
        gains: [f64; FOOT_SENSORS],
    ) -> [u16; FOOT_SENSORS] {
        let mut foot_counts = [0u16; FOOT_SENSORS];
        let share = if load_n.is_finite() && load_n > 0.0 {
            load_n / FOOT_SENSORS as f64
        } else {
            0.0
        };
        for (counts, gain) in foot_counts.iter_mut().zip(gains) {
            let noise = 1.0 + self.params.fsr_noise * normal(&mut self.rng);
            let force = if share > 0.0 {
                (share * gain * noise).max(0.0)
            } else {
                0.0
            };
            *counts = cal.fsr_counts(force).unwrap_or(0);
        }
        foot_counts
    }
}
