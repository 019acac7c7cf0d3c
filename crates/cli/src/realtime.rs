//! The operating system's part of the bench loop: the monotonic clock with absolute sleeps,
//! memory locking and `SCHED_FIFO`, and the FTDI latency-timer check.

use std::time::Duration;

use crate::run::Pacer;

/// The monotonic clock and absolute sleeps.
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

/// Locks memory and asks for `SCHED_FIFO`; returns a note for each that was refused.
pub fn realtime_setup() -> Vec<String> {
    use nix::sys::mman::{MlockAllFlags, mlockall};
    let mut notes = Vec::new();
    if let Err(e) = mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE) {
        notes.push(format!(
            "memory not locked (mlockall: {e}): page faults may add latency; raise the memlock \
             limit (ulimit -l) or run with CAP_IPC_LOCK"
        ));
    }
    if let Err(e) = set_fifo(50) {
        notes.push(format!(
            "no real-time priority (SCHED_FIFO: {e}): other processes may delay the loop; \
             allow rtprio in /etc/security/limits.conf or run with CAP_SYS_NICE"
        ));
    }
    notes
}

/// `sched_setscheduler(0, SCHED_FIFO, priority)` for the calling thread.
#[expect(
    unsafe_code,
    reason = "nix does not wrap sched_setscheduler; the call only reads a local struct"
)]
fn set_fifo(priority: i32) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid, initialised sched_param that outlives the call; pid 0 is
    // the calling thread; the call has no other memory effects.
    let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// A warning when the device is an FTDI adapter whose latency timer holds replies back.
pub fn ftdi_latency_warning(device: &str) -> Option<String> {
    let real = std::fs::canonicalize(device).ok()?;
    let name = real.file_name()?.to_str()?.to_string();
    if !name.starts_with("ttyUSB") {
        return None;
    }
    let file = format!("/sys/bus/usb-serial/devices/{name}/latency_timer");
    let ms: u32 = std::fs::read_to_string(&file).ok()?.trim().parse().ok()?;
    (ms > 1).then(|| {
        format!(
            "warning: {name} is an FTDI adapter with latency_timer = {ms} ms, which holds every \
             reply back by up to {ms} ms; set it to 1: echo 1 | sudo tee {file}"
        )
    })
}
