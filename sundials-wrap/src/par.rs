//! Two halves of a loop on two threads, for callbacks of large systems: the
//! pool of the integrator that is running (csrc/pool.c), so that a
//! right-hand side or a Jacobian called by CVODE or IDA can split its work
//! the way the C kernels do. Outside an integrator's call, or with one
//! thread, the halves run in turn on the calling thread.

use std::any::Any;
use std::cell::UnsafeCell;
use std::os::raw::{c_int, c_void};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};

use crate::ffi;

/// Loops over this many elements or more are worth splitting (the C
/// kernels' `GS_PAR_MIN`).
pub const PAR_MIN: usize = ffi::GS_PAR_MIN as usize;

/// Where a loop over `n` elements splits for two threads, as the kernels'
/// loops do (`Some(half)`, a multiple of 8), or `None` when the loop is
/// below [`PAR_MIN`] or [`threads`] says one.
pub fn split(n: usize) -> Option<usize> {
    // SAFETY: gs_half is a pure function of n (the kernels' own split).
    (n >= PAR_MIN && threads() == 2).then(|| unsafe { ffi::gs_half(n as ffi::sunindextype) } as usize)
}

/// How many threads [`join`] would use now: 2 inside a call of an
/// integrator that has two ([`crate::Cvode::set_threads`]), else 1.
pub fn threads() -> usize {
    // SAFETY: reads the calling thread's current pool.
    unsafe { ffi::gs_pool_threads() as usize }
}

struct Job<A, B> {
    a: UnsafeCell<Option<A>>,
    b: UnsafeCell<Option<B>>,
    panics: [UnsafeCell<Option<Box<dyn Any + Send>>>; 2],
}

/// Half 0 runs `a`, half 1 `b`; each touches only its own cells of the job.
extern "C" fn run_half<A: FnOnce() + Send, B: FnOnce() + Send>(ctx: *mut c_void, half: c_int) {
    // SAFETY: ctx is the Job that join keeps alive until both halves have
    // returned; half 0 and half 1 use disjoint fields (a and panics[0], b
    // and panics[1]), each exactly once.
    let job = unsafe { &*(ctx as *const Job<A, B>) };
    let h = (half != 0) as usize;
    let result = if h == 0 {
        let f = unsafe { (*job.a.get()).take() };
        catch_unwind(AssertUnwindSafe(|| f.map(|f| f())))
    } else {
        let f = unsafe { (*job.b.get()).take() };
        catch_unwind(AssertUnwindSafe(|| f.map(|f| f())))
    };
    if let Err(p) = result {
        unsafe { *job.panics[h].get() = Some(p) };
    }
}

/// Runs `a` and `b`, on two threads where [`threads`] says two (`b` on the
/// pool's worker), else one after the other; returns when both have. A
/// panic in either is caught on its thread and resumed here, after both.
pub fn join<A: FnOnce() + Send, B: FnOnce() + Send>(a: A, b: B) {
    if threads() < 2 {
        a();
        b();
        return;
    }
    let job = Job { a: UnsafeCell::new(Some(a)), b: UnsafeCell::new(Some(b)), panics: [UnsafeCell::new(None), UnsafeCell::new(None)] };
    // SAFETY: run_half matches gs_par2's job type; job outlives the call.
    unsafe { ffi::gs_par2(Some(run_half::<A, B>), &job as *const Job<A, B> as *mut c_void) };
    for p in job.panics {
        if let Some(p) = p.into_inner() {
            resume_unwind(p);
        }
    }
}
