#![no_std]
#![doc = include_str!("../README.md")]

#[cfg(feature = "std")]
extern crate std;

use core::fmt;
use core::ops::{Index, IndexMut};
use core::str::FromStr;

/// One joint of the leg.
///
/// ```
/// use joints::Joint;
/// assert_eq!(Joint::ALL, [Joint::Hip, Joint::Knee]);
/// assert_eq!(Joint::Knee.to_string(), "knee");
/// assert_eq!("hip".parse::<Joint>(), Ok(Joint::Hip));
/// assert!("ankle".parse::<Joint>().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Joint {
    /// The hip: joint 2 of the model, angle `theta2` (the thigh's angle from the downward
    /// vertical, positive forward).
    Hip,
    /// The knee: joint 3 of the model, angle `theta3` (the flexion, `0` for a straight leg).
    Knee,
}

impl Joint {
    /// Every joint, in order (hip first): the order of genes, columns and fields.
    pub const ALL: [Joint; 2] = [Joint::Hip, Joint::Knee];

    /// The joint's lower-case name (`"hip"`, `"knee"`), as files, genes and errors spell it.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Hip => "hip",
            Self::Knee => "knee",
        }
    }

    /// The joint whose [`name`](Self::name) is `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|j| j.name() == name)
    }
}

impl fmt::Display for Joint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A string that names no [`Joint`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownJoint;

impl fmt::Display for UnknownJoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown joint (expected ")?;
        for (i, joint) in Joint::ALL.into_iter().enumerate() {
            if i > 0 {
                f.write_str(" or ")?;
            }
            write!(f, "`{joint}`")?;
        }
        f.write_str(")")
    }
}

impl core::error::Error for UnknownJoint {}

impl FromStr for Joint {
    type Err = UnknownJoint;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s).ok_or(UnknownJoint)
    }
}

/// One `T` per [`Joint`]: the per-joint container every crate uses (CPG neurons and pulse
/// trains, angles, speeds, torques).
///
/// The fields are public so that a literal reads as the model does
/// (`Joints { hip: 0.1, knee: 0.3 }`); code that should not care how many joints there are
/// goes through [`from_fn`](Self::from_fn), [`map`](Self::map), [`zip`](Self::zip),
/// [`iter`](Self::iter) and indexing by [`Joint`]. With the `serde` feature it is the map
/// `{ "hip": …, "knee": … }`.
///
/// ```
/// use joints::{Joint, Joints};
/// let angles = Joints::new(0.1, 0.3);
/// assert_eq!(angles[Joint::Knee], 0.3);
/// assert_eq!(angles.map(|a| 2.0 * a), Joints { hip: 0.2, knee: 0.6 });
/// let names = Joints::from_fn(Joint::name);
/// assert_eq!(names.knee, "knee");
/// let sum: f64 = angles.iter().map(|(_, a)| a).sum();
/// assert_eq!(sum, 0.1 + 0.3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Joints<T> {
    /// The hip's value (joint 2).
    pub hip: T,
    /// The knee's value (joint 3).
    pub knee: T,
}

/// Joint angles (rad) in the model's convention: `hip` is `theta2`, the thigh's angle from
/// the downward vertical, positive toward +x; `knee` is `theta3`, the knee flexion (0 =
/// straight, positive bends the shank backward). Also the type of joint speeds (rad/s) and
/// torques (N m).
pub type JointAngles = Joints<f64>;

impl<T> Joints<T> {
    /// The values in [`Joint::ALL`] order.
    pub const fn new(hip: T, knee: T) -> Self {
        Self { hip, knee }
    }

    /// Each joint's value from `f(joint)`, called in [`Joint::ALL`] order.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(Joint) -> T) -> Self {
        let hip = f(Joint::Hip);
        let knee = f(Joint::Knee);
        Self { hip, knee }
    }

    /// The value of `joint`.
    #[inline(always)]
    pub const fn get(&self, joint: Joint) -> &T {
        match joint {
            Joint::Hip => &self.hip,
            Joint::Knee => &self.knee,
        }
    }

    /// The value of `joint`, mutably.
    #[inline(always)]
    pub const fn get_mut(&mut self, joint: Joint) -> &mut T {
        match joint {
            Joint::Hip => &mut self.hip,
            Joint::Knee => &mut self.knee,
        }
    }

    /// `f` applied to every value, in [`Joint::ALL`] order.
    #[inline(always)]
    pub fn map<U>(self, mut f: impl FnMut(T) -> U) -> Joints<U> {
        let hip = f(self.hip);
        let knee = f(self.knee);
        Joints { hip, knee }
    }

    /// `f` applied to every joint and its value, in [`Joint::ALL`] order.
    #[inline(always)]
    pub fn map_with_joint<U>(self, mut f: impl FnMut(Joint, T) -> U) -> Joints<U> {
        let hip = f(Joint::Hip, self.hip);
        let knee = f(Joint::Knee, self.knee);
        Joints { hip, knee }
    }

    /// The values of both containers, joint by joint.
    #[inline(always)]
    pub fn zip<U>(self, other: Joints<U>) -> Joints<(T, U)> {
        Joints {
            hip: (self.hip, other.hip),
            knee: (self.knee, other.knee),
        }
    }

    /// References to the values.
    #[inline(always)]
    pub const fn as_ref(&self) -> Joints<&T> {
        Joints {
            hip: &self.hip,
            knee: &self.knee,
        }
    }

    /// Every joint with its value, in [`Joint::ALL`] order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = (Joint, &T)> + '_ {
        Joint::ALL.into_iter().map(move |j| (j, self.get(j)))
    }

    /// The values as an array in [`Joint::ALL`] order.
    #[inline(always)]
    pub fn into_array(self) -> [T; Joint::ALL.len()] {
        [self.hip, self.knee]
    }
}

impl<T> Index<Joint> for Joints<T> {
    type Output = T;

    #[inline(always)]
    fn index(&self, joint: Joint) -> &T {
        self.get(joint)
    }
}

impl<T> IndexMut<Joint> for Joints<T> {
    #[inline(always)]
    fn index_mut(&mut self, joint: Joint) -> &mut T {
        self.get_mut(joint)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        extern crate std;
        use std::string::ToString;
        for joint in Joint::ALL {
            assert_eq!(joint.name().parse::<Joint>(), Ok(joint));
            assert_eq!(Joint::from_name(&joint.to_string()), Some(joint));
        }
        assert_eq!("Hip".parse::<Joint>(), Err(UnknownJoint));
        assert_eq!(
            UnknownJoint.to_string(),
            "unknown joint (expected `hip` or `knee`)"
        );
    }

    #[test]
    fn container_follows_joint_order() {
        let j = Joints::from_fn(|joint| joint as u8);
        assert_eq!(j, Joints::new(0, 1));
        let mut order = [None; 2];
        for (i, (joint, v)) in j.iter().enumerate() {
            order[i] = Some((joint, *v));
        }
        assert_eq!(order, [Some((Joint::Hip, 0)), Some((Joint::Knee, 1))]);
        let mut m = j;
        m[Joint::Knee] = 7;
        *m.get_mut(Joint::Hip) += 1;
        assert_eq!(m.into_array(), [1, 7]);
        assert_eq!(j.zip(m), Joints::new((0, 1), (1, 7)));
        assert_eq!(
            j.map_with_joint(|joint, v| (joint, v)).knee,
            (Joint::Knee, 1)
        );
    }
}
