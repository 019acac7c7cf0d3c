#![no_std]
#![doc = include_str!("../README.md")]

#[cfg(feature = "std")]
extern crate std;

mod contact;
mod geometry;
mod two_legs;

pub use contact::{Contact, Leg, LegLanes, LegPose, PoseLanes, Stance};
pub use geometry::{GeometryError, LegGeometry, Point};
pub use joints::{Joint, JointAngles, Joints};
pub use two_legs::{TwoLegLanes, TwoLegs};
