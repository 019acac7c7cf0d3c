//! One position servo as the mock bench sees it: the command is latched once per frame, small
//! changes fall in a deadband, the output slews at a bounded rate and then lags behind with a
//! first-order time constant (section 4 of the bench-hardware guide).
//!
//! ```text
//! command ──► frame latch (T_f) ──► deadband (db) ──► slew limit (ω_max) ──► lag (τ) ──► angle
//! ```
//!
//! The model works on the joint's model angle (rad) and is stepped with a fixed `h` by
//! [`MockBench`](super::MockBench) on its kinematic plant ([`Plant::Kinematic`](super::Plant));
//! the dynamic plant's servos are the kinetic model's own. A released servo (torque off) holds
//! its angle: the kinematic plant has no gravity, so a limp leg stays where it was.

/// The parameters of one servo.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoParams {
    /// The frame period (s): a new command is seen only at frame boundaries. 0 takes every
    /// command at once (a Dynamixel's goal position register).
    pub frame_s: f64,
    /// Command changes smaller than this (rad) are ignored.
    pub deadband_rad: f64,
    /// The fastest the output can turn (rad/s).
    pub max_rate_rad_s: f64,
    /// The first-order lag's time constant (s); 0 for none.
    pub lag_s: f64,
}

impl ServoParams {
    /// An SG90-class hobby servo on a 50 Hz frame: 20 ms latch, 5 µs deadband (≈ 0.0085 rad
    /// at the Servo library's 590.8 µs/rad), 10.5 rad/s no-load slew (0.1 s/60° at 6 V) and a
    /// 20 ms lag (the guide's 10–30 ms, to be identified on the bench).
    pub const HOBBY: Self = Self {
        frame_s: 0.020,
        deadband_rad: 5.0 / 590.7831,
        max_rate_rad_s: 10.5,
        lag_s: 0.020,
    };

    /// A Dynamixel XL430-W250 in position mode: goals apply at once (its internal loop runs
    /// far above any host rate), a deadband of one tick (2π/4096 rad), a 6.0 rad/s slew (the
    /// data sheet's 57 rpm no-load at 11.1 V) and a 10 ms lag.
    pub const DYNAMIXEL: Self = Self {
        frame_s: 0.0,
        deadband_rad: core::f64::consts::TAU / 4096.0,
        max_rate_rad_s: 6.0,
        lag_s: 0.010,
    };
}

/// The state of one servo.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoModel {
    params: ServoParams,
    min_rad: f64,
    max_rad: f64,
    /// The last command received (rad).
    command: f64,
    /// The command latched at the last frame boundary.
    latched: f64,
    /// The set point after the deadband.
    held: f64,
    /// The slew-limited set point.
    slewed: f64,
    /// The output angle.
    angle: f64,
    /// Time to the next frame boundary (s).
    to_frame: f64,
    torque: bool,
}

impl ServoModel {
    /// A servo resting at `angle` (rad) with torque off, its end stops at `min_rad..=max_rad`,
    /// and its first frame boundary `phase_s` from now (the frame phase is random on a real
    /// bench; the mock draws it from its seed).
    pub fn new(params: ServoParams, angle: f64, min_rad: f64, max_rad: f64, phase_s: f64) -> Self {
        let angle = if angle.is_finite() { angle } else { 0.0 };
        Self {
            params,
            min_rad,
            max_rad,
            command: angle,
            latched: angle,
            held: angle,
            slewed: angle,
            angle,
            to_frame: phase_s.max(0.0),
            torque: false,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &ServoParams {
        &self.params
    }

    /// Sets the command (rad); non-finite commands are ignored, others clamped to the end
    /// stops.
    pub fn command(&mut self, angle: f64) {
        if angle.is_finite() {
            self.command = angle.clamp(self.min_rad, self.max_rad);
        }
    }

    /// The last command (rad).
    pub fn commanded(&self) -> f64 {
        self.command
    }

    /// Turns holding torque on or off. Turning it on starts from where the output is.
    pub fn set_torque(&mut self, on: bool) {
        if on && !self.torque {
            self.slewed = self.angle;
        }
        self.torque = on;
    }

    /// Whether torque is on.
    pub fn torque(&self) -> bool {
        self.torque
    }

    /// The output angle (rad).
    pub fn angle(&self) -> f64 {
        self.angle
    }

    /// Advances the servo by `h` seconds.
    pub fn step(&mut self, h: f64) {
        if !(h.is_finite() && h > 0.0) {
            return;
        }
        let p = self.params;
        // 1. Frame latch: the pulse is sampled at frame boundaries only.
        if p.frame_s > 0.0 {
            self.to_frame -= h;
            if self.to_frame <= 0.0 {
                self.latched = self.command;
                // Next boundary (several frames may pass in one long step).
                while self.to_frame <= 0.0 {
                    self.to_frame += p.frame_s;
                }
            }
        } else {
            self.latched = self.command;
        }
        if !self.torque {
            return;
        }
        // 2. Deadband.
        if (self.latched - self.held).abs() >= p.deadband_rad {
            self.held = self.latched;
        }
        // 3. Slew limit.
        let max_step = p.max_rate_rad_s * h;
        self.slewed += (self.held - self.slewed).clamp(-max_step, max_step);
        // 4. First-order lag, exact for a set point held over the step.
        if p.lag_s > 0.0 {
            let a = 1.0 - libm::exp(-h / p.lag_s);
            self.angle += a * (self.slewed - self.angle);
        } else {
            self.angle = self.slewed;
        }
        self.angle = self.angle.clamp(self.min_rad, self.max_rad);
    }
}
