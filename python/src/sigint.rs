//! Ctrl-C during a solve. While at least one solve runs, SIGINT goes to
//! [`on_sigint`], which sets this package's flag (read by [`watch`], the
//! integration's `Watch`: it stops at the next right-hand side) and then
//! calls the handler that was there before — Python's, which makes the
//! interpreter raise `KeyboardInterrupt` once the call returns. When the
//! last solve ends the previous handler is put back, so that a handler the
//! user installs with `signal.signal` between calls is the one chained to.

use std::os::raw::c_int;
use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// The signal received during the solves running (0: none).
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// The solves' watch: stopped by a SIGINT received while they run.
struct Flag;

impl granstokes::integration::Watch for Flag {
    fn stop(&self) -> Option<i32> {
        Some(SIGNAL.load(Ordering::Relaxed)).filter(|s| *s != 0)
    }
}

/// The watch of a solve that Ctrl-C stops (while a [`Guard`] lives).
pub fn watch() -> Arc<dyn granstokes::integration::Watch> {
    Arc::new(Flag)
}

/// The handler before ours (`sa_handler`, a plain `fn(c_int)` or
/// `SIG_DFL`/`SIG_IGN`), read by [`on_sigint`].
static PREVIOUS: AtomicUsize = AtomicUsize::new(0);

/// Solves running, and the action to restore after the last.
static ACTIVE: Mutex<(usize, Option<libc::sigaction>)> = Mutex::new((0, None));

extern "C" fn on_sigint(sig: c_int) {
    SIGNAL.store(sig, Ordering::Relaxed);
    let prev = PREVIOUS.load(Ordering::Relaxed);
    if prev != libc::SIG_DFL && prev != libc::SIG_IGN && prev != 0 {
        // SAFETY: a handler installed with sa_handler (not SA_SIGINFO: see
        // Guard::new) takes the signal number.
        let f: extern "C" fn(c_int) = unsafe { std::mem::transmute(prev) };
        f(sig);
    }
}

/// Our SIGINT handler, for the guard's lifetime (see the module).
pub struct Guard;

impl Guard {
    pub fn new() -> Guard {
        let mut active = ACTIVE.lock().unwrap_or_else(|e| e.into_inner());
        if active.0 == 0 {
            SIGNAL.store(0, Ordering::Relaxed);
            // SAFETY: plain sigaction calls on zeroed structs; the handler
            // only stores atomics and calls the previous handler.
            unsafe {
                let mut old: libc::sigaction = std::mem::zeroed();
                let mut new: libc::sigaction = std::mem::zeroed();
                new.sa_sigaction = on_sigint as extern "C" fn(c_int) as usize;
                new.sa_flags = libc::SA_ONSTACK;
                libc::sigemptyset(&mut new.sa_mask);
                if libc::sigaction(libc::SIGINT, &new, &mut old) == 0 {
                    // A SA_SIGINFO handler is not chained (Python's is not one).
                    let prev = if old.sa_flags & libc::SA_SIGINFO != 0 { libc::SIG_DFL } else { old.sa_sigaction };
                    PREVIOUS.store(prev, Ordering::Relaxed);
                    active.1 = Some(old);
                }
            }
        }
        active.0 += 1;
        Guard
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        let mut active = ACTIVE.lock().unwrap_or_else(|e| e.into_inner());
        active.0 -= 1;
        if active.0 == 0 {
            if let Some(old) = active.1.take() {
                // SAFETY: restores the action saved by Guard::new.
                unsafe {
                    libc::sigaction(libc::SIGINT, &old, std::ptr::null_mut());
                }
            }
        }
    }
}
