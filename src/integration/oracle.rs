//! The test oracles on a scene's grid: the exact steady state and the
//! transient "rhomboid" of docs/model.md §4 at the cell centres (by
//! quadrature, no time stepping), and the max-norm distances of computed
//! states from them and from each other.

use crate::physics::{steady_velocity, FrictionForm, SteadyConcentration};
use crate::integration::error::RunError;
use crate::physics::Model;
use crate::physics::{InitialKind, InitialProfile};
use crate::integration::scene::Scene;
use crate::integration::solve::{Outcome, Problem, Snapshot};

/// The exact steady state on the case's grid (cell centres).
pub struct Steady {
    pub z: Vec<f64>,
    pub phi: Vec<f64>,
    /// `u` (m/s), exact friction form.
    pub u: Vec<f64>,
    /// `u` with the paper's (3.4) friction form.
    pub u_paper34: Vec<f64>,
    pub mu_c: f64,
}

impl Steady {
    /// The state, unless a value is not finite (then which, and where).
    pub fn finite(self) -> Result<Steady, RunError> {
        for (name, v) in [("phi_s", &self.phi), ("u", &self.u), ("u_paper34", &self.u_paper34)] {
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(RunError::NonFinite(format!(
                    "the steady state is not finite: {name} = {} at z = {:e} m (cell {k}); nothing was written",
                    v[k], self.z[k]
                )));
            }
        }
        Ok(self)
    }
}

/// docs/model.md §4.1–4.2 at the centres of the scene's cells.
pub fn steady_state(scene: &Scene) -> Steady {
    steady_with(scene, true)
}

/// The exact steady state, with the paper's (3.4) velocity too when
/// `paper34` (else `u_paper34` is empty). With `chi_mu = 0` the two
/// friction forms are one, and the velocity is computed once.
fn steady_with(scene: &Scene, paper34: bool) -> Steady {
    let p = &scene.params;
    let n = scene.cells;
    let z: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * p.depth / n as f64).collect();
    let frozen = scene.model == Model::Momentum;
    let sc = SteadyConcentration::new(p, scene.phibar());
    let depth = p.depth;
    // The quadrature asks for phi at increasing depths: each inversion
    // starts from the last one's root.
    let near = std::cell::Cell::new(f64::NAN);
    let phi_fn = |zz: f64| if frozen { scene.initial.at(zz / depth) } else { sc.phi_near(zz, &near) };
    let breaks: Vec<f64> = if frozen { scene.initial.breaks().iter().map(|b| b * depth).collect() } else { vec![] };
    let phi: Vec<f64> = z.iter().map(|&zz| phi_fn(zz)).collect();
    let exact = steady_velocity(p, &phi_fn, FrictionForm::Exact, &z, &breaks);
    let u_paper34 = match (paper34, p.chi_mu == 0.0) {
        (false, _) => Vec::new(),
        (true, true) => exact.u.clone(),
        (true, false) => steady_velocity(p, &phi_fn, FrictionForm::Paper34, &z, &breaks).u,
    };
    Steady { z, phi, u: exact.u, u_paper34, mu_c: exact.mu_c }
}

/// The transient ("rhomboid") velocity of figure 6a: §4.2 with the graded
/// and the inverse step profiles of the scene's mean, at depths `z`.
pub fn rhomboid(scene: &Scene, z: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let p = &scene.params;
    let phibar = match scene.initial {
        InitialProfile::Step { phi, .. } => phi,
        InitialProfile::Table { .. } => scene.phibar(),
    };
    let depth = p.depth;
    let one = |kind: InitialKind| {
        let step = InitialProfile::Step { kind, phi: phibar };
        let f = |zz: f64| step.at(zz / depth);
        let breaks: Vec<f64> = step.breaks().iter().map(|b| b * depth).collect();
        steady_velocity(p, &f, FrictionForm::Exact, z, &breaks).u
    };
    (one(InitialKind::Graded), one(InitialKind::Inverse))
}

/// Max-norm errors `(phi, u_hat)` of the final state of a run against the
/// exact steady state of docs/model.md §4 at the cell centres.
pub fn steady_errors(scene: &Scene, watch: std::sync::Arc<dyn crate::integration::solve::Watch>) -> Result<(f64, f64, Outcome, Problem), RunError> {
    let problem = Problem::new(scene);
    let outcome = crate::integration::solve::simulate_watched(&problem, watch)?;
    if let Some(e) = &outcome.error {
        return Err(RunError::Solver { t_hat: outcome.t_hat_reached, source: e.clone() });
    }
    let (ep, eu) = steady_distance(&problem, &outcome.last().y);
    Ok((ep, eu, outcome, problem))
}

/// Max-norm distances `(phi, u_hat)` of the state `y` of `problem` from the
/// exact steady state of docs/model.md §4 at the cell centres.
pub fn steady_distance(problem: &Problem, y: &[f64]) -> (f64, f64) {
    let exact = steady_with(&problem.scene, false);
    let d = &problem.disc;
    let (mut ep, mut eu) = (0.0f64, 0.0f64);
    for i in 0..d.n {
        ep = ep.max((d.phi(y, i) - exact.phi[i]).abs());
        eu = eu.max((d.u(y, i) - exact.u[i] / d.p.u_w).abs());
    }
    (ep, eu)
}

/// Max-norm differences `(u_hat, phi)` of two states on the same grid.
pub fn state_difference(p: &Problem, a: &[f64], b: &[f64]) -> (f64, f64) {
    let d = &p.disc;
    let (mut eu, mut ep) = (0.0f64, 0.0f64);
    for i in 0..d.n {
        eu = eu.max((d.u(a, i) - d.u(b, i)).abs());
        ep = ep.max((d.phi(a, i) - d.phi(b, i)).abs());
    }
    (eu, ep)
}

/// Errors of `snaps` against `reference` at the output times both reached:
/// `(max u_hat, max phi, final u_hat, final phi)`; the final ones are NaN
/// when `snaps` stopped early. The initial state (index 0) is not compared.
pub fn errors_against(p: &Problem, snaps: &[Snapshot], reference: &[Snapshot]) -> (f64, f64, f64, f64) {
    let (mut mu, mut mp) = (f64::NAN, f64::NAN);
    for (s, r) in snaps.iter().zip(reference).skip(1) {
        let (eu, ep) = state_difference(p, &s.y, &r.y);
        mu = if mu.is_nan() { eu } else { mu.max(eu) };
        mp = if mp.is_nan() { ep } else { mp.max(ep) };
    }
    if snaps.len() == reference.len() && snaps.len() > 1 {
        let (fu, fp) = state_difference(p, &snaps[snaps.len() - 1].y, &reference[reference.len() - 1].y);
        (mu, mp, fu, fp)
    } else {
        (mu, mp, f64::NAN, f64::NAN)
    }
}
