//! Leg geometry and forward kinematics.

use joints::JointAngles;
use lanes::Lane;

/// A point in the leg's plane (m): `x` along the rail, `y` up from the ground.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Point {
    /// Along the rail (m).
    pub x: f64,
    /// Height above the ground (m).
    pub y: f64,
}

/// The leg's dimensions: thigh `l1`, shank `l2`, and the hip's fixed height `hip_height`
/// above the ground (all metres). Defaults: 0.10, 0.10, 0.18.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct LegGeometry {
    /// Thigh length `L1` (m).
    pub l1: f64,
    /// Shank length `L2` (m).
    pub l2: f64,
    /// Hip height `h` above the ground (m).
    pub hip_height: f64,
}

impl Default for LegGeometry {
    fn default() -> Self {
        Self {
            l1: 0.10,
            l2: 0.10,
            hip_height: 0.18,
        }
    }
}

/// A leg geometry the model cannot use.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("leg.{field} = {value} m must be a positive finite length")]
pub struct GeometryError {
    /// The field's name (`l1`, `l2` or `hip_height`).
    pub field: &'static str,
    /// Its value.
    pub value: f64,
}

impl LegGeometry {
    /// Checks that every length is positive and finite.
    ///
    /// # Errors
    /// A [`GeometryError`] naming the first bad field.
    pub fn validate(&self) -> Result<(), GeometryError> {
        for (field, value) in [
            ("l1", self.l1),
            ("l2", self.l2),
            ("hip_height", self.hip_height),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(GeometryError { field, value });
            }
        }
        Ok(())
    }

    /// The foot's position relative to the hip: `(L1 sin θ2 + L2 sin(θ2 − θ3),
    /// −L1 cos θ2 − L2 cos(θ2 − θ3))`.
    #[inline(always)]
    pub fn foot_offset(&self, angles: JointAngles) -> Point {
        let (x, y) =
            self.foot_offset_lanes(lanes::sin_cos(angles.hip), lanes::sin_cos(angles.knee));
        Point { x, y }
    }

    /// [`foot_offset`](Self::foot_offset) per lane, from `(sin θ2, cos θ2)` and
    /// `(sin θ3, cos θ3)`; the shank's angle `θ2 − θ3` by the angle-difference identities.
    #[inline(always)]
    pub fn foot_offset_lanes<L: Lane>(&self, hip: (L, L), knee: (L, L)) -> (L, L) {
        let ((sin_hip, cos_hip), (sin_knee, cos_knee)) = (hip, knee);
        let sin_shank = sin_hip * cos_knee - cos_hip * sin_knee;
        let cos_shank = cos_hip * cos_knee + sin_hip * sin_knee;
        (
            sin_hip * self.l1 + sin_shank * self.l2,
            -(cos_hip * self.l1 + cos_shank * self.l2),
        )
    }

    /// The foot's position with the hip at `(x_b, h)`.
    ///
    /// ```
    /// use kinematics::{JointAngles, LegGeometry};
    /// let leg = LegGeometry::default();
    /// let foot = leg.foot(0.0, JointAngles { hip: 0.0, knee: 0.0 });
    /// assert!((foot.y - (0.18 - 0.20)).abs() < 1e-15); // a straight leg reaches below ground
    /// ```
    #[inline(always)]
    pub fn foot(&self, x_b: f64, angles: JointAngles) -> Point {
        let offset = self.foot_offset(angles);
        Point {
            x: x_b + offset.x,
            y: self.hip_height + offset.y,
        }
    }

    /// The knee position with the hip at `(x_b, h)`.
    #[inline]
    pub fn knee(&self, x_b: f64, angles: JointAngles) -> Point {
        let (sin_hip, cos_hip) = lanes::sin_cos(angles.hip);
        Point {
            x: x_b + self.l1 * sin_hip,
            y: self.hip_height - self.l1 * cos_hip,
        }
    }

    /// How far down the leg reaches below the hip: `L1 cos θ2 + L2 cos(θ2 − θ3)`.
    #[inline]
    pub fn reach(&self, angles: JointAngles) -> f64 {
        -self.foot_offset(angles).y
    }

    /// The squared hip-to-foot distance, which depends on the knee only:
    /// `d² = L1² + L2² + 2 L1 L2 cos θ3`.
    #[inline]
    pub fn hip_to_foot_squared(&self, knee: f64) -> f64 {
        self.hip_to_foot_squared_lanes(lanes::sin_cos(knee).1)
    }

    /// [`hip_to_foot_squared`](Self::hip_to_foot_squared) per lane, from `cos θ3`.
    #[inline(always)]
    pub fn hip_to_foot_squared_lanes<L: Lane>(&self, cos_knee: L) -> L {
        cos_knee * (2.0 * self.l1 * self.l2) + (self.l1 * self.l1 + self.l2 * self.l2)
    }

    /// The horizontal hip-to-foot distance with the foot on the ground:
    /// `sqrt(max(0, d² − h²))` (clamped against rounding).
    #[inline]
    pub fn ground_span(&self, knee: f64) -> f64 {
        self.ground_span_lanes(lanes::sin_cos(knee).1)
    }

    /// [`ground_span`](Self::ground_span) per lane, from `cos θ3`.
    #[inline(always)]
    pub fn ground_span_lanes<L: Lane>(&self, cos_knee: L) -> L {
        let h = self.hip_height;
        let gap = self.hip_to_foot_squared_lanes(cos_knee) - h * h;
        // Clamped at 0 against rounding; a NaN stays NaN.
        let zero = gap.splat(0.0);
        lanes::sqrt(L::select(gap.lt(zero), zero, gap))
    }
}
