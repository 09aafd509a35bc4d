//! What an integrator needs besides the options' vocabulary
//! ([`crate::solver_options`]): the absolute tolerance and the structure of
//! the system's Jacobian that a linear solver is made for.

use crate::error::{Error, Result};
use crate::matrix::SparsePattern;

/// Absolute tolerance: one for all components, or one per component.
#[derive(Clone, Debug, PartialEq)]
pub enum Tolerance {
    Scalar(f64),
    Vector(Vec<f64>),
}

impl Tolerance {
    /// Sets `rtol` and this tolerance through an integrator's two setters
    /// (`scalar(rtol, atol)`, `vector(rtol, atol)` with the vector made in
    /// `ctx`), checking rtol and the vector's length `n`.
    pub(crate) fn apply(
        &self,
        ctx: &crate::context::Context,
        n: usize,
        rtol: f64,
        scalar: impl FnOnce(f64, f64) -> Result<()>,
        vector: impl FnOnce(f64, &crate::nvector::NVector) -> Result<()>,
    ) -> Result<()> {
        if !(rtol > 0.0) {
            return Err(Error::Invalid(format!("rtol must be > 0, got {rtol}")));
        }
        match self {
            Tolerance::Scalar(a) => scalar(rtol, *a),
            Tolerance::Vector(v) if v.len() != n => Err(Error::Invalid(format!("atol has {} components, the system {n}", v.len()))),
            // The integrators copy the vector.
            Tolerance::Vector(v) => vector(rtol, &crate::nvector::NVector::from_slice(ctx, v)?),
        }
    }
}

/// The structure of a system's Jacobian that its linear solver is made
/// for: the unknowns, the half-bandwidths (band matrices and the band
/// preconditioner) and, for KLU, the nonzero pattern.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    pub n: usize,
    pub upper: usize,
    pub lower: usize,
    pub pattern: Option<SparsePattern>,
}

impl Shape {
    /// `n` unknowns, full.
    pub fn dense(n: usize) -> Shape {
        Shape { n, upper: n.saturating_sub(1), lower: n.saturating_sub(1), pattern: None }
    }
    /// `n` unknowns with half-bandwidths `upper` and `lower`.
    pub fn band(n: usize, upper: usize, lower: usize) -> Shape {
        Shape { n, upper, lower, pattern: None }
    }
    /// The nonzero pattern (its band's widths as well).
    pub fn sparse(pattern: SparsePattern) -> Shape {
        let (upper, lower) = pattern.bandwidths();
        Shape { n: pattern.n(), upper, lower, pattern: Some(pattern) }
    }
    /// The pattern KLU needs.
    pub(crate) fn pattern(&self) -> Result<&SparsePattern> {
        self.pattern.as_ref().ok_or_else(|| Error::Invalid("KLU needs the Jacobian's sparse pattern (Shape::sparse)".into()))
    }
}
