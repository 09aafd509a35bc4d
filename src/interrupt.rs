//! SIGINT and SIGTERM during a run: the first stops the integration at the
//! next right-hand side evaluation (the run then reports `interrupted` and
//! keeps what it wrote); a second ends the process at once. Only commands
//! that install the handler ([`install`]) are affected; without it the
//! signals keep their default action. A host process with its own SIGINT
//! handler (the Python package) makes only the flag ([`init_flag`]) and sets
//! it from a handler of its own ([`note`]), which then calls the host's.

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

/// Makes the flag without installing any handler, for a host that
/// installs its own and calls [`note`] from it (the Python package, whose
/// handler chains to Python's). Not with [`install`].
pub fn init_flag() {
    SIGNAL.get_or_init(|| Arc::new(AtomicUsize::new(0)));
}

/// Records the signal `sig` (async-signal-safe: one atomic store; nothing
/// happens before [`init_flag`] or [`install`]).
pub fn note(sig: i32) {
    if let Some(s) = SIGNAL.get() {
        s.store(sig as usize, Ordering::Relaxed);
    }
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
