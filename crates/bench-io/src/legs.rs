//! The bench's legs: [`LegId`] names one, [`Legs`] holds one value per leg.
//!
//! A bench has one leg (the paper's) or two (a two-leg robot, `robots/two-legs.toml`). The
//! first leg is every bench's: the one-leg bench's only leg, and the first `[[legs]]` of a
//! robot file (`front`). Its data keeps the places and names it has always had (the
//! calibration's `[hip]`, `[knee]`, `firmata.hip_pin`, …; [`SensorSample`](crate::SensorSample),
//! the [`CycleRecord`](crate::controller::CycleRecord)'s fields); the second leg's sits beside
//! it (`[leg2]`, `[firmata.leg2]`, `[dynamixel.leg2]`; [`LegSample`](crate::LegSample),
//! [`LegRecord`](crate::controller::LegRecord)), as the simulator's
//! `gait::Sample { second, .. }` does. `Legs<T>` is that shape as one `Copy` value: `first`
//! and an optional `second`, no allocation.

use core::fmt;

/// The most legs a bench has.
pub const MAX_LEGS: usize = 2;

/// One of the bench's legs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LegId {
    /// The first leg: the one-leg bench's only leg, a robot file's first (`front`).
    First = 0,
    /// A two-leg bench's second leg (a robot file's second, `rear`).
    Second = 1,
}

impl LegId {
    /// Both legs, in order.
    pub const ALL: [LegId; MAX_LEGS] = [LegId::First, LegId::Second];

    /// The leg's index (0, 1).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The prefix of the leg's calibration keys: `""` for the first leg (`hip.min_rad`),
    /// `"leg2."` for the second (`leg2.hip.min_rad`).
    pub const fn key_prefix(self) -> &'static str {
        match self {
            Self::First => "",
            Self::Second => "leg2.",
        }
    }
}

impl fmt::Display for LegId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::First => "first leg",
            Self::Second => "second leg",
        })
    }
}

/// One `T` per leg of a bench: the first leg's, and a two-leg bench's second.
///
/// ```
/// use bench_io::{JointAngles, LegId, Legs};
/// let refs = Legs::two(JointAngles::new(0.1, 0.2), JointAngles::new(0.3, 0.4));
/// assert_eq!(refs.count(), 2);
/// assert_eq!(refs.get(LegId::Second).map(|a| a.hip), Some(0.3));
/// let hips: Vec<f64> = refs.iter().map(|(_, a)| a.hip).collect();
/// assert_eq!(hips, [0.1, 0.3]);
/// assert_eq!(Legs::one(1.0).map(|x| 2.0 * x), Legs::one(2.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Legs<T> {
    /// The first leg's.
    pub first: T,
    /// The second leg's (`None` on a one-leg bench).
    pub second: Option<T>,
}

impl<T> Legs<T> {
    /// A one-leg bench's.
    pub const fn one(first: T) -> Self {
        Self {
            first,
            second: None,
        }
    }

    /// A two-leg bench's.
    pub const fn two(first: T, second: T) -> Self {
        Self {
            first,
            second: Some(second),
        }
    }

    /// How many legs (1 or 2).
    pub const fn count(&self) -> usize {
        if self.second.is_some() { 2 } else { 1 }
    }

    /// One leg's value (`None` for the second leg of a one-leg bench).
    pub fn get(&self, leg: LegId) -> Option<&T> {
        match leg {
            LegId::First => Some(&self.first),
            LegId::Second => self.second.as_ref(),
        }
    }

    /// One leg's value, mutably.
    pub fn get_mut(&mut self, leg: LegId) -> Option<&mut T> {
        match leg {
            LegId::First => Some(&mut self.first),
            LegId::Second => self.second.as_mut(),
        }
    }

    /// Each leg's value through `f`.
    pub fn map<U>(self, mut f: impl FnMut(T) -> U) -> Legs<U> {
        Legs {
            first: f(self.first),
            second: self.second.map(f),
        }
    }

    /// Each leg's value through `f`, which is also told the leg.
    pub fn map_legs<U>(self, mut f: impl FnMut(LegId, T) -> U) -> Legs<U> {
        Legs {
            first: f(LegId::First, self.first),
            second: self.second.map(|s| f(LegId::Second, s)),
        }
    }

    /// The legs' values, in order, with their leg.
    pub fn iter(&self) -> impl Iterator<Item = (LegId, &T)> {
        core::iter::once((LegId::First, &self.first))
            .chain(self.second.as_ref().map(|s| (LegId::Second, s)))
    }

    /// The legs' values, mutably, in order, with their leg.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = (LegId, &mut T)> {
        core::iter::once((LegId::First, &mut self.first))
            .chain(self.second.as_mut().map(|s| (LegId::Second, s)))
    }

    /// Whether `f` holds for every leg's value.
    pub fn all(&self, mut f: impl FnMut(&T) -> bool) -> bool {
        self.iter().all(|(_, x)| f(x))
    }
}
