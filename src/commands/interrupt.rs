//! SIGINT and SIGTERM during a command: the first stops the integration at
//! the next right-hand side evaluation (through the commands' `Watch`,
//! `commands::Signals`: the run then reports `interrupted` and keeps what
//! it wrote); a second ends the process at once. Only commands that install
//! the handler ([`install`]) are affected; without it the signals keep
//! their default action. The process-wide state of the command line, not
//! of the layers below it (the Python package has a watch of its own).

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

/// The signal received since [`install`], if any.
pub fn received() -> Option<i32> {
    match SIGNAL.get().map(|s| s.load(Ordering::Relaxed)) {
        Some(0) | None => None,
        Some(s) => Some(s as i32),
    }
}
