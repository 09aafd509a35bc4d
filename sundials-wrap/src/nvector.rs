//! Serial `N_Vector`s owned by Rust, and slice views of SUNDIALS' vectors.

use crate::context::Context;
use crate::error::{non_null, Result};
use crate::ffi;

/// An owned serial N_Vector (`N_VNew_Serial`), freed with `N_VDestroy`.
pub(crate) struct NVector {
    pub(crate) raw: ffi::N_Vector,
    len: usize,
}

impl NVector {
    pub(crate) fn from_slice(ctx: &Context, data: &[f64]) -> Result<Self> {
        // SAFETY: allocates a vector of data.len() doubles in ctx.
        let raw = unsafe { ffi::N_VNew_Serial(data.len() as ffi::sunindextype, ctx.raw) };
        let raw = non_null(raw, "N_VNew_Serial")?;
        if ctx.optimised() {
            // SAFETY: raw is a live serial vector; this swaps its ops table
            // for the optimised kernels (csrc/vector_ops.c), which the
            // vectors that SUNDIALS clones from it inherit.
            unsafe { crate::fast::vector_ops(raw) };
        }
        let mut v = NVector { raw, len: data.len() };
        v.as_mut_slice().copy_from_slice(data);
        Ok(v)
    }

    /// Which kernels this vector's ops table holds: SUNDIALS' serial
    /// linear sum, or the optimised one installed in its place.
    pub(crate) fn kernels(&self) -> crate::Kernels {
        // SAFETY: a live vector's ops table, read only.
        let sum = unsafe { (*(*self.raw).ops).nvlinearsum }.map(|f| f as usize);
        if sum == Some(ffi::N_VLinearSum_Serial as *const () as usize) {
            crate::Kernels::Sundials
        } else {
            crate::Kernels::Optimised
        }
    }

    pub(crate) fn as_slice(&self) -> &[f64] {
        // SAFETY: the vector owns `len` contiguous doubles.
        unsafe { slice(self.raw, self.len) }
    }

    pub(crate) fn as_mut_slice(&mut self) -> &mut [f64] {
        // SAFETY: as above, and &mut self gives exclusive access.
        unsafe { slice_mut(self.raw, self.len) }
    }
}

impl Drop for NVector {
    fn drop(&mut self) {
        // SAFETY: created by N_VNew_Serial and not freed elsewhere.
        unsafe { ffi::N_VDestroy(self.raw) }
    }
}

/// A slice view of a serial vector SUNDIALS passes to a callback.
///
/// # Safety
/// `v` must be a live serial N_Vector of length `len` not aliased mutably.
pub(crate) unsafe fn slice<'a>(v: ffi::N_Vector, len: usize) -> &'a [f64] {
    if len == 0 {
        return &[];
    }
    std::slice::from_raw_parts(ffi::N_VGetArrayPointer(v), len)
}

/// # Safety
/// As [`slice`], and no other view of `v` may be alive.
pub(crate) unsafe fn slice_mut<'a>(v: ffi::N_Vector, len: usize) -> &'a mut [f64] {
    if len == 0 {
        return &mut [];
    }
    std::slice::from_raw_parts_mut(ffi::N_VGetArrayPointer(v), len)
}
