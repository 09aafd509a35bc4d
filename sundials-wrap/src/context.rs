//! The SUNDIALS context (`SUNContext`), owned by exactly one integrator,
//! and the one place that says which kernels the objects made in it get
//! and whether they may use a second thread (the pool of `csrc/pool.c`).

use std::ptr;

use crate::error::{check, Package, Result};
use crate::ffi;
use crate::solver_options::Kernels;

pub(crate) struct Context {
    pub(crate) raw: ffi::SUNContext,
    /// The kernels of every vector, band matrix and band solver made in
    /// this context (given once, at creation).
    pub(crate) kernels: Kernels,
    /// The second thread's pool, when the integrator may use two threads.
    pool: Option<Pool>,
}

/// A `GsPool` (csrc/pool.c): owned here, freed (its thread joined) on drop.
struct Pool(*mut ffi::GsPool);

impl Drop for Pool {
    fn drop(&mut self) {
        // SAFETY: made by gs_pool_new, freed once; no job is in flight (jobs
        // run only inside a call that borrows the owner).
        unsafe { ffi::gs_pool_free(self.0) }
    }
}

/// While alive (one call into the integrator), the calling thread's
/// current pool is the context's (gs_pool_enter), and with the optimised
/// kernels it flushes subnormal numbers to zero (gs_flush_subnormals);
/// restores both on drop.
pub(crate) struct CallScope {
    pool: Option<*mut ffi::GsPool>,
    fp: Option<std::os::raw::c_uint>,
}

impl Drop for CallScope {
    fn drop(&mut self) {
        // SAFETY: restore what gs_pool_enter and gs_flush_subnormals
        // returned, on the same thread.
        if let Some(prev) = self.pool {
            unsafe { ffi::gs_pool_leave(prev) }
        }
        if let Some(fp) = self.fp {
            unsafe { ffi::gs_fp_restore(fp) }
        }
    }
}

impl Context {
    pub(crate) fn new(kernels: Kernels) -> Result<Self> {
        let mut raw: ffi::SUNContext = ptr::null_mut();
        // SAFETY: SUNContext_Create writes a new context into `raw`; the
        // communicator is unused without MPI.
        let rc = unsafe { ffi::SUNContext_Create(ffi::comm_no_mpi(), &mut raw) };
        check(Package::Generic, rc, "SUNContext_Create")?;
        crate::error::non_null(raw, "SUNContext_Create")?;
        Ok(Context { raw, kernels, pool: None })
    }
}

impl Context {
    /// Whether objects made here get sundials-wrap's optimised kernels.
    pub(crate) fn optimised(&self) -> bool {
        self.kernels == Kernels::Optimised
    }

    /// Lets the kernels use two threads (`threads >= 2`: a pool, whose
    /// thread starts when a loop first splits) or one.
    pub(crate) fn set_threads(&mut self, threads: usize) -> Result<()> {
        if threads < 2 {
            self.pool = None;
        } else if self.pool.is_none() {
            // SAFETY: no arguments; NULL only when out of memory.
            let p = crate::error::non_null(unsafe { ffi::gs_pool_new() }, "gs_pool_new")?;
            self.pool = Some(Pool(p));
        }
        Ok(())
    }

    /// How many threads the kernels may use (1 or 2).
    pub(crate) fn threads(&self) -> usize {
        if self.pool.is_some() {
            2
        } else {
            1
        }
    }

    /// Around each call into the integrator: makes the pool (if any) the
    /// calling thread's current one, and with the optimised kernels flushes
    /// subnormals to zero, while the scope lives.
    pub(crate) fn enter(&self) -> CallScope {
        // SAFETY: the pool lives as long as self, which the scope's user
        // borrows for the call; the mode calls touch only this thread.
        let pool = self.pool.as_ref().map(|p| unsafe { ffi::gs_pool_enter(p.0) });
        let fp = self.optimised().then(|| unsafe { ffi::gs_flush_subnormals() });
        CallScope { pool, fp }
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: created by SUNContext_Create; every object made in it has
        // been freed before (the owner drops the context last).
        unsafe {
            ffi::SUNContext_Free(&mut self.raw);
        }
    }
}
