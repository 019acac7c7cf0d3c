//! The operating system's part of a real-time bench run: memory locking and `SCHED_FIFO`
//! ([`realtime_setup`]), and the FTDI latency-timer check ([`ftdi_latency_warning`]). The
//! clock with absolute sleeps is [`crate::WallClock`].

/// Locks memory and asks for `SCHED_FIFO`; returns a note for each that was refused (what
/// it costs, and how to allow it).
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

/// A warning when `device` is an FTDI adapter whose latency timer holds replies back.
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
