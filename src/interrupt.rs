//! SIGINT and SIGTERM during a run: the first stops the integration at the
//! next right-hand side evaluation (the run then reports `interrupted` and
//! keeps what it wrote); a second ends the process at once. Only commands
//! that install the handler ([`install`]) are affected; without it the
//! signals keep their default action. A host process with its own SIGINT
//! handler (the Python package) installs only the flag ([`install_flag`]):
//! signal-hook then calls the host's handler too, and nothing exits.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

static SIGNAL: OnceLock<Arc<AtomicUsize>> = OnceLock::new();

/// Installs the handlers (once per process).
pub fn install() -> std::io::Result<()> {
    if SIGNAL.get().is_some() {
        return Ok(());
    }
    let signal = Arc::new(AtomicUsize::new(0));
    let seen = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // The second signal exits (128 + signal, the shell's convention);
        // the first sets the flags.
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, seen.clone())?;
        signal_hook::flag::register(sig, seen.clone())?;
        signal_hook::flag::register_usize(sig, signal.clone(), sig as usize)?;
    }
    let _ = SIGNAL.set(signal);
    Ok(())
}

/// Installs only the flag for SIGINT (once per process; not with
/// [`install`]): the integration stops at the next right-hand side, and the
/// host's own handler, which signal-hook chains to, still runs. [`clear`]
/// resets the flag before the next solve.
pub fn install_flag() -> std::io::Result<()> {
    if SIGNAL.get().is_some() {
        return Ok(());
    }
    let signal = Arc::new(AtomicUsize::new(0));
    signal_hook::flag::register_usize(signal_hook::consts::SIGINT, signal.clone(), signal_hook::consts::SIGINT as usize)?;
    let _ = SIGNAL.set(signal);
    Ok(())
}

/// Forgets a signal received (for a host that handled it).
pub fn clear() {
    if let Some(s) = SIGNAL.get() {
        s.store(0, Ordering::Relaxed);
    }
}

/// The signal received since [`install`], if any.
pub fn received() -> Option<i32> {
    match SIGNAL.get().map(|s| s.load(Ordering::Relaxed)) {
        Some(0) | None => None,
        Some(s) => Some(s as i32),
    }
}
