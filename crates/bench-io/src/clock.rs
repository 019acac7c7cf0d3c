//! Time sources for drivers that wait (handshakes, status packets).
//!
//! Drivers never read the wall clock directly: they ask a [`Clock`]. On the bench that is
//! [`SystemClock`]; in tests it is a [`ManualClock`], which moves only when told to (or by a
//! fixed step each time it is read, so that a driver polling an empty stream still reaches
//! its deadline at once). Tests therefore never depend on real timing.

use core::time::Duration;

/// A monotonic time source.
pub trait Clock {
    /// The time since some fixed start.
    fn now(&mut self) -> Duration;
}

impl<C: Clock + ?Sized> Clock for &mut C {
    fn now(&mut self) -> Duration {
        C::now(self)
    }
}

/// Simulated time, advanced by the test (and optionally by each reading).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ManualClock {
    now: Duration,
    step: Duration,
}

impl ManualClock {
    /// A clock at 0 that moves only through [`advance`](Self::advance).
    pub const fn new() -> Self {
        Self {
            now: Duration::ZERO,
            step: Duration::ZERO,
        }
    }

    /// A clock at 0 that also moves by `step` every time it is read.
    pub const fn stepping(step: Duration) -> Self {
        Self {
            now: Duration::ZERO,
            step,
        }
    }

    /// Moves the clock forward.
    pub fn advance(&mut self, by: Duration) {
        self.now = self.now.saturating_add(by);
    }

    /// The current time, without moving the clock.
    pub const fn peek(&self) -> Duration {
        self.now
    }
}

impl Clock for ManualClock {
    fn now(&mut self) -> Duration {
        let now = self.now;
        self.now = self.now.saturating_add(self.step);
        now
    }
}

/// The host's monotonic clock (`std::time::Instant`), from its creation.
#[cfg(feature = "std")]
#[derive(Debug, Clone, Copy)]
pub struct SystemClock {
    start: std::time::Instant,
}

#[cfg(feature = "std")]
impl Default for SystemClock {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(feature = "std")]
impl SystemClock {
    /// A clock starting now.
    pub fn new() -> Self {
        Self {
            start: std::time::Instant::now(),
        }
    }
}

#[cfg(feature = "std")]
impl Clock for SystemClock {
    fn now(&mut self) -> Duration {
        self.start.elapsed()
    }
}
