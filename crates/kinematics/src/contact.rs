//! The hybrid contact model: flight, touchdown, stance with zero slip, lift-off.
//!
//! The commanded angles decide the mode each step: the leg is in stance iff the commanded leg
//! reaches the ground (`reach >= h`). In flight the body stays put and the joints follow their
//! commands. At touchdown the foot is pinned where the commanded knee puts it on the ground;
//! in stance the knee follows its command, the body slides so the foot stays pinned, and the
//! hip angle is solved from the geometry.

use joints::JointAngles;
use lanes::Lane;

use crate::geometry::LegGeometry;

/// A stance phase: the foot pinned on the ground at `foot_x`, on the `side` of the hip it
/// touched down on (`+1.0` ahead, `-1.0` behind).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Stance {
    /// Where the foot is pinned (m).
    pub foot_x: f64,
    /// `+1.0` if the foot is ahead of the hip at touchdown, `-1.0` if behind.
    pub side: f64,
}

/// The leg's contact mode.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Contact {
    /// The foot is in the air: two degrees of freedom, the body still.
    #[default]
    Flight,
    /// The foot is pinned: one degree of freedom, the body moves.
    Stance(Stance),
}

/// The leg's actual configuration after a step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LegPose {
    /// Actual joint angles (rad).
    pub angles: JointAngles,
    /// Body (hip) position along the rail (m).
    pub x_b: f64,
    /// Whether the foot is on the ground.
    pub stance: bool,
}

/// One leg on a body sliding along a rail: its geometry, the body position and the contact.
///
/// ```
/// use kinematics::{JointAngles, Leg, LegGeometry};
/// let mut leg = Leg::new(LegGeometry::default());
/// // A straight leg reaches below the ground: touchdown, foot pinned ahead of the hip.
/// let pose = leg.step(JointAngles { hip: 0.0, knee: 0.0 });
/// assert!(pose.stance);
/// assert_eq!(pose.x_b, 0.0);
/// // Bending the knee in stance shortens the leg: the body slides toward the pinned foot.
/// let pose = leg.step(JointAngles { hip: 0.0, knee: 0.3 });
/// assert!(pose.stance && pose.x_b > 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Leg {
    geometry: LegGeometry,
    x_b: f64,
    contact: Contact,
}

impl Leg {
    /// A leg in flight with the body at `x_b = 0`.
    pub fn new(geometry: LegGeometry) -> Self {
        Self::at(geometry, 0.0)
    }

    /// A leg in flight with the body at `x_b`.
    pub fn at(geometry: LegGeometry, x_b: f64) -> Self {
        Self {
            geometry,
            x_b,
            contact: Contact::Flight,
        }
    }

    /// The geometry.
    #[inline]
    pub fn geometry(&self) -> &LegGeometry {
        &self.geometry
    }

    /// The body position (m).
    pub fn x_b(&self) -> f64 {
        self.x_b
    }

    /// The contact mode.
    pub fn contact(&self) -> Contact {
        self.contact
    }

    /// Applies the hybrid rule to the commanded angles and returns the actual pose.
    ///
    /// Stance iff `reach(cmd) >= h`. Flight keeps the body and takes the commands as the
    /// actual angles. Touchdown pins the foot at `x_c = x_b + s sqrt(d(θ3)² − h²)` with `s` the
    /// sign of the commanded foot's x-offset (`+1` when zero). Stance sets `θ3 = θ3_cmd`,
    /// `x_b = x_c − s sqrt(d² − h²)` and `θ2 = atan2(x_c − x_b, h) + atan2(L2 sin θ3, L1 + L2
    /// cos θ3)`. Lift-off leaves the body where it is.
    ///
    /// This is [`LegLanes::step`] at one lane (`f64`), so it gives the same bits as a batched
    /// rollout.
    #[inline(always)]
    pub fn step(&mut self, cmd: JointAngles) -> LegPose {
        let (stance, foot_x, side) = match self.contact {
            Contact::Stance(s) => (true, s.foot_x, s.side),
            Contact::Flight => (false, 0.0, 1.0),
        };
        let mut one = LegLanes {
            geometry: self.geometry,
            x_b: self.x_b,
            foot_x,
            side,
            stance,
        };
        let pose = one.step(cmd.hip, cmd.knee);
        self.x_b = one.x_b;
        self.contact = if one.stance {
            Contact::Stance(Stance {
                foot_x: one.foot_x,
                side: one.side,
            })
        } else {
            Contact::Flight
        };
        LegPose {
            angles: JointAngles {
                hip: pose.hip,
                knee: pose.knee,
            },
            x_b: pose.x_b,
            stance: pose.stance,
        }
    }
}

/// The actual poses of legs after a step, one per lane of `L`.
#[derive(Debug, Clone, Copy)]
pub struct PoseLanes<L: Lane> {
    /// Actual `theta2` (rad).
    pub hip: L,
    /// Actual `theta3` (rad).
    pub knee: L,
    /// Body position (m).
    pub x_b: L,
    /// Whether the foot is on the ground.
    pub stance: L::Mask,
}

/// Legs of one geometry, one per lane of `L`, stepped together by a branch-free version of
/// the hybrid rule: every lane computes the flight, touchdown and stance formulas and a mask
/// picks its mode.
///
/// It is the only implementation of the rule: [`Leg::step`] calls it with `L = f64`.
///
/// ```
/// use kinematics::{JointAngles, Leg, LegGeometry, LegLanes};
/// use lanes::{Lane, Lanes};
/// let geometry = LegGeometry::default();
/// let mut legs = LegLanes::<Lanes<2>>::new((), geometry);
/// let mut one = Leg::new(geometry);
/// for (hip, knee) in [(0.3, 0.2), (0.3, 0.5), (0.1, 0.9)] {
///     let both = legs.step(Lanes([hip, 0.0]), Lanes([knee, 0.0]));
///     let pose = one.step(JointAngles { hip, knee });
///     assert_eq!((both.x_b.lane(0), both.hip.lane(0)), (pose.x_b, pose.angles.hip));
/// }
/// ```
#[derive(Debug, Clone, Copy)]
pub struct LegLanes<L: Lane> {
    geometry: LegGeometry,
    x_b: L,
    foot_x: L,
    side: L,
    stance: L::Mask,
}

impl<L: Lane> LegLanes<L> {
    /// Legs in flight with their bodies at `x_b = 0`.
    pub fn new(token: L::Token, geometry: LegGeometry) -> Self {
        let zero = L::from_fn(token, |_| 0.0);
        Self {
            geometry,
            x_b: zero,
            foot_x: zero,
            side: zero.splat(1.0),
            stance: zero.lt(zero),
        }
    }

    /// Applies the hybrid rule of [`Leg::step`] to each lane's commanded angles.
    #[inline(always)]
    pub fn step(&mut self, hip: L, knee: L) -> PoseLanes<L> {
        let g = &self.geometry;
        let h = hip.splat(g.hip_height);
        let zero = hip.splat(0.0);
        let (sin_hip, cos_hip) = lanes::sin_cos(hip);
        let (sin_knee, cos_knee) = lanes::sin_cos(knee);
        let (ahead, below) = g.foot_offset_lanes((sin_hip, cos_hip), (sin_knee, cos_knee));
        let ground = (-below).ge(h); // reach >= h; false for NaN: flight
        let span = g.ground_span_lanes(cos_knee);
        // Touchdown pins the foot on the side the commanded foot is on.
        let touchdown = ground & !self.stance;
        let side = L::select(ahead.lt(zero), hip.splat(-1.0), hip.splat(1.0));
        self.foot_x = L::select(touchdown, self.x_b + side * span, self.foot_x);
        self.side = L::select(touchdown, side, self.side);
        // Stance: the body slides to keep the foot pinned; flight and lift-off keep it.
        self.x_b = L::select(ground, self.foot_x - self.side * span, self.x_b);
        self.stance = ground;
        let phi = lanes::atan2(self.foot_x - self.x_b, h);
        let alpha = lanes::atan2(sin_knee * g.l2, cos_knee * g.l2 + g.l1);
        PoseLanes {
            hip: L::select(ground, phi + alpha, hip),
            knee,
            x_b: self.x_b,
            stance: ground,
        }
    }
}
