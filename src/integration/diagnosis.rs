//! What a run says about itself: where the integrator failed
//! (docs/numerics.md, "When a run fails"), and how much of the layer creeps
//! below the regularisation's `I_min`, where the smooth joint of mu(I)
//! (docs/model.md §2) and not the rheology sets the shear rate
//! (docs/numerics.md, "I_min and the results").

use serde::Serialize;

use crate::physics::{CellState, Discretisation};

/// A cell creeps when its inertial number is below this multiple of `I_min`.
pub const CREEP_FACTOR: f64 = 10.0;

/// A cell shears when its inertial number is above this multiple of `I_min`.
const SHEAR_FACTOR: f64 = 100.0;

/// A concentration front: `phi` changes by more than this across the three
/// cells around the failing one.
const FRONT_JUMP: f64 = 0.2;

/// The cell where a step failed and the state there.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Locus {
    /// Cell index from the plate (0) down.
    pub cell: usize,
    /// Depth of its centre over the layer's depth.
    pub z_hat: f64,
    pub u_hat: f64,
    pub phi: f64,
    pub inertial_number: f64,
    /// `plug edge` (a creeping cell within two cells of a shearing one),
    /// `creep` (creeping with creeping neighbours), `front` (a
    /// concentration front in a shearing bed) or `shearing`.
    pub class: &'static str,
}

/// The cell whose weighted local error (the integrator's estimate of the
/// last step attempted, times its error weight) is largest, classified.
pub fn locus(disc: &Discretisation, y: &[f64], weighted_errors: &[f64]) -> Option<Locus> {
    let k = (0..weighted_errors.len().min(y.len()))
        .filter(|&k| weighted_errors[k].is_finite())
        .max_by(|&a, &b| {
            weighted_errors[a]
                .abs()
                .total_cmp(&weighted_errors[b].abs())
        })?;
    let cells = disc.cells(y);
    let c = disc.cell_of(k);
    let s = cells[c];
    Some(Locus {
        cell: c,
        z_hat: s.z / disc.p.depth,
        u_hat: s.u_hat,
        phi: s.phi,
        inertial_number: s.inertial_number,
        class: classify(&cells, c, disc.p.rheology.i_min),
    })
}

/// The kind of place cell `c` is (see [`Locus::class`]).
pub fn classify(cells: &[CellState], c: usize, i_min: f64) -> &'static str {
    let near = &cells[c.saturating_sub(2)..(c + 3).min(cells.len())];
    let creeps = |s: &CellState| s.inertial_number < CREEP_FACTOR * i_min;
    let shears = |s: &CellState| s.inertial_number > SHEAR_FACTOR * i_min;
    if near.iter().any(creeps) && near.iter().any(shears) {
        return "plug edge";
    }
    if creeps(&cells[c]) {
        return "creep";
    }
    let around = &cells[c.saturating_sub(1)..(c + 2).min(cells.len())];
    let (lo, hi) = around.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| (a.min(s.phi), b.max(s.phi)));
    if hi - lo > FRONT_JUMP {
        "front"
    } else {
        "shearing"
    }
}

/// The fraction of the layer (of its cells, which are equal) whose inertial
/// number is below `CREEP_FACTOR * I_min`.
pub fn creeping_fraction(disc: &Discretisation, y: &[f64]) -> f64 {
    let limit = CREEP_FACTOR * disc.p.rheology.i_min;
    let cells = disc.cells(y);
    cells.iter().filter(|s| s.inertial_number < limit).count() as f64 / cells.len().max(1) as f64
}

/// A creeping fraction of the layer above this, from [`CREEP_AFTER`] on, is
/// material: the run warns.
pub const CREEP_MATERIAL: f64 = 0.05;

/// The momentum transient is over by this `t_hat` in every built-in case
/// (docs/numerics.md, "I_min and the results").
pub const CREEP_AFTER: f64 = 10.0;

/// The warning for a run whose layer creeps, below `10 I_min`, over more
/// than [`CREEP_MATERIAL`] of its depth at an output time from
/// [`CREEP_AFTER`] on: there `rheology.i_min`, not mu(I), sets the shear
/// rate and the segregation. `fractions` are the output times with their
/// [`creeping_fraction`].
pub fn creep_warning(i_min: f64, fractions: impl IntoIterator<Item = (f64, f64)>) -> Option<String> {
    let (t, worst) = fractions.into_iter().filter(|(t, _)| *t >= CREEP_AFTER).max_by(|a, b| a.1.total_cmp(&b.1))?;
    (worst > CREEP_MATERIAL).then(|| {
        format!(
            "{:.0} % of the layer creeps (I < 10 I_min) at t_hat = {t:.3e}: there the regularisation, rheology.i_min = {i_min:e}, \
             not mu(I), sets the shear rate and the segregation; `granstokes convergence CASE --i-min` measures how much the result depends on it",
            100.0 * worst
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(i: f64, phi: f64) -> CellState {
        CellState {
            z: 0.0,
            u_hat: 0.0,
            phi,
            gamma_dot: 0.0,
            inertial_number: i,
            mu_bar: 0.0,
        }
    }

    #[test]
    fn each_class_is_recognised() {
        let i_min = 1e-8;
        let bed: Vec<CellState> = [1e-3, 1e-3, 1e-3, 1e-9, 1e-9, 1e-9, 1e-9, 1e-9]
            .iter()
            .map(|&i| cell(i, 0.0))
            .collect();
        assert_eq!(classify(&bed, 3, i_min), "plug edge");
        assert_eq!(classify(&bed, 1, i_min), "plug edge");
        assert_eq!(classify(&bed, 6, i_min), "creep");
        let front: Vec<CellState> = [1.0, 1.0, 0.5, 0.0, 0.0]
            .iter()
            .map(|&p| cell(1e-3, p))
            .collect();
        assert_eq!(classify(&front, 2, i_min), "front");
        assert_eq!(classify(&front, 4, i_min), "shearing");
    }
}
