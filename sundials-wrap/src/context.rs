//! The SUNDIALS context (`SUNContext`), owned by exactly one integrator,
//! and the one place that says which kernels the objects made in it get.

use std::ptr;

use crate::error::{check, Package, Result};
use crate::ffi;
use crate::solver_options::Kernels;

pub(crate) struct Context {
    pub(crate) raw: ffi::SUNContext,
    /// The kernels of every vector, band matrix and band solver made in
    /// this context (given once, at creation).
    pub(crate) kernels: Kernels,
}

impl Context {
    pub(crate) fn new(kernels: Kernels) -> Result<Self> {
        let mut raw: ffi::SUNContext = ptr::null_mut();
        // SAFETY: SUNContext_Create writes a new context into `raw`; the
        // communicator is unused without MPI.
        let rc = unsafe { ffi::SUNContext_Create(ffi::comm_no_mpi(), &mut raw) };
        check(Package::Generic, rc, "SUNContext_Create")?;
        crate::error::non_null(raw, "SUNContext_Create")?;
        Ok(Context { raw, kernels })
    }
}

impl Context {
    /// Whether objects made here get sundials-wrap's optimised kernels.
    pub(crate) fn optimised(&self) -> bool {
        self.kernels == Kernels::Optimised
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
