//! SIGINT and SIGTERM as a request to stop: the command line installs [`install`], the handler
//! only stores the signal's number, and the run loop checks [`requested`] once per step, stopping
//! the run like numerical trouble does (every complete row kept, the recordings closed, the
//! summary's status `interrupted`). A batch starts no run once it is set. A second signal while
//! the first is being honoured ends the process at once, as the default action would.
//!
//! Without [`install`] (the library, the tests, Python) nothing is ever requested.

use std::sync::atomic::{AtomicI32, Ordering};

/// The signal received (0: none).
static RECEIVED: AtomicI32 = AtomicI32::new(0);

/// The stop reason of a run ended by a signal (the summary's `stop_reason`).
pub fn stop_reason(signal: i32) -> String {
    format!("interrupted by {}", signal_name(signal))
}

/// True when `reason` is a run's [`stop_reason`] (the summary's status is then `interrupted`).
pub fn is_interruption(reason: &str) -> bool {
    [libc::SIGINT, libc::SIGTERM]
        .iter()
        .any(|&s| reason == stop_reason(s))
}

/// `SIGINT`, `SIGTERM`, or the number.
pub fn signal_name(signal: i32) -> String {
    match signal {
        libc::SIGINT => "SIGINT".into(),
        libc::SIGTERM => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}

extern "C" fn on_signal(signal: libc::c_int) {
    // Only async-signal-safe work here: an atomic swap, and for a second signal the default
    // action restored and the signal raised again.
    if RECEIVED.swap(signal, Ordering::SeqCst) != 0 {
        // SAFETY: signal(2) and raise(3) are async-signal-safe.
        unsafe {
            libc::signal(signal, libc::SIG_DFL);
            libc::raise(signal);
        }
    }
}

/// Makes SIGINT and SIGTERM set the request instead of ending the process (for the command
/// line; call once, before the work starts).
pub fn install() {
    let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: the handler is async-signal-safe (see `on_signal`); sigaction is given a
        // zeroed, fully initialised struct.
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = handler;
            action.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut());
        }
    }
}

/// The signal that asked the process to stop, if one did.
#[inline]
pub fn requested() -> Option<i32> {
    match RECEIVED.load(Ordering::Relaxed) {
        0 => None,
        s => Some(s),
    }
}

/// The exit code of a process ended by `signal` (128 + its number: 130 for SIGINT, 143 for
/// SIGTERM, as a shell reports it).
pub fn exit_code(signal: i32) -> u8 {
    (128 + signal).clamp(0, 255) as u8
}
