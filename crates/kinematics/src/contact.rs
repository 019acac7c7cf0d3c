//! The hybrid contact model: flight, touchdown, stance with zero slip, lift-off.
//!
//! The commanded angles decide the mode each step: the leg is in stance iff the commanded leg
//! reaches the ground (`reach >= h`). In flight the body stays put and the joints follow their
//! commands. At touchdown the foot is pinned where the commanded knee puts it on the ground;
//! in stance the knee follows its command, the body slides so the foot stays pinned, and the
//! hip angle is solved from the geometry.

use crate::geometry::{JointAngles, LegGeometry};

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
    #[inline]
    pub fn step(&mut self, cmd: JointAngles) -> LegPose {
        let g = &self.geometry;
        let h = g.hip_height;
        let reaches_ground = g.reach(cmd) >= h; // false for NaN: flight
        if !reaches_ground {
            // Flight (and lift-off): the body stays, the joints follow their commands.
            self.contact = Contact::Flight;
            return LegPose {
                angles: cmd,
                x_b: self.x_b,
                stance: false,
            };
        }
        let knee = cmd.knee;
        let span = g.ground_span(knee);
        let stance = match self.contact {
            Contact::Stance(stance) => stance,
            Contact::Flight => {
                // Touchdown: pin the foot where the commanded knee puts it on the ground.
                let side = if g.foot_offset(cmd).x < 0.0 {
                    -1.0
                } else {
                    1.0
                };
                Stance {
                    foot_x: self.x_b + side * span,
                    side,
                }
            }
        };
        self.contact = Contact::Stance(stance);
        self.x_b = stance.foot_x - stance.side * span;
        let phi = libm::atan2(stance.foot_x - self.x_b, h);
        let alpha = libm::atan2(g.l2 * libm::sin(knee), g.l1 + g.l2 * libm::cos(knee));
        LegPose {
            angles: JointAngles {
                hip: phi + alpha,
                knee,
            },
            x_b: self.x_b,
            stance: true,
        }
    }
}
