//! Solver choices, independent of any problem: the linear solver is an option
//! of the integrator, not part of the system being solved.

use crate::matrix::SparsePattern;

/// CVODE's linear multistep method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Backward differentiation formulas, orders 1-5 (stiff problems).
    Bdf,
    /// Adams-Moulton, orders 1-12 (non-stiff problems).
    Adams,
}

/// CVODE's nonlinear iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Nonlinear {
    /// Newton iteration (SUNNonlinSol_Newton, CVODE's default); needs a linear solver.
    Newton,
    /// Fixed-point (functional) iteration with `acceleration` Anderson vectors (0: none).
    FixedPoint { acceleration: usize },
}

/// Absolute tolerance: one for all components, or one per component.
#[derive(Clone, Debug, PartialEq)]
pub enum Tolerance {
    Scalar(f64),
    Vector(Vec<f64>),
}

/// Preconditioner of the iterative linear solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preconditioner {
    None,
    /// SUNDIALS' banded difference-quotient preconditioner (CVBandPrecInit), CVODE only.
    Band { upper: usize, lower: usize },
}

/// Linear solver for the Newton iteration.
#[derive(Clone, Debug, PartialEq)]
pub enum LinearSolver {
    /// Dense LU (SUNLinSol_Dense).
    Dense,
    /// Band LU (SUNLinSol_Band) with the given half-bandwidths.
    Band { upper: usize, lower: usize },
    /// Sparse LU by KLU on the given CSC pattern (needs a user Jacobian).
    Klu(SparsePattern),
    /// Restarted GMRES (SUNLinSol_SPGMR), matrix-free.
    Spgmr { max_krylov: usize, preconditioner: Preconditioner },
}

impl LinearSolver {
    /// A short name: `dense`, `band`, `klu`, `gmres`.
    pub fn name(&self) -> &'static str {
        match self {
            LinearSolver::Dense => "dense",
            LinearSolver::Band { .. } => "band",
            LinearSolver::Klu(_) => "klu",
            LinearSolver::Spgmr { .. } => "gmres",
        }
    }
    /// Whether the solver uses a matrix (and so can take a user Jacobian).
    pub fn has_matrix(&self) -> bool {
        !matches!(self, LinearSolver::Spgmr { .. })
    }
}
