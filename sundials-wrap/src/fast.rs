//! The one place the optimised kernels (csrc/kernels.h) are installed:
//! into a vector's ops table, a band matrix's, a band linear solver of
//! their own in place of SUNLinSol_Band, CVODE's linear system `I - gamma J`
//! and its Newton solver for BDF with the band solver. Each is called only
//! for a context with the optimised kernels (`Context::optimised`). Built
//! without the cargo feature `kernels`, these make nothing (the context is
//! then never optimised) and the four kernel files are not compiled.

#[cfg(feature = "kernels")]
mod on {
    use crate::ffi;

    /// The optimised vector operations, for `v` and the vectors cloned from it.
    ///
    /// # Safety
    /// `v` is a live serial vector.
    pub(crate) unsafe fn vector_ops(v: ffi::N_Vector) {
        ffi::gs_fast_vector_ops(v);
    }
    /// The optimised band matrix operations, for `m` and its clones.
    ///
    /// # Safety
    /// `m` is a live band matrix.
    pub(crate) unsafe fn band_matrix(m: ffi::SUNMatrix) {
        ffi::gs_fast_band_matrix(m);
    }
    /// The optimised band LU as a linear solver for `m` (null on failure).
    ///
    /// # Safety
    /// `y`, `m` and `ctx` are live; `m` is a band matrix.
    pub(crate) unsafe fn band_solver(y: ffi::N_Vector, m: ffi::SUNMatrix, ctx: ffi::SUNContext) -> ffi::SUNLinearSolver {
        ffi::gs_band_solver(y, m, ctx)
    }
    /// `a = I - gamma j` from a saved band Jacobian: 0, or -1.
    ///
    /// # Safety
    /// `a` and `j` are live band matrices.
    pub(crate) unsafe fn band_linsys(a: ffi::SUNMatrix, j: ffi::SUNMatrix, gamma: f64) -> i32 {
        ffi::gs_band_linsys(a, j, gamma)
    }
    /// The optimised Newton solver for BDF with the band solver `ls` (null
    /// when `ls` is not one of [`band_solver`]'s).
    ///
    /// # Safety
    /// `y`, `ls` and `a` are live.
    pub(crate) unsafe fn newton(y: ffi::N_Vector, ls: ffi::SUNLinearSolver, a: ffi::SUNMatrix) -> ffi::SUNNonlinearSolver {
        ffi::gs_fast_newton(y, ls, a)
    }
    /// The same Newton iteration for CVODES' staggered sensitivities of
    /// `count` parameters, with the state's `ls` and `a` (null when `ls` is
    /// not one of [`band_solver`]'s).
    ///
    /// # Safety
    /// `y`, `ls` and `a` are live.
    pub(crate) unsafe fn newton_sens(count: usize, y: ffi::N_Vector, ls: ffi::SUNLinearSolver, a: ffi::SUNMatrix) -> ffi::SUNNonlinearSolver {
        ffi::gs_fast_newton_sens(count as _, y, ls, a)
    }
}

#[cfg(not(feature = "kernels"))]
mod on {
    //! Built without the kernels: nothing is installed.
    use crate::ffi;

    pub(crate) unsafe fn vector_ops(_: ffi::N_Vector) {}
    pub(crate) unsafe fn band_matrix(_: ffi::SUNMatrix) {}
    pub(crate) unsafe fn band_solver(_: ffi::N_Vector, _: ffi::SUNMatrix, _: ffi::SUNContext) -> ffi::SUNLinearSolver {
        std::ptr::null_mut()
    }
    pub(crate) unsafe fn band_linsys(_: ffi::SUNMatrix, _: ffi::SUNMatrix, _: f64) -> i32 {
        -1
    }
    pub(crate) unsafe fn newton(_: ffi::N_Vector, _: ffi::SUNLinearSolver, _: ffi::SUNMatrix) -> ffi::SUNNonlinearSolver {
        std::ptr::null_mut()
    }
    pub(crate) unsafe fn newton_sens(_: usize, _: ffi::N_Vector, _: ffi::SUNLinearSolver, _: ffi::SUNMatrix) -> ffi::SUNNonlinearSolver {
        std::ptr::null_mut()
    }
}

pub(crate) use on::*;

/// Whether this build has the optimised kernels (the cargo feature `kernels`).
pub const BUILT: bool = cfg!(feature = "kernels");
