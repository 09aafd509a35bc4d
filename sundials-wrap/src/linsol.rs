//! Linear and nonlinear solver objects, shared by CVODE and IDA.

use std::os::raw::c_int;

use crate::context::Context;
use crate::error::{non_null, Error, Result};
use crate::ffi;
use crate::matrix::Matrix;
use crate::nvector::NVector;
use crate::options::Shape;
use crate::solver_options::{LinearSolverKind, PreconditionerKind};

/// The Krylov subspace of GMRES (SUNLinSol_SPGMR's `maxl`).
pub const MAX_KRYLOV: usize = 30;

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

/// Makes the matrix (if any) and the linear solver of `kind` for a
/// system of `shape` (GMRES with the preconditioner `prec`).
/// Makes the Newton iteration's linear solver (and matrix) for a system
/// of `n` unknowns and `shape`, once (`attached`: one already is), keeping
/// KLU's pattern in `pattern` for the Jacobian callback; `set` hands it to
/// the integrator (its `SetLinearSolver`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn attach(
    ctx: &Context,
    y: &NVector,
    n: usize,
    attached: bool,
    pattern: &mut Option<crate::matrix::SparsePattern>,
    (kind, prec): (LinearSolverKind, PreconditionerKind),
    shape: &Shape,
    set: impl FnOnce(ffi::SUNLinearSolver, ffi::SUNMatrix) -> Result<()>,
) -> Result<(Option<Matrix>, LinSol)> {
    if attached {
        return Err(Error::Invalid("the linear solver can be attached once".into()));
    }
    if shape.n != n {
        return Err(Error::Invalid(format!("the linear solver's shape has {} unknowns, the system {n}", shape.n)));
    }
    if kind == LinearSolverKind::Klu {
        *pattern = Some(shape.pattern()?.clone());
    }
    let (mat, lsol) = make(ctx, y, kind, prec, shape)?;
    set(lsol.0, mat.as_ref().map_or(std::ptr::null_mut(), |m| m.raw))?;
    Ok((mat, lsol))
}

/// A user Jacobian needs a matrix-based linear solver, attached first.
pub(crate) fn takes_jacobian(linear: Option<LinearSolverKind>) -> Result<()> {
    match linear {
        Some(LinearSolverKind::Gmres) => Err(Error::Invalid("a user Jacobian needs a matrix; linear solver gmres has none".into())),
        Some(_) => Ok(()),
        None => Err(Error::Invalid("attach a linear solver before the Jacobian".into())),
    }
}

pub(crate) fn make(ctx: &Context, y: &NVector, kind: LinearSolverKind, prec: PreconditionerKind, shape: &Shape) -> Result<(Option<Matrix>, LinSol)> {
    let c = ctx.raw;
    let n = shape.n;
    // SAFETY (all constructors below): y, the matrix and ctx are live.
    Ok(match kind {
        LinearSolverKind::Dense => {
            let m = Matrix::dense(ctx, n)?;
            let r = unsafe { ffi::SUNLinSol_Dense(y.raw, m.raw, c) };
            (Some(m), LinSol(non_null(r, "SUNLinSol_Dense")?))
        }
        LinearSolverKind::Band => {
            let m = Matrix::band(ctx, n, shape.upper, shape.lower)?;
            let r = if ctx.optimised() {
                // The optimised band LU (csrc/band_lu.c), a solver of its own
                // in the matrix's storage.
                non_null(unsafe { crate::fast::band_solver(y.raw, m.raw, c) }, "gs_band_solver")?
            } else {
                non_null(unsafe { ffi::SUNLinSol_Band(y.raw, m.raw, c) }, "SUNLinSol_Band")?
            };
            (Some(m), LinSol(r))
        }
        LinearSolverKind::Klu => {
            let p = shape.pattern()?;
            if p.n() != n {
                return Err(Error::Invalid(format!("sparse pattern is {0}x{0}, the system has {n} unknowns", p.n())));
            }
            let m = Matrix::sparse(ctx, p)?;
            let r = unsafe { ffi::SUNLinSol_KLU(y.raw, m.raw, c) };
            (Some(m), LinSol(non_null(r, "SUNLinSol_KLU")?))
        }
        LinearSolverKind::Gmres => {
            let pt = match prec {
                PreconditionerKind::None => ffi::SUN_PREC_NONE,
                PreconditionerKind::Band => ffi::SUN_PREC_LEFT,
            };
            let r = unsafe { ffi::SUNLinSol_SPGMR(y.raw, pt as c_int, MAX_KRYLOV as c_int, c) };
            (None, LinSol(non_null(r, "SUNLinSol_SPGMR")?))
        }
    })
}

/// A linear solver's short name: `dense`, `band`, `klu`, `gmres`.
pub(crate) fn name(kind: LinearSolverKind) -> &'static str {
    match kind {
        LinearSolverKind::Dense => "dense",
        LinearSolverKind::Band => "band",
        LinearSolverKind::Klu => "klu",
        LinearSolverKind::Gmres => "gmres",
    }
}

// The optimised band LU's own tests (kernel_tests.rs has the others).
#[cfg(all(test, feature = "kernels"))]
mod tests {
    use super::*;

    /// The optimised band LU (installed into every SUNLinSol_Band) solves
    /// `A x = b` to rounding, row interchanges included: `A` has small
    /// diagonals at every third row (of all rows, of the top or the bottom
    /// half only, or of none), so that partial pivoting swaps rows there
    /// (the two-chain LU's solve goes without interchanges in a half that
    /// has none), and the solution is checked against the `x` that made `b`
    /// (condition numbers 3e1 … 7e2 here, so 1e-12 is a loose bound on
    /// rounding, and a wrong factor or pivot gives O(1) errors).
    #[test]
    fn band_lu_solves_with_row_interchanges() {
        let ctx = Context::new(crate::Kernels::Optimised).unwrap();
        let cases = [(400usize, 3usize, 3usize), (64, 3, 3), (65, 3, 3), (101, 3, 3), (57, 1, 1), (60, 1, 2), (9, 3, 3), (5, 4, 4)];
        let halves = [(true, true), (true, false), (false, true), (false, false)];
        for (&(n, upper, lower), &(top, bottom)) in cases.iter().flat_map(|c| halves.iter().map(move |h| (c, h))) {
            let small = |i: usize| i % 3 == 1 && if 2 * i < n { top } else { bottom };
            let entry = |i: usize, j: usize| -> f64 {
                if i == j {
                    if small(i) { 0.05 } else { 4.0 + (i % 5) as f64 }
                } else {
                    ((3 * i + 7 * j) % 11) as f64 / 11.0 - 0.45
                }
            };
            let inside = |i: usize, j: usize| j <= i + upper && i <= j + lower;
            let x_true: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).sin() + 0.5).collect();
            let b: Vec<f64> = (0..n)
                .map(|i| (0..n).filter(|&j| inside(i, j)).map(|j| entry(i, j) * x_true[j]).sum())
                .collect();
            let y = NVector::from_slice(&ctx, &b).unwrap();
            let (m, ls) = make(&ctx, &y, LinearSolverKind::Band, PreconditionerKind::None, &Shape::band(n, upper, lower)).unwrap();
            let m = m.unwrap();
            for j in 0..n {
                for i in 0..n {
                    if inside(i, j) {
                        // SAFETY: (i, j) lies in the band of the live matrix m.
                        unsafe { *ffi::gs_band_element(m.raw, i as _, j as _) = entry(i, j) };
                    }
                }
            }
            let x = NVector::from_slice(&ctx, &vec![0.0; n]).unwrap();
            // SAFETY: ls, m, x and y are live and of matching sizes.
            let (setup, solve) = unsafe { (ffi::SUNLinSolSetup(ls.0, m.raw), ffi::SUNLinSolSolve(ls.0, m.raw, x.raw, y.raw, 0.0)) };
            assert_eq!((setup, solve), (0, 0), "n {n}, bands {upper}/{lower}, small diagonals top {top} bottom {bottom}");
            let err = x.as_slice().iter().zip(&x_true).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            eprintln!("n {n}, bands {upper}/{lower}, small diagonals top {top} bottom {bottom}: max error {err:e}");
            assert!(err < 1e-12, "n {n}, bands {upper}/{lower}, small diagonals top {top} bottom {bottom}: max error {err:e}");
            // In place (x and b the same vector): the same solution.
            // SAFETY: as above.
            assert_eq!(unsafe { ffi::SUNLinSolSolve(ls.0, m.raw, y.raw, y.raw, 0.0) }, 0);
            assert!(y.as_slice().iter().zip(x.as_slice()).all(|(a, b)| a == b), "n {n}, bands {upper}/{lower}: in place differs");
        }
    }
    /// The optimised `I - gamma J` from a saved Jacobian without fill-in room
    /// (the band path of `cvode.rs`'s `cv_linsys`) equals, bit for bit on
    /// the band, SUNDIALS' own band copy and `SUNMatScaleAddI` (CVODE's
    /// path), and refuses matrices of other widths.
    #[test]
    fn band_linsys_equals_copy_and_scale_add_identity() {
        let ctx = Context::new(crate::Kernels::Optimised).unwrap();
        for &(n, upper, lower) in &[(40usize, 3usize, 3usize), (9, 1, 2), (5, 4, 4)] {
            let saved = Matrix::band_without_fill(&ctx, n, upper, lower).unwrap();
            let (a, theirs) = (Matrix::band(&ctx, n, upper, lower).unwrap(), Matrix::band(&ctx, n, upper, lower).unwrap());
            let inside = |i: usize, j: usize| j <= i + upper && i <= j + lower;
            for j in 0..n {
                for i in (0..n).filter(|&i| inside(i, j)) {
                    let v = ((5 * i + 3 * j) % 13) as f64 / 7.0 - 0.9;
                    // SAFETY: (i, j) lies in the band of both live matrices.
                    unsafe {
                        *ffi::gs_band_element(saved.raw, i as _, j as _) = v;
                        *ffi::gs_band_element(theirs.raw, i as _, j as _) = v;
                    }
                }
            }
            let gamma = 0.37;
            // SAFETY: live band matrices of the same n and widths.
            unsafe {
                assert_eq!(ffi::gs_band_linsys(a.raw, saved.raw, gamma), 0);
                assert_eq!(ffi::SUNMatScaleAddI_Band(-gamma, theirs.raw), 0);
            }
            for j in 0..n {
                for i in (0..n).filter(|&i| inside(i, j)) {
                    // SAFETY: as above.
                    let (x, y) = unsafe { (*ffi::gs_band_element(a.raw, i as _, j as _), *ffi::gs_band_element(theirs.raw, i as _, j as _)) };
                    assert_eq!(x.to_bits(), y.to_bits(), "n {n}, ({i}, {j}): {x} against {y}");
                }
            }
            let other = Matrix::band(&ctx, n, upper, lower.saturating_sub(1)).unwrap();
            // SAFETY: live band matrices (of different widths: refused).
            assert_eq!(unsafe { ffi::gs_band_linsys(other.raw, saved.raw, gamma) }, -1);
        }
    }
}
