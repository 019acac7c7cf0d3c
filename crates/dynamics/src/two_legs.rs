//! Two legs on one carriage: `q = (x_b, θ2a, θ3a, θ2b, θ3b)`, each leg's hip at
//! `(x_b + hip_x, h)`. Each leg is the one-leg model's (its servos, foot contact, stops, mass
//! matrix block and bias, by the same functions); the carriage's mass and rail friction are
//! counted once. The mass matrix is block-arrowhead ([`ArrowMatrix`]) and so is the implicit
//! step's matrix (each leg's contact Jacobians touch only `x_b` and its own joints), solved by
//! the Schur complement on `x_b`. Derivation and MuJoCo agreement: `docs/dynamics.md`, "Two
//! legs".

use lanes::Lane;

use crate::bench::Bench;
use crate::model::{ArrowMatrix, Trig};
use crate::step::{
    Contact, DynamicsError, Latency, Params, StepLanes, Stops, contact, foot_height, foot_x,
    rail_friction, servo_torque, stops,
};

/// Pairs of legs on one carriage of one bench, a pair per lane of `L`, stepped together:
/// the kinetic model of a two-leg robot. [`DynamicTwoLegs`] is its `f64` instance.
///
/// As [`DynamicsLanes`](crate::DynamicsLanes): each [`step`](Self::step) advances `dt` in
/// `substeps` internal steps, the servos latch the commands at frame boundaries, non-finite
/// input propagates as NaN. Only the two-sided rail (`carriage.one_sided = false`).
///
/// ```
/// use dynamics::{Bench, DynamicTwoLegs};
/// let mut legs = DynamicTwoLegs::new((), &Bench::NOMINAL, [0.06, -0.06], 1e-3, 8).unwrap();
/// for _ in 0..200 {
///     let [front, rear] = legs.step([(0.8, 0.3), (0.4, 0.0)]);
///     assert_eq!(front.q[0], rear.q[0]); // one carriage
/// }
/// assert!(legs.q()[1] > 0.5);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct TwoLegDynamicsLanes<L: Lane> {
    params: Params,
    /// The carriage's and both legs' mass (kg).
    mass: f64,
    hip_x: [f64; 2],
    q: [L; 5],
    v: [L; 5],
    reference: [[L; 2]; 2],
    /// Both legs' latched references in flight (`servo.latency`).
    latency: Latency<[[L; 2]; 2]>,
    /// Each leg's servos' backlash play (as `DynamicsLanes::play`).
    play: [[L; 2]; 2],
    steps: u64,
    until_frame: u64,
    /// Per leg, the sines and cosines of the last internal step and the angles they are of
    /// (rotated between servo frames, as in `DynamicsLanes`).
    trig: [Trig<L>; 2],
    trig_at: [[L; 2]; 2],
    resync: bool,
}

/// The scalar two-leg kinetic model: the gait walker's two-leg dynamic plant.
pub type DynamicTwoLegs = TwoLegDynamicsLanes<f64>;

impl<L: Lane> TwoLegDynamicsLanes<L> {
    /// Both legs at rest in the one-leg start pose ([`Bench::start_pose`]: at the defaults
    /// `θ2 =` [`start_hip_angle`](crate::start_hip_angle), `θ3 = 0`, the feet on the ground), `x_b = 0`, the hips
    /// at `hip_x` on the carriage; the servos latch first as the one leg's do
    /// (`servo.frame_phase`).
    ///
    /// # Errors
    /// As [`DynamicsLanes::new`](crate::DynamicsLanes::new), and
    /// [`DynamicsError::OneSidedTwoLegs`] for the one-sided rail, [`DynamicsError::HipX`]
    /// for a non-finite hip offset.
    pub fn new(
        token: L::Token,
        bench: &Bench,
        hip_x: [f64; 2],
        dt: f64,
        substeps: u32,
    ) -> Result<Self, DynamicsError> {
        let params = Params::new(bench, dt, substeps)?;
        if bench.carriage.one_sided {
            return Err(DynamicsError::OneSidedTwoLegs);
        }
        if let Some(&value) = hip_x.iter().find(|x| !x.is_finite()) {
            return Err(DynamicsError::HipX { value });
        }
        let l = &bench.links;
        let leg_mass = l.thigh_mass + l.knee_mass + l.shank_mass + l.foot_mass;
        let zero = L::from_fn(token, |_| 0.0);
        let [hip, knee] = bench.start_pose().map(|a| zero.splat(a));
        Ok(Self {
            params,
            mass: bench.carriage.mass + 2.0 * leg_mass,
            hip_x,
            q: [zero, hip, knee, hip, knee],
            v: [zero; 5],
            reference: [[hip, knee]; 2],
            latency: Latency::new(&params, [[hip, knee]; 2]),
            play: [[zero; 2]; 2],
            steps: 0,
            until_frame: params.first_latch,
            trig: [Trig::new(hip, knee); 2],
            trig_at: [[hip, knee]; 2],
            resync: true,
        })
    }

    /// Replaces the state (each lane's `q` and `q̇`); the step count and references stay.
    pub fn set_state(&mut self, q: [L; 5], v: [L; 5]) {
        self.q = q;
        self.v = v;
        self.resync = true;
    }

    /// `q = (x_b, θ2a, θ3a, θ2b, θ3b)`.
    pub fn q(&self) -> [L; 5] {
        self.q
    }

    /// `q̇`.
    pub fn v(&self) -> [L; 5] {
        self.v
    }

    /// The hips' offsets along the carriage (m).
    pub fn hip_x(&self) -> [f64; 2] {
        self.hip_x
    }

    /// The carriage's and both legs' mass (kg).
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// The weight the rail carries (N): the carriage and both legs under gravity.
    pub fn weight(&self) -> f64 {
        self.mass * self.params.inertia.gravity
    }

    /// Internal steps taken so far.
    pub fn internal_steps(&self) -> u64 {
        self.steps
    }

    /// The internal step `h = dt/substeps` (s).
    pub fn internal_dt(&self) -> f64 {
        self.params.h
    }

    /// Where every lane's state is finite.
    pub fn is_finite(&self) -> L::Mask {
        let mut m = self.q[0].is_finite();
        for x in self.q.iter().chain(&self.v) {
            m = m & x.is_finite();
        }
        m
    }

    fn trig_now(&self) -> [Trig<L>; 2] {
        let q = self.q;
        [Trig::new(q[1], q[2]), Trig::new(q[3], q[4])]
    }

    /// Each leg's foot centre `(x_f, y_f)` of the current state (m), its hip at
    /// `x_b + hip_x`; `y_f < 0` is penetration.
    pub fn feet(&self) -> [(L, L); 2] {
        let t = self.trig_now();
        let p = &self.params;
        let foot = |i: usize| {
            let hip = self.q[0] + self.hip_x[i];
            (foot_x(p, &t[i], hip), foot_height(p, &t[i]))
        };
        [foot(0), foot(1)]
    }

    /// The mass matrix `M(q)` of the current state (armature included).
    pub fn mass_matrix(&self) -> ArrowMatrix<L> {
        self.params
            .inertia
            .two_leg_mass_matrix(self.mass, &self.trig_now())
    }

    /// The bias forces `c(q, q̇) + g(q)` of the current state (MuJoCo's `qfrc_bias`).
    pub fn bias(&self) -> [L; 5] {
        self.params.inertia.two_leg_bias(&self.trig_now(), &self.v)
    }

    /// The mechanical energy `½ q̇ᵀ M q̇ + V` of the current state (J).
    pub fn energy(&self) -> L {
        self.params
            .inertia
            .two_leg_energy(self.mass, &self.trig_now(), &self.v)
    }

    /// Advances every lane by `dt` with each leg's commanded `(θ2_cmd, θ3_cmd)` (latched at
    /// servo frame boundaries). Returns each leg's view of the step: its `q` and `v` are
    /// `(x_b, θ2, θ3)` of that leg (the same carriage), its forces and references its own.
    #[inline(always)]
    pub fn step(&mut self, commands: [(L, L); 2]) -> [StepLanes<L>; 2] {
        if self.params.effects {
            self.step_with::<true>(commands)
        } else {
            self.step_with::<false>(commands)
        }
    }

    /// [`step`](Self::step), compiled with the servo and rail effects (`EFFECTS`) or without.
    #[inline(always)]
    fn step_with<const EFFECTS: bool>(&mut self, commands: [(L, L); 2]) -> [StepLanes<L>; 2] {
        let mut out = self.substep::<EFFECTS>(commands);
        for _ in 1..self.params.substeps {
            out = self.substep::<EFFECTS>(commands);
        }
        out
    }

    /// One internal step of `h`: each leg's forces as in the one-leg step, the implicit
    /// system `(M + h C + h² K) Δv = h (f − h K q̇)` assembled per leg into an
    /// [`ArrowMatrix`] and solved by its Schur complement.
    #[inline(always)]
    fn substep<const EFFECTS: bool>(&mut self, commands: [(L, L); 2]) -> [StepLanes<L>; 2] {
        let p = self.params;
        let latch = self.until_frame == 0;
        if latch {
            self.until_frame = p.frame_steps;
        }
        self.until_frame -= 1;
        let latched = [
            [commands[0].0, commands[0].1],
            [commands[1].0, commands[1].1],
        ];
        self.latency
            .pass::<EFFECTS>(&p, latch, latched, &mut self.reference);
        let (q, v) = (self.q, self.v);
        let z = q[0].splat(0.0);
        let resync = latch || self.resync;
        self.resync = false;
        let mut t = self.trig;
        for i in 0..2 {
            let angles = [q[1 + 2 * i], q[2 + 2 * i]];
            t[i] = if resync {
                Trig::new(angles[0], angles[1])
            } else {
                self.trig[i].rotated(self.trig_at[i], angles)
            };
            self.trig_at[i] = angles;
        }
        self.trig = t;
        let mut m = p.inertia.two_leg_mass_matrix(self.mass, &t);
        let bias = p.inertia.two_leg_bias(&t, &v);

        // The rail: viscous plus regularised Coulomb (Stribeck with stiction), and its slope.
        let inv_root = (z + 1.0) / lanes::sqrt(v[0].mul_add(v[0], z + p.rail_slip2));
        let (rail, rail_slope) = rail_friction::<EFFECTS, L>(&p, v[0], inv_root);
        let (hh, hh2) = (z + p.h, z + p.h2);

        let mut out = [StepLanes {
            q: [z; 3],
            v: [z; 3],
            lift: [z; 2],
            normal: z,
            tangential: z,
            torque: [z; 2],
            reference: [z; 2],
            stance: z.lt(z),
        }; 2];
        let mut rhs = [z; 5];
        let mut w_t = [z; 2];
        for i in 0..2 {
            let (j2, j3) = (1 + 2 * i, 2 + 2 * i);
            let angles = [q[j2], q[j3]];
            let rates = [v[j2], v[j3]];
            let leg_v = [v[0], v[j2], v[j3]];
            let torque = servo_torque::<EFFECTS, L>(
                &p,
                self.reference[i],
                angles,
                rates,
                [true; 2],
                &mut self.play[i],
            );
            let Contact {
                jn,
                jt,
                vn3,
                vt,
                normal,
                kn,
                cn,
            } = contact(&p, &t[i], foot_height(&p, &t[i]), &leg_v, None);
            let inv_rt = (z + 1.0) / lanes::sqrt(vt.mul_add(vt, z + p.slip2));
            let mu_n = normal * p.friction;
            let tangential = -(mu_n * vt) * inv_rt;
            let ct = mu_n * p.slip2 * (inv_rt * inv_rt * inv_rt);
            let Stops {
                torque: stop,
                stiffness: stop_k,
                damping: stop_c,
            } = stops(&p, angles, rates);
            let f = [
                jt[0].mul_add(tangential, jn[0].mul_add(normal, torque[0])) + stop[0] - bias[j2],
                jt[1].mul_add(tangential, jn[1].mul_add(normal, torque[1])) + stop[1] - bias[j3],
            ];
            // This leg's C and K terms: its contact's rank-one `w_n J_nᵀ J_n` (no `x_b` entry)
            // and `w_t J_tᵀ J_t` (`x_b` entry 1), its servos' damping and its stops.
            let w_n = cn.mul_add(hh, kn * p.h2);
            w_t[i] = ct * p.h;
            let wt = [jt[0] * w_t[i], jt[1] * w_t[i]];
            let wn = [jn[0] * w_n, jn[1] * w_n];
            let servo = [
                stop_c[0].mul_add(hh, stop_k[0].mul_add(hh2, z + p.servo_damping_h)),
                stop_c[1].mul_add(hh, stop_k[1].mul_add(hh2, z + p.servo_damping_h)),
            ];
            let c = &mut m.columns[i];
            c[0] = c[0] + wt[0];
            c[1] = c[1] + wt[1];
            let b = &mut m.blocks[i];
            b[0] = wt[0].mul_add(jt[0], wn[0].mul_add(jn[0], b[0] + servo[0]));
            b[1] = wt[0].mul_add(jt[1], wn[0].mul_add(jn[1], b[1]));
            b[2] = wt[1].mul_add(jt[1], wn[1].mul_add(jn[1], b[2] + servo[1]));
            // K v: the stops' diagonal and the contact's `k_n J_nᵀ (J_n v)`.
            let kn_vn = kn * vn3;
            let kv = [
                stop_k[0].mul_add(rates[0], kn_vn * jn[0]),
                stop_k[1].mul_add(rates[1], kn_vn * jn[1]),
            ];
            rhs[j2] = kv[0].mul_add(-hh, f[0]) * p.h;
            rhs[j3] = kv[1].mul_add(-hh, f[1]) * p.h;
            out[i].normal = normal;
            out[i].tangential = tangential;
            out[i].torque = torque;
            out[i].reference = self.reference[i];
            out[i].stance = normal.gt(z + p.stance_force);
        }
        // The carriage's row: the rail and both feet's friction, both legs' bias (the legs
        // enter symmetrically, so swapping them swaps the result to the bit).
        m.corner = rail_slope.mul_add(hh, m.corner) + (w_t[0] + w_t[1]);
        rhs[0] = (rail + (out[0].tangential + out[1].tangential) - bias[0]) * p.h;
        let dv = m.solve(&rhs);
        for i in 0..5 {
            self.v[i] = v[i] + dv[i];
            self.q[i] = q[i] + self.v[i] * p.h;
        }
        self.steps += 1;
        for (i, leg) in out.iter_mut().enumerate() {
            leg.q = [self.q[0], self.q[1 + 2 * i], self.q[2 + 2 * i]];
            leg.v = [self.v[0], self.v[1 + 2 * i], self.v[2 + 2 * i]];
        }
        out
    }
}
