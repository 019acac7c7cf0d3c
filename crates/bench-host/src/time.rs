//! The loop's time, one abstraction for every back-end: [`Pacer`] says when it is and waits
//! for a deadline. [`SimulatedTime`] moves the mock bench's physics instead of sleeping,
//! [`WallClock`] sleeps with `clock_nanosleep` on absolute deadlines, and [`WallPaced`] is
//! simulated time that keeps the wall clock's pace (a mock run a viewer can watch).
//! [`SetupClock`] is the set-up's `bench_io::Clock`, which gives up once Ctrl-C is pressed.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::{Duration, Instant};

use bench_io::Clock;
use bench_io::mock::MockBench;

/// The set-up's clock: the system clock, except that once Ctrl-C is pressed during the
/// set-up it reads "the end of time", so a handshake or a ping waiting for the device gives
/// up at once. Disarmed when the loop starts, so status timeouts in the loop stay real.
#[derive(Debug, Clone)]
pub struct SetupClock {
    start: Instant,
    interrupts: Arc<AtomicU32>,
    armed: Arc<AtomicBool>,
}

impl SetupClock {
    /// A set-up clock that gives up once `interrupts` counts a Ctrl-C, while `armed`.
    pub fn new(interrupts: Arc<AtomicU32>, armed: Arc<AtomicBool>) -> Self {
        Self {
            start: Instant::now(),
            interrupts,
            armed,
        }
    }
}

impl Clock for SetupClock {
    fn now(&mut self) -> Duration {
        if self.armed.load(Ordering::Relaxed) && self.interrupts.load(Ordering::Relaxed) > 0 {
            Duration::MAX
        } else {
            self.start.elapsed()
        }
    }
}

/// The loop's time on a device `D`: when it is, and waiting for a deadline.
pub trait Pacer<D: ?Sized> {
    /// Nanoseconds since the loop started.
    fn now_ns(&self) -> u64;
    /// Sleeps until `deadline_ns` after the start (returns at once if it has passed).
    fn sleep_until(&mut self, deadline_ns: u64, device: &mut D);
}

/// Simulated time: sleeping moves the mock bench's physics.
#[derive(Debug, Default)]
pub struct SimulatedTime {
    now_ns: u64,
}

impl Pacer<MockBench> for SimulatedTime {
    fn now_ns(&self) -> u64 {
        self.now_ns
    }

    fn sleep_until(&mut self, deadline_ns: u64, device: &mut MockBench) {
        if deadline_ns > self.now_ns {
            device.advance(Duration::from_nanos(deadline_ns - self.now_ns));
            self.now_ns = deadline_ns;
        }
    }
}

/// The monotonic clock and absolute sleeps (`clock_nanosleep(TIMER_ABSTIME)`), so a late
/// cycle does not delay the ones after it.
#[derive(Debug)]
pub struct WallClock {
    start: nix::sys::time::TimeSpec,
}

impl WallClock {
    /// A clock whose time 0 is now.
    pub fn start() -> Self {
        Self { start: monotonic() }
    }
}

fn monotonic() -> nix::sys::time::TimeSpec {
    nix::time::clock_gettime(nix::time::ClockId::CLOCK_MONOTONIC)
        .unwrap_or_else(|_| nix::sys::time::TimeSpec::new(0, 0))
}

fn timespec_ns(ts: nix::sys::time::TimeSpec) -> i128 {
    i128::from(ts.tv_sec()) * 1_000_000_000 + i128::from(ts.tv_nsec())
}

impl<D: ?Sized> Pacer<D> for WallClock {
    fn now_ns(&self) -> u64 {
        u64::try_from(timespec_ns(monotonic()) - timespec_ns(self.start)).unwrap_or(0)
    }

    fn sleep_until(&mut self, deadline_ns: u64, _device: &mut D) {
        let at =
            self.start + nix::sys::time::TimeSpec::from_duration(Duration::from_nanos(deadline_ns));
        // Retry when a signal (Ctrl-C) interrupts the sleep.
        while let Err(nix::errno::Errno::EINTR) = nix::time::clock_nanosleep(
            nix::time::ClockId::CLOCK_MONOTONIC,
            nix::time::ClockNanosleepFlags::TIMER_ABSTIME,
            &at,
        ) {}
    }
}

/// Simulated time at the wall clock's pace: each deadline waits for the wall clock, then moves
/// the mock bench's physics to it (`run --device mock --live`). The loop's time is the
/// simulation's, so the run's numbers are those of simulated time.
#[derive(Debug)]
pub struct WallPaced {
    simulated: SimulatedTime,
    wall: WallClock,
}

impl WallPaced {
    /// Time 0 now, on both clocks.
    pub fn start() -> Self {
        Self {
            simulated: SimulatedTime::default(),
            wall: WallClock::start(),
        }
    }
}

impl Pacer<MockBench> for WallPaced {
    fn now_ns(&self) -> u64 {
        self.simulated.now_ns
    }

    fn sleep_until(&mut self, deadline_ns: u64, device: &mut MockBench) {
        Pacer::<MockBench>::sleep_until(&mut self.wall, deadline_ns, device);
        self.simulated.sleep_until(deadline_ns, device);
    }
}
