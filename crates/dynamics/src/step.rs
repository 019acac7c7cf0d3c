//! The time step: servos, rail friction, foot contact and joint stops, integrated by
//! semi-implicit Euler with the stiff terms linearly implicit. One branch-free implementation
//! over [`Lane`]; the scalar model is its `f64` instance.

use lanes::Lane;

use crate::bench::{Bench, BenchError};
use crate::model::{Inertia, Sym3, Sym4, Trig, sym_solve_scaled, sym_solve4};

/// Why a dynamic model cannot be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// A bench parameter out of range.
    #[error(transparent)]
    Bench(#[from] BenchError),
    /// The step is not a positive finite time or `substeps` is zero.
    #[error(
        "dt = {dt} s with {substeps} substeps: dt must be positive and finite, substeps at least 1"
    )]
    Step {
        /// The caller's step (s).
        dt: f64,
        /// Internal steps per caller step.
        substeps: u32,
    },
    /// The servo frame is not a whole number of internal steps (to 1e-9 relative).
    #[error("servo.frame = {frame} s is not a whole number of internal steps of {step} s")]
    Frame {
        /// The servo frame (s).
        frame: f64,
        /// The internal step `dt / substeps` (s).
        step: f64,
    },
    /// The servo latency is not a whole number of internal steps (to 1e-9 relative) or is
    /// above [`MAX_LATENCY_FRAMES`] servo frames.
    #[error(
        "servo.latency = {latency} s must be a whole number of internal steps of {step} s and \
         at most {MAX_LATENCY_FRAMES} servo frames of {frame} s"
    )]
    Latency {
        /// The servo latency (s).
        latency: f64,
        /// The internal step `dt / substeps` (s).
        step: f64,
        /// The servo frame (s).
        frame: f64,
    },
    /// Two legs on the one-sided rail (the two-leg model has the two-sided rail only).
    #[error(
        "two legs on the one-sided rail (carriage.one_sided = true) are not modelled; the \
         two-leg kinetic model has the two-sided rail"
    )]
    OneSidedTwoLegs,
    /// A leg's hip offset on the carriage is not finite.
    #[error("hip_x = {value} m: a leg's hip offset on the carriage must be finite")]
    HipX {
        /// The offset (m).
        value: f64,
    },
}

/// The constants of a step, derived once from the bench and the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Params {
    pub(crate) inertia: Inertia,
    pub(crate) l1: f64,
    pub(crate) l2: f64,
    pub(crate) hip_height: f64,
    pub(crate) radius: f64,
    pub(crate) h: f64,
    pub(crate) h2: f64,
    pub(crate) substeps: u32,
    pub(crate) frame_steps: u64,
    /// Internal steps before the first latch: `⌊servo.frame_phase · frame_steps⌋`.
    pub(crate) first_latch: u64,
    /// Each servo's gain and stall torque at its strength (hip, knee).
    pub(crate) kp: [f64; 2],
    pub(crate) torque_limit: [f64; 2],
    pub(crate) servo_damping: f64,
    pub(crate) servo_damping_h: f64,
    pub(crate) rail_viscous: f64,
    pub(crate) rail_coulomb: f64,
    pub(crate) rail_slip2: f64,
    pub(crate) k_contact: f64,
    pub(crate) d_contact: f64,
    pub(crate) friction: f64,
    pub(crate) slip2: f64,
    pub(crate) stance_force: f64,
    pub(crate) one_sided: bool,
    pub(crate) k_rail: f64,
    pub(crate) d_rail: f64,
    pub(crate) k_stop: f64,
    pub(crate) d_stop: f64,
    pub(crate) ranges: [[f64; 2]; 2],
    /// The servo latency in internal steps (0: none).
    pub(crate) latency_steps: u64,
    /// The servo deadband (rad; 0: none).
    pub(crate) deadband: f64,
    /// Half the servo backlash (rad; 0: none).
    pub(crate) backlash_half: f64,
    /// The motor's free speed per N·m of drive, `no_load_speed/torque_limit` (0 for a servo
    /// without torque, which never drives).
    pub(crate) free_speed_per_torque: f64,
    /// The rail's breakaway friction above Coulomb's, `F_s − F_c` (N; 0 or less: none).
    pub(crate) rail_stiction: f64,
    /// `1/v_st²` of the Stribeck speed (s²/m²).
    pub(crate) rail_stribeck_inv2: f64,
    /// Whether any servo or rail effect is on: off, the step is compiled without them
    /// (`EFFECTS = false` in the substeps), today's step to the instruction.
    pub(crate) effects: bool,
}

impl Params {
    /// The constants of `bench` stepped at `dt` in `substeps` internal steps.
    pub(crate) fn new(bench: &Bench, dt: f64, substeps: u32) -> Result<Self, DynamicsError> {
        bench.validate()?;
        if !(dt.is_finite() && dt > 0.0) || substeps == 0 {
            return Err(DynamicsError::Step { dt, substeps });
        }
        let h = dt / f64::from(substeps);
        let frame_steps = match cpg::whole_steps(bench.servo.frame, h) {
            Some(n) if n > 0 => n,
            _ => {
                return Err(DynamicsError::Frame {
                    frame: bench.servo.frame,
                    step: h,
                });
            }
        };
        let s = &bench.servo;
        let latency_steps = match cpg::whole_steps(s.latency, h) {
            Some(n) if n <= MAX_LATENCY_FRAMES * frame_steps => n,
            _ => {
                return Err(DynamicsError::Latency {
                    latency: s.latency,
                    step: h,
                    frame: s.frame,
                });
            }
        };
        let c = &bench.carriage;
        let l = &bench.links;
        let [(kp_hip, limit_hip), (kp_knee, limit_knee)] = bench.servo_drive();
        Ok(Params {
            inertia: Inertia::of(bench),
            l1: l.l1,
            l2: l.l2,
            hip_height: l.hip_height,
            radius: l.foot_radius,
            h,
            h2: h * h,
            substeps,
            frame_steps,
            // The phase is within [0, 1] (validated), so this is within [0, frame_steps].
            first_latch: (bench.servo.frame_phase * frame_steps as f64) as u64,
            kp: [kp_hip, kp_knee],
            torque_limit: [limit_hip, limit_knee],
            servo_damping: bench.servo_damping(),
            servo_damping_h: bench.servo_damping() * h,
            rail_viscous: bench.carriage.viscous,
            rail_coulomb: bench.carriage.coulomb,
            rail_slip2: bench.carriage.slip_speed * bench.carriage.slip_speed,
            k_contact: bench.contact.stiffness,
            d_contact: bench.contact.damping,
            friction: bench.contact.friction,
            slip2: bench.contact.slip_speed * bench.contact.slip_speed,
            stance_force: bench.contact.stance_force,
            one_sided: bench.carriage.one_sided,
            k_rail: bench.carriage.rail_stiffness,
            d_rail: bench.carriage.rail_damping,
            k_stop: bench.stops.stiffness,
            d_stop: bench.stops.damping,
            ranges: [l.hip_range, l.knee_range],
            latency_steps,
            deadband: s.deadband,
            backlash_half: 0.5 * s.backlash,
            free_speed_per_torque: if s.torque_limit > 0.0 {
                s.no_load_speed / s.torque_limit
            } else {
                0.0
            },
            rail_stiction: c.static_friction - c.coulomb,
            rail_stribeck_inv2: 1.0 / (c.stribeck_speed * c.stribeck_speed),
            effects: latency_steps > 0
                || s.deadband > 0.0
                || s.backlash > 0.0
                || c.static_friction > c.coulomb,
        })
    }
}

/// What one step did, per lane: the state after it and the forces of its last internal step
/// (computed from the state at that internal step's start).
#[derive(Debug, Clone, Copy)]
pub struct StepLanes<L: Lane> {
    /// `q = (x_b, θ2, θ3)` after the step (m, rad, rad).
    pub q: [L; 3],
    /// `q̇` after the step (m/s, rad/s, rad/s).
    pub v: [L; 3],
    /// One-sided rail: the carriage's height `y_b` above its rest height and its rate
    /// (m, m/s); zero with the two-sided rail.
    pub lift: [L; 2],
    /// Foot contact normal force `F_n ≥ 0` (N, pushing the foot up).
    pub normal: L,
    /// Foot contact tangential (friction) force on the foot along +x (N).
    pub tangential: L,
    /// Servo torques on `θ2` and `θ3`, back-EMF damping included (N·m).
    pub torque: [L; 2],
    /// The servo references in force on the motors (rad): latched at a frame boundary,
    /// acting `servo.latency` later.
    pub reference: [L; 2],
    /// Stance: `F_n` above `contact.stance_force`.
    pub stance: L::Mask,
}

/// Legs of one bench, one per lane of `L`, stepped together. It is the only implementation
/// of the dynamics: [`DynamicLeg`] is its `f64` instance.
///
/// Each [`step`](Self::step) advances `dt` in `substeps` internal steps of `h = dt/substeps`.
/// At each internal step `k` with `(k − first) mod (frame/h) == 0`, `k ≥ first` (step
/// counting, from `k = 0`; `first = ⌊servo.frame_phase · frame/h⌋`, 0 by default) the
/// servos latch the commanded angles; each latched pair acts `servo.latency` later and
/// holds until the next acts. The servo and rail effects (latency, deadband, backlash,
/// stiction) are off on the nominal bench, and off the step is the same arithmetic as
/// without them.
///
/// Non-finite commands or states are not refused: they propagate as NaN through the state
/// (no panic), which [`is_finite`](Self::is_finite) detects.
///
/// ```
/// use dynamics::{Bench, DynamicLeg, DynamicsLanes};
/// use lanes::{Lane, Lanes};
/// let mut one = DynamicLeg::new((), &Bench::NOMINAL, 1e-3, 1).unwrap();
/// let mut four = DynamicsLanes::<Lanes<4>>::new((), &Bench::NOMINAL, 1e-3, 1).unwrap();
/// for _ in 0..100 {
///     let a = one.step(0.6, 0.8);
///     let b = four.step(Lanes([0.6; 4]), Lanes([0.8; 4]));
///     assert_eq!(a.q[0].to_bits(), b.q[0].lane(3).to_bits());
/// }
/// ```
#[derive(Debug, Clone, Copy)]
pub struct DynamicsLanes<L: Lane> {
    params: Params,
    q: [L; 3],
    v: [L; 3],
    lift: [L; 2],
    reference: [L; 2],
    /// Each servo's backlash play, its motor's side relative to the output (rad, within
    /// `±servo.backlash/2`).
    play: [L; 2],
    /// A steady external force on the carriage along +x (N; `None`: none).
    carriage_force: Option<L>,
    steps: u64,
    /// Per servo (hip, knee): whether it drives (see [`set_torque_enabled`](Self::set_torque_enabled)).
    torque_enabled: [bool; 2],
    /// Internal steps until the servos next latch the commanded angles (0: at this one);
    /// counts `steps mod frame_steps` down without a division per step.
    until_frame: u64,
    /// The sines and cosines of the last internal step and the angles they are of: the next
    /// step rotates them by the small change of the angles (`Trig::rotated`) instead of
    /// evaluating `sin_cos` anew, except at each servo frame boundary and after
    /// [`set_state`](Self::set_state), where they are computed from the angles.
    trig: Trig<L>,
    trig_at: [L; 2],
    resync: bool,
    /// The latched references in flight (`servo.latency`).
    latency: Latency<[L; 2]>,
}

/// The scalar dynamic leg: traces, `simulate`, the bench loop.
pub type DynamicLeg = DynamicsLanes<f64>;

/// How far past its stop a joint may go (rad): the compliance of the stops' penalty, bounded
/// by `tests/invariants.rs` over random references at the nominal bench. A constraint on the
/// actual angles at a stop (the knee's `θ3 ≥ 0`) holds within it.
pub const MAX_STOP_OVERTRAVEL: f64 = 0.01;

/// The largest internal step (s) at which halving the step moves the 10 s distance of every
/// gait of the convergence study (`examples/convergence.rs`, `docs/dynamics.md`) by less
/// than 1 %: 1/8 ms.
pub const CONVERGED_STEP: f64 = 1.25e-4;

/// The substeps that bring a caller's step `dt` down to at most [`CONVERGED_STEP`]
/// (8 at the default 1 ms); 1 for a `dt` that is not positive and finite (which
/// [`DynamicsLanes::new`] then refuses).
///
/// ```
/// assert_eq!(dynamics::substeps_for(1e-3), 8);
/// assert_eq!(dynamics::substeps_for(1.25e-4), 1);
/// assert_eq!(dynamics::substeps_for(2e-3), 16);
/// ```
pub fn substeps_for(dt: f64) -> u32 {
    let n = dt / CONVERGED_STEP;
    if !(n.is_finite() && n > 1.0) {
        return 1;
    }
    // Within 1e-9 of a whole number counts as that number (1 ms / 0.125 ms = 8 exactly);
    // the ceiling by a saturating cast (no `f64::ceil` without std).
    let target = n - 1e-9 * n;
    let below = target as u32;
    if f64::from(below) < target {
        below.saturating_add(1)
    } else {
        below
    }
}

/// The hip angle of the start pose: the straight leg with its foot on the ground,
/// `θ2 = acos(h/(L1 + L2))` (`acos 0.9` at the nominal bench), or `0` if the leg cannot reach.
pub fn start_hip_angle(bench: &Bench) -> f64 {
    let l = &bench.links;
    let reach = l.l1 + l.l2;
    let span2 = reach * reach - l.hip_height * l.hip_height;
    let span = lanes::sqrt(if span2 > 0.0 { span2 } else { 0.0 });
    lanes::atan2(span, l.hip_height)
}

/// A one-sided Hunt–Crossley penalty on an overtravel `p` (positive when violated) with rate
/// `pd`: `(force, ∂force/∂p, ∂force/∂pd)`, all zero where inactive.
#[inline(always)]
pub(crate) fn penalty<L: Lane>(p: L, pd: L, k: f64, d: f64) -> (L, L, L) {
    let z = p.splat(0.0);
    let grow = pd.mul_add_c(d, 1.0);
    let raw = p * grow * k;
    let active = p.gt(z) & raw.gt(z);
    (
        L::select(active, raw, z),
        L::select(active, grow * k, z),
        L::select(active, p * (k * d), z),
    )
}

/// `x` clipped to `[-limit, limit]` (a function rather than a closure, so that it always
/// inlines into the `#[target_feature]` callers with the vector operations it calls).
#[inline(always)]
pub(crate) fn clip<L: Lane>(x: L, limit: L) -> L {
    L::select(x.gt(limit), limit, L::select(x.lt(-limit), -limit, x))
}

/// The most servo frames a latched reference may wait before it acts (`servo.latency` at
/// most this many frames): the references in flight are kept in a fixed ring of
/// `MAX_LATENCY_FRAMES + 1` slots per joint and lane (no allocation).
pub const MAX_LATENCY_FRAMES: u64 = 15;

/// The ring's slots: a latched reference waits at most `MAX_LATENCY_FRAMES` frames, so at
/// most this many are in flight at once.
const LATENCY_SLOTS: usize = MAX_LATENCY_FRAMES as usize + 1;

/// The servos' internal latency: the references latched at frame boundaries, each acting
/// on the motor `latency_steps` internal steps after its latch. Latches come every
/// `frame_steps`, so they act every `frame_steps` too, the first at step `latency_steps`;
/// in between, the last one to act stays in force. `T` is one leg's references or both legs'.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Latency<T: Copy> {
    /// The references latched and not yet acting, in latch order from `next_out`.
    ring: [T; LATENCY_SLOTS],
    next_in: usize,
    next_out: usize,
    /// Internal steps until the next latched reference acts (0: at this one).
    until_acting: u64,
}

impl<T: Copy> Latency<T> {
    /// Nothing in flight; the first latched reference acts `p.latency_steps` from now.
    pub(crate) fn new(p: &Params, initial: T) -> Self {
        Self {
            ring: [initial; LATENCY_SLOTS],
            next_in: 0,
            next_out: 0,
            until_acting: p.latency_steps,
        }
    }

    /// One internal step: at a frame boundary (`latch`) the servos latch `command`;
    /// `reference`, the one in force, becomes the latched one that acts from this step on, if
    /// one does. Without latency (or `EFFECTS`), the latched one at once (and nothing else is
    /// touched).
    #[inline(always)]
    pub(crate) fn pass<const EFFECTS: bool>(
        &mut self,
        p: &Params,
        latch: bool,
        command: T,
        reference: &mut T,
    ) {
        if !EFFECTS || p.latency_steps == 0 {
            if latch {
                *reference = command;
            }
            return;
        }
        if latch {
            self.ring[self.next_in] = command;
            self.next_in = (self.next_in + 1) % LATENCY_SLOTS;
        }
        if self.until_acting == 0 {
            self.until_acting = p.frame_steps;
            *reference = self.ring[self.next_out];
            self.next_out = (self.next_out + 1) % LATENCY_SLOTS;
        }
        self.until_acting -= 1;
    }
}

/// A leg's servo torques on `(θ2, θ3)`: the clipped P term on the `reference` in force,
/// each joint at its own gain and stall torque (its strength; zero for a released servo or
/// within the deadband, and, with backlash, while the motor crosses its play: `play`, the
/// motor's side relative to the output, per joint), minus the back-EMF damping (implicit in
/// the step, like MuJoCo's joint damping, on the output with or without backlash). Without
/// `EFFECTS`, no deadband or backlash whatever `p` says.
#[inline(always)]
pub(crate) fn servo_torque<const EFFECTS: bool, L: Lane>(
    p: &Params,
    reference: [L; 2],
    angles: [L; 2],
    rates: [L; 2],
    enabled: [bool; 2],
    play: &mut [L; 2],
) -> [L; 2] {
    let z = angles[0].splat(0.0);
    let error = [reference[0] - angles[0], reference[1] - angles[1]];
    let mut drive = [
        clip(error[0] * p.kp[0], z + p.torque_limit[0]),
        clip(error[1] * p.kp[1], z + p.torque_limit[1]),
    ];
    // The effects are scalar flags, the same for every lane: off, the step is today's.
    if EFFECTS && p.deadband > 0.0 {
        for (d, e) in drive.iter_mut().zip(error) {
            *d = L::select(e.abs().le(z + p.deadband), z, *d);
        }
    }
    // A released servo: no drive (a scalar flag, the same for every lane).
    for (d, on) in drive.iter_mut().zip(enabled) {
        if !on {
            *d = z;
        }
    }
    if EFFECTS && p.backlash_half > 0.0 {
        let half = z + p.backlash_half;
        for j in 0..2 {
            // The motor runs at its free speed relative to the output until it meets the
            // gear on the side it pushes.
            let free = drive[j] * p.free_speed_per_torque;
            play[j] = clip((free - rates[j]).mul_add(z + p.h, play[j]), half);
            let engaged =
                (drive[j].gt(z) & play[j].ge(half)) | (drive[j].lt(z) & play[j].le(-half));
            drive[j] = L::select(engaged, drive[j], z);
        }
    }
    [
        drive[0] - rates[0] * p.servo_damping,
        drive[1] - rates[1] * p.servo_damping,
    ]
}

/// The rail's friction on the carriage at its speed `v` and its slope `∂(−F)/∂v` for the
/// implicit update, given `inv_root = 1/√(v² + v_r²)`: viscous plus the regularised dry
/// term `−F(v)·v/√(v² + v_r²)`, `F(v) = F_c` or, with stiction,
/// `F_c + (F_s − F_c)·exp(−(v/v_st)²)`. The slope keeps the regularisation's stiff part
/// (at `F(v)`) implicit and leaves the Stribeck fall explicit (it softens the friction).
/// Without `EFFECTS`, no stiction whatever `p` says.
#[inline(always)]
pub(crate) fn rail_friction<const EFFECTS: bool, L: Lane>(p: &Params, v: L, inv_root: L) -> (L, L) {
    let cube = inv_root * inv_root * inv_root;
    if EFFECTS && p.rail_stiction > 0.0 {
        let z = v.splat(0.0);
        let fall = lanes::exp(-(v * v) * p.rail_stribeck_inv2);
        let dry = fall.mul_add(z + p.rail_stiction, z + p.rail_coulomb);
        (
            -(v * p.rail_viscous) - v * dry * inv_root,
            cube.mul_add(dry * p.rail_slip2, z + p.rail_viscous),
        )
    } else {
        (
            -(v * p.rail_viscous) - v * p.rail_coulomb * inv_root,
            cube.mul_add_c(p.rail_coulomb * p.rail_slip2, p.rail_viscous),
        )
    }
}

/// A leg's foot contact (see [`contact`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Contact<L: Lane> {
    /// The normal Jacobian's leg entries `(∂y_f/∂θ2, ∂y_f/∂θ3)` (its `x_b` entry is zero:
    /// the rail is level).
    pub(crate) jn: [L; 2],
    /// The tangential Jacobian's leg entries (its `x_b` entry is 1).
    pub(crate) jt: [L; 2],
    /// `J_n q̇` without the carriage's lift rate.
    pub(crate) vn3: L,
    /// The contact point's speed along x, `J_t q̇`.
    pub(crate) vt: L,
    /// The normal force `F_n ≥ 0` and its slopes in the penetration and its rate.
    pub(crate) normal: L,
    pub(crate) kn: L,
    pub(crate) cn: L,
}

/// The foot contact of a leg at the sphere's lowest point, for the foot centre's height `y_f`
/// and the leg's rates `v = (ẋ_b, θ̇2, θ̇3)`; `lift_rate` is the one-sided rail's `ẏ_b` (the
/// foot rises with the carriage, `∂y_f/∂y_b = 1`).
#[inline(always)]
pub(crate) fn contact<L: Lane>(
    p: &Params,
    t: &Trig<L>,
    y_f: L,
    v: &[L; 3],
    lift_rate: Option<L>,
) -> Contact<L> {
    let (sa, ca) = t.hip;
    let (sf, cf) = t.shank;
    let jn = [sa * p.l1 + sf * p.l2, -(sf * p.l2)];
    let shank_t = cf * p.l2 + p.radius;
    let jt = [ca * p.l1 + shank_t, -shank_t];
    let vn3 = jn[0] * v[1] + jn[1] * v[2];
    let vn = match lift_rate {
        Some(vy) => vn3 + vy,
        None => vn3,
    };
    let vt = v[0] + jt[0] * v[1] + jt[1] * v[2];
    let (normal, kn, cn) = penalty(-y_f, -vn, p.k_contact, p.d_contact);
    Contact {
        jn,
        jt,
        vn3,
        vt,
        normal,
        kn,
        cn,
    }
}

/// A leg's joint stop torques on `(θ2, θ3)` and their stiffness and damping slopes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stops<L: Lane> {
    pub(crate) torque: [L; 2],
    pub(crate) stiffness: [L; 2],
    pub(crate) damping: [L; 2],
}

/// The joint stops at both ends of both ranges. A joint is past at most one end of its
/// range (lo < hi), so one penalty per joint on the overtravel past the nearer end: below
/// `lo` it pushes up, else (past `hi`, or inactive and zero) down.
#[inline(always)]
pub(crate) fn stops<L: Lane>(p: &Params, angles: [L; 2], rates: [L; 2]) -> Stops<L> {
    let z = angles[0].splat(0.0);
    let mut out = Stops {
        torque: [z; 2],
        stiffness: [z; 2],
        damping: [z; 2],
    };
    for j in 0..2 {
        let [lo, hi] = p.ranges[j];
        let below = angles[j].lt(z + lo);
        let over = L::select(below, -angles[j] + lo, angles[j] - hi);
        let rate = L::select(below, -rates[j], rates[j]);
        let (f, k, c) = penalty(over, rate, p.k_stop, p.d_stop);
        out.torque[j] = L::select(below, f, z - f);
        out.stiffness[j] = k;
        out.damping[j] = c;
    }
    out
}

/// The foot centre's height `y_f` of a leg (hip at `hip_height`, without the one-sided lift).
#[inline(always)]
pub(crate) fn foot_height<L: Lane>(p: &Params, t: &Trig<L>) -> L {
    let (_, ca) = t.hip;
    let (_, cf) = t.shank;
    -(ca * p.l1 + cf * p.l2) + p.hip_height
}

/// The foot centre's x for a leg with its hip at `hip_x`: `hip_x + L1 sin θ2 + L2 sin φ`.
#[inline(always)]
pub(crate) fn foot_x<L: Lane>(p: &Params, t: &Trig<L>, hip_x: L) -> L {
    let (sa, _) = t.hip;
    let (sf, _) = t.shank;
    hip_x + sa * p.l1 + sf * p.l2
}

impl<L: Lane> DynamicsLanes<L> {
    /// Legs at rest in the start pose (`x_b = 0`, `[θ2, θ3] =` [`Bench::start_pose`]: at the
    /// defaults `θ2 =` [`start_hip_angle`], `θ3 = 0`, the foot on the ground), the servo
    /// references at that pose until their first latch (`servo.frame_phase`).
    ///
    /// # Errors
    /// [`DynamicsError`] for an invalid bench, a bad step, or a servo frame that is not a
    /// whole number of internal steps.
    pub fn new(
        token: L::Token,
        bench: &Bench,
        dt: f64,
        substeps: u32,
    ) -> Result<Self, DynamicsError> {
        let params = Params::new(bench, dt, substeps)?;
        let zero = L::from_fn(token, |_| 0.0);
        let [hip, knee] = bench.start_pose().map(|a| zero.splat(a));
        Ok(Self {
            params,
            q: [zero, hip, knee],
            v: [zero; 3],
            lift: [zero; 2],
            reference: [hip, knee],
            latency: Latency::new(&params, [hip, knee]),
            play: [zero; 2],
            carriage_force: None,
            steps: 0,
            torque_enabled: [true; 2],
            until_frame: params.first_latch,
            trig: Trig::new(hip, knee),
            trig_at: [hip, knee],
            resync: true,
        })
    }

    /// Replaces the state (each lane's `q` and `q̇`); the step count and references stay,
    /// and the next internal step computes its sines and cosines from the new angles.
    pub fn set_state(&mut self, q: [L; 3], v: [L; 3]) {
        self.q = q;
        self.v = v;
        self.resync = true;
    }

    /// Turns each servo's drive (hip, knee) on or off, for every lane (on at construction).
    /// A servo that is off exerts no P torque (a released servo: Firmata detach, Dynamixel
    /// Torque Enable 0); its back-EMF damping `(τ_max/ω0) θ̇` stays, standing for the
    /// gearbox a limp servo is still turned through. Its reference keeps latching.
    pub fn set_torque_enabled(&mut self, enabled: [bool; 2]) {
        self.torque_enabled = enabled;
    }

    /// Which servos drive (hip, knee).
    pub fn torque_enabled(&self) -> [bool; 2] {
        self.torque_enabled
    }

    /// Applies a steady external force on the carriage along +x (N), as a pull test's force
    /// gauge would (`None`, as at construction: none).
    pub fn set_carriage_force(&mut self, force: Option<L>) {
        self.carriage_force = force;
    }

    /// Each servo's backlash play (hip, knee): its motor's side relative to the output (rad,
    /// within `±servo.backlash/2`; 0 without backlash).
    pub fn play(&self) -> [L; 2] {
        self.play
    }

    /// One-sided rail: sets the carriage's height above its rest height and its rate
    /// (ignored with the two-sided rail, which holds them at zero).
    pub fn set_lift(&mut self, y: L, vy: L) {
        if self.params.one_sided {
            self.lift = [y, vy];
        }
    }

    /// The carriage's height above its rest height and its rate (zero with the two-sided
    /// rail).
    pub fn lift(&self) -> [L; 2] {
        self.lift
    }

    /// `q = (x_b, θ2, θ3)`.
    pub fn q(&self) -> [L; 3] {
        self.q
    }

    /// `q̇`.
    pub fn v(&self) -> [L; 3] {
        self.v
    }

    /// Internal steps taken so far.
    pub fn internal_steps(&self) -> u64 {
        self.steps
    }

    /// The internal step `h = dt/substeps` (s).
    pub fn internal_dt(&self) -> f64 {
        self.params.h
    }

    /// The lumped inertial constants.
    pub fn inertia(&self) -> &Inertia {
        &self.params.inertia
    }

    /// Where every lane's state is finite.
    pub fn is_finite(&self) -> L::Mask {
        let mut m = self.q[0].is_finite();
        for x in self.q.iter().chain(&self.v).chain(&self.lift) {
            m = m & x.is_finite();
        }
        m
    }

    /// The foot centre `(x_f, y_f)` of the current state (m); `y_f < 0` is penetration.
    pub fn foot(&self) -> (L, L) {
        let t = Trig::new(self.q[1], self.q[2]);
        self.foot_of(&t)
    }

    #[inline(always)]
    fn foot_of(&self, t: &Trig<L>) -> (L, L) {
        let p = &self.params;
        let y = foot_height(p, t);
        (
            foot_x(p, t, self.q[0]),
            if p.one_sided { y + self.lift[0] } else { y },
        )
    }

    /// The mechanical energy `½ q̇ᵀ M q̇ + V` of the current state (J).
    pub fn energy(&self) -> L {
        let t = Trig::new(self.q[1], self.q[2]);
        let [y, vy] = self.lift;
        if self.params.one_sided {
            self.params.inertia.energy_lifted(&t, &self.v, y, vy)
        } else {
            self.params.inertia.energy(&t, &self.v)
        }
    }

    /// Advances every lane by `dt` with the commanded angles `θ2_cmd = hip`, `θ3_cmd = knee`
    /// (latched at servo frame boundaries).
    #[inline(always)]
    pub fn step(&mut self, hip: L, knee: L) -> StepLanes<L> {
        if self.params.effects || self.carriage_force.is_some() {
            self.step_with::<true>(hip, knee)
        } else {
            self.step_with::<false>(hip, knee)
        }
    }

    /// [`step`](Self::step), compiled with the servo and rail effects and the carriage force
    /// (`EFFECTS`) or without.
    #[inline(always)]
    fn step_with<const EFFECTS: bool>(&mut self, hip: L, knee: L) -> StepLanes<L> {
        let mut out = self.substep::<EFFECTS>(hip, knee);
        for _ in 1..self.params.substeps {
            out = self.substep::<EFFECTS>(hip, knee);
        }
        out
    }

    /// One internal step of `h`.
    #[inline(always)]
    fn substep<const EFFECTS: bool>(&mut self, hip: L, knee: L) -> StepLanes<L> {
        let p = self.params;
        let latch = self.until_frame == 0;
        if latch {
            self.until_frame = p.frame_steps;
        }
        self.until_frame -= 1;
        self.latency
            .pass::<EFFECTS>(&p, latch, [hip, knee], &mut self.reference);
        let (q, v) = (self.q, self.v);
        let z = hip.splat(0.0);
        // The same choice for every lane (step counting), so every lane width gives the
        // scalar bits.
        let t = if latch || self.resync {
            self.resync = false;
            Trig::new(q[1], q[2])
        } else {
            self.trig.rotated(self.trig_at, [q[1], q[2]])
        };
        self.trig = t;
        self.trig_at = [q[1], q[2]];
        let mut a: Sym3<L> = p.inertia.mass_matrix(&t);
        let bias = p.inertia.bias(&t, &v);

        let torque = servo_torque::<EFFECTS, L>(
            &p,
            self.reference,
            [q[1], q[2]],
            [v[1], v[2]],
            self.torque_enabled,
            &mut self.play,
        );

        // Foot contact at the sphere's lowest point. `J_n = (0, jn[1], jn[2])`: the rail is
        // level, so `x_b` does not move the foot up; `J_t[0] = 1`.
        let (_, y_f) = self.foot_of(&t);
        let Contact {
            jn: [jn1, jn2],
            jt,
            vn3,
            vt,
            normal,
            kn,
            cn,
        } = contact(
            &p,
            &t,
            y_f,
            &v,
            if p.one_sided {
                Some(self.lift[1])
            } else {
                None
            },
        );
        let jn = [z, jn1, jn2];

        // The two regularised Coulomb terms, the rail's in ẋ and the foot's in v_t, and their
        // slopes for the implicit update: `1/√(ẋ² + v_r²)` and `1/√(v_t² + v_s²)` from one
        // division.
        let root = lanes::sqrt(v[0].mul_add(v[0], z + p.rail_slip2));
        let rt = lanes::sqrt(vt.mul_add(vt, z + p.slip2));
        let both = (z + 1.0) / (root * rt);
        let (inv_root, inv_rt) = (rt * both, root * both);
        let (rail, rail_slope) = rail_friction::<EFFECTS, L>(&p, v[0], inv_root);
        let rail = match self.carriage_force {
            Some(force) if EFFECTS => rail + force,
            _ => rail,
        };
        let mu_n = normal * p.friction;
        let tangential = -(mu_n * vt) * inv_rt;
        let ct = mu_n * p.slip2 * (inv_rt * inv_rt * inv_rt);

        // Joint stops at both ends of both ranges. A joint is past at most one end of its
        // range (lo < hi), so one penalty per joint on the overtravel past the nearer end:
        // below `lo` it pushes up, else (past `hi`, or inactive and zero) down.
        let Stops {
            torque: stop,
            stiffness: stop_k,
            damping: stop_c,
        } = stops(&p, [q[1], q[2]], [v[1], v[2]]);

        let f = [
            rail + tangential - bias[0],
            jt[0].mul_add(tangential, jn[1].mul_add(normal, torque[0])) + stop[0] - bias[1],
            jt[1].mul_add(tangential, jn[2].mul_add(normal, torque[1])) + stop[1] - bias[2],
        ];

        // (M + h C + h² K) Δv = h (f − h K v), with C and K's rank-one contact terms
        // `w_n J_nᵀ J_n` and `w_t J_tᵀ J_t` written out (J_n's first entry is zero).
        let (hh, hh2) = (z + p.h, z + p.h2);
        let w_n = cn.mul_add(hh, kn * p.h2);
        let w_t = ct * p.h;
        let wt = [jt[0] * w_t, jt[1] * w_t];
        let wn = [jn[1] * w_n, jn[2] * w_n];
        let servo = [
            stop_c[0].mul_add(hh, stop_k[0].mul_add(hh2, z + p.servo_damping_h)),
            stop_c[1].mul_add(hh, stop_k[1].mul_add(hh2, z + p.servo_damping_h)),
        ];
        a[0] = rail_slope.mul_add(hh, a[0]) + w_t;
        a[1] = a[1] + wt[0];
        a[2] = a[2] + wt[1];
        a[3] = wt[0].mul_add(jt[0], wn[0].mul_add(jn[1], a[3] + servo[0]));
        a[4] = wt[0].mul_add(jt[1], wn[0].mul_add(jn[2], a[4]));
        a[5] = wt[1].mul_add(jt[1], wn[1].mul_add(jn[2], a[5] + servo[1]));
        // K v: the stops' diagonal and the contact's `k_n J_nᵀ (J_n v)`.
        let kn_vn = kn * vn3;
        let kv = [
            z,
            stop_k[0].mul_add(v[1], kn_vn * jn[1]),
            stop_k[1].mul_add(v[2], kn_vn * jn[2]),
        ];
        let dv = if p.one_sided {
            // The carriage height as a fourth coordinate: its column of M, the foot's normal
            // Jacobian (J_n, 1), gravity and the rails' penalty.
            let [y, vy] = self.lift;
            let col = p.inertia.lift_column(&t);
            let (rail_up, k_up, c_up) = penalty(-y, -vy, p.k_rail, p.d_rail);
            let a4: Sym4<L> = [
                a[0],
                a[1],
                a[2],
                col[0] + w_n * jn[0],
                a[3],
                a[4],
                col[1] + w_n * jn[1],
                a[5],
                col[2] + w_n * jn[2],
                z + p.inertia.mass + w_n + c_up * p.h + k_up * p.h2,
            ];
            let kv4 = [
                kv[0] + kn * jn[0] * vy,
                kv[1] + kn * jn[1] * vy,
                kv[2] + kn * jn[2] * vy,
                kn * vn3 + (kn + k_up) * vy,
            ];
            let f_y = normal + rail_up - p.inertia.lift_bias(&t, &v);
            let f4 = [f[0], f[1], f[2], f_y];
            let mut rhs4 = [z; 4];
            for i in 0..4 {
                rhs4[i] = (f4[i] - kv4[i] * p.h) * p.h;
            }
            let dv4 = sym_solve4(&a4, &rhs4);
            self.lift[1] = vy + dv4[3];
            self.lift[0] = y + self.lift[1] * p.h;
            [dv4[0], dv4[1], dv4[2]]
        } else {
            // Δv = h A⁻¹ (f − h K v), the factor h folded into the solve's one division.
            let rhs = [f[0], kv[1].mul_add(-hh, f[1]), kv[2].mul_add(-hh, f[2])];
            sym_solve_scaled(&a, &rhs, p.h)
        };
        for i in 0..3 {
            self.v[i] = v[i] + dv[i];
            self.q[i] = q[i] + self.v[i] * p.h;
        }
        self.steps += 1;
        StepLanes {
            q: self.q,
            v: self.v,
            lift: self.lift,
            normal,
            tangential,
            torque,
            reference: self.reference,
            stance: normal.gt(z + p.stance_force),
        }
    }
}
