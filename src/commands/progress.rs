//! Progress on stderr for long work: a bar for `run` (t_hat on a log scale,
//! the steps, the step size and the right-hand sides evaluated, fed by the
//! integrator's right-hand side through [`note`]) and the many-run commands' bars (`batch`). Drawn
//! only when stderr is a terminal, and not with `--quiet`.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

static QUIET: AtomicBool = AtomicBool::new(false);
static WATCHING: AtomicBool = AtomicBool::new(false);
static T: AtomicU64 = AtomicU64::new(0);
static CALLS: AtomicU64 = AtomicU64::new(0);
static STEPS: AtomicU64 = AtomicU64::new(0);
static STEP: AtomicU64 = AtomicU64::new(0);

/// `--quiet`: no progress bars.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Whether progress is drawn: stderr is a terminal and not `--quiet`.
pub fn visible() -> bool {
    !QUIET.load(Ordering::Relaxed) && std::io::stderr().is_terminal()
}

/// Records that the integrator evaluated its right-hand side at `t_hat`
/// (a relaxed load when no bar is watching). A step's first evaluation
/// beyond the furthest time so far marks a new step, and the advance is
/// its size: so the bar's steps and step size are close estimates (the
/// attempts that failed count too), not the integrator's counters.
#[inline]
pub fn note(t_hat: f64) {
    if WATCHING.load(Ordering::Relaxed) {
        let last = f64::from_bits(T.load(Ordering::Relaxed));
        if t_hat > last {
            T.store(t_hat.to_bits(), Ordering::Relaxed);
            STEP.store((t_hat - last).to_bits(), Ordering::Relaxed);
            STEPS.fetch_add(1, Ordering::Relaxed);
        }
        CALLS.fetch_add(1, Ordering::Relaxed);
    }
}

/// The bar of one integration, redrawn five times a second by a thread of
/// its own until [`RunBar::finish`].
pub struct RunBar {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl RunBar {
    /// A bar from `t_first` (the first output time over 1e6, where a start
    /// from rest begins to move) to `t_end`, in log t_hat; `None` when
    /// progress is not [`visible`].
    pub fn start(t_first: f64, t_end: f64) -> Option<RunBar> {
        if !visible() {
            return None;
        }
        let (lo, hi) = ((t_first * 1e-6).log10(), t_end.log10());
        for a in [&T, &CALLS, &STEPS, &STEP] {
            a.store(0, Ordering::Relaxed);
        }
        WATCHING.store(true, Ordering::Relaxed);
        let stop = Arc::new(AtomicBool::new(false));
        let done = stop.clone();
        let thread = std::thread::spawn(move || {
            let bar = ProgressBar::new(1000);
            bar.set_style(
                ProgressStyle::with_template("run [{bar:30}] t_hat {msg}, {elapsed} elapsed").expect("valid template").progress_chars("=> "),
            );
            while !done.load(Ordering::Relaxed) {
                let t = f64::from_bits(T.load(Ordering::Relaxed));
                let frac = if t > 0.0 { ((t.log10() - lo) / (hi - lo)).clamp(0.0, 1.0) } else { 0.0 };
                bar.set_position((1000.0 * frac) as u64);
                let (steps, step) = (STEPS.load(Ordering::Relaxed), f64::from_bits(STEP.load(Ordering::Relaxed)));
                bar.set_message(format!(
                    "{t:.3e} of {t_end:.1e}, ~{steps} steps, step ~{step:.1e}, {} right-hand sides",
                    CALLS.load(Ordering::Relaxed)
                ));
                std::thread::sleep(Duration::from_millis(200));
            }
            bar.finish_and_clear();
        });
        Some(RunBar { stop, thread: Some(thread) })
    }

    /// Stops and clears the bar.
    pub fn finish(mut self) {
        self.end();
    }

    fn end(&mut self) {
        WATCHING.store(false, Ordering::Relaxed);
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for RunBar {
    fn drop(&mut self) {
        self.end();
    }
}
