//! Linear and nonlinear solver objects, shared by CVODE and IDA.

use std::os::raw::c_int;

use crate::context::Context;
use crate::error::{non_null, Error, Result};
use crate::ffi;
use crate::matrix::Matrix;
use crate::nvector::NVector;
use crate::options::{LinearSolver, Preconditioner};

/// An owned SUNLinearSolver, freed after the integrator memory that used it.
pub(crate) struct LinSol(pub(crate) ffi::SUNLinearSolver);
impl Drop for LinSol {
    fn drop(&mut self) {
        // SAFETY: made by a SUNLinSol_* constructor; freed once.
        unsafe {
            ffi::SUNLinSolFree(self.0);
        }
    }
}

/// An owned SUNNonlinearSolver.
pub(crate) struct NonlinSol(pub(crate) ffi::SUNNonlinearSolver);
impl Drop for NonlinSol {
    fn drop(&mut self) {
        // SAFETY: made by a SUNNonlinSol_* constructor; freed once.
        unsafe {
            ffi::SUNNonlinSolFree(self.0);
        }
    }
}

/// Makes the matrix (if any) and the linear solver for `ls`.
pub(crate) fn make(ctx: &Context, y: &NVector, n: usize, ls: &LinearSolver) -> Result<(Option<Matrix>, LinSol)> {
    let c = ctx.raw;
    // SAFETY (all constructors below): y, the matrix and ctx are live.
    Ok(match ls {
        LinearSolver::Dense => {
            let m = Matrix::dense(ctx, n)?;
            let r = unsafe { ffi::SUNLinSol_Dense(y.raw, m.raw, c) };
            (Some(m), LinSol(non_null(r, "SUNLinSol_Dense")?))
        }
        LinearSolver::Band { upper, lower } => {
            let m = Matrix::band(ctx, n, *upper, *lower)?;
            let r = unsafe { ffi::SUNLinSol_Band(y.raw, m.raw, c) };
            let r = non_null(r, "SUNLinSol_Band")?;
            // SAFETY: r is a live SUNLinSol_Band; its setup and solve become
            // the shim's band LU (csrc/shim.c), same storage and pivots.
            unsafe { ffi::gs_fast_band_solver(r) };
            (Some(m), LinSol(r))
        }
        LinearSolver::Klu(p) => {
            if p.n() != n {
                return Err(Error::Invalid(format!("sparse pattern is {0}x{0}, the system has {n} unknowns", p.n())));
            }
            let m = Matrix::sparse(ctx, p)?;
            let r = unsafe { ffi::SUNLinSol_KLU(y.raw, m.raw, c) };
            (Some(m), LinSol(non_null(r, "SUNLinSol_KLU")?))
        }
        LinearSolver::Spgmr { max_krylov, preconditioner } => {
            let pt = match preconditioner {
                Preconditioner::None => ffi::SUN_PREC_NONE,
                Preconditioner::Band { .. } => ffi::SUN_PREC_LEFT,
            };
            let r = unsafe { ffi::SUNLinSol_SPGMR(y.raw, pt as c_int, *max_krylov as c_int, c) };
            (None, LinSol(non_null(r, "SUNLinSol_SPGMR")?))
        }
    })
}
