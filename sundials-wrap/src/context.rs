//! The SUNDIALS context (`SUNContext`), owned by exactly one integrator.

use std::ptr;

use crate::error::{check, Package, Result};
use crate::ffi;

pub(crate) struct Context {
    pub(crate) raw: ffi::SUNContext,
}

impl Context {
    pub(crate) fn new() -> Result<Self> {
        let mut raw: ffi::SUNContext = ptr::null_mut();
        // SAFETY: SUNContext_Create writes a new context into `raw`; the
        // communicator is unused without MPI.
        let rc = unsafe { ffi::SUNContext_Create(ffi::comm_no_mpi(), &mut raw) };
        check(Package::Generic, rc, "SUNContext_Create")?;
        crate::error::non_null(raw, "SUNContext_Create")?;
        Ok(Context { raw })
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
