//! Problem assembly and time integration: a validated case becomes a
//! [`Problem`] (parameters, discretisation, initial state), which is handed
//! to a sundials-wrap integrator chosen by the `solver.*` options. Physics
//! code never names SUNDIALS; this is the one place where the two meet.

use std::rc::Rc;
use std::time::Instant;

use sundials_wrap::{CallbackError, Cvode, LinearSolver, Method, Nonlinear, Preconditioner, SparsePattern, Stats, Tolerance};

use crate::case::{Case, Integrator, JacobianKind, LinearSolverKind, ModelKind, NonlinearKind, PreconditionerKind};
use crate::error::{InputError, RunError};
use crate::fv::Discretisation;
use crate::initial::initial_phi;
use crate::params::Params;

/// A case made ready to integrate.
#[derive(Clone, Debug)]
pub struct Problem {
    pub case: Case,
    pub params: Params,
    pub model: ModelKind,
    pub disc: Discretisation,
    pub phi0: Vec<f64>,
    pub y0: Vec<f64>,
}

impl Problem {
    pub fn new(case: &Case) -> Result<Problem, InputError> {
        case.validate()?;
        let params = Params::new(case);
        let n = case.grid.cells as usize;
        let phi0 = initial_phi(case, n)?;
        let model = case.resolved_model();
        let disc = Discretisation::new(params.clone(), model, &phi0);
        let y0 = disc.initial_state(&phi0);
        Ok(Problem { case: case.clone(), params, model, disc, phi0, y0 })
    }
}

/// The state at one output time.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub t_hat: f64,
    pub y: Vec<f64>,
    /// Steps taken so far.
    pub steps: i64,
}

/// What a run produced, complete or not.
#[derive(Debug)]
pub struct Outcome {
    pub snapshots: Vec<Snapshot>,
    pub stats: Stats,
    /// The solver failure, if the run stopped early.
    pub error: Option<sundials_wrap::Error>,
    pub t_hat_reached: f64,
    pub setup_seconds: f64,
    pub integrate_seconds: f64,
}

impl Outcome {
    pub fn ok(&self) -> bool {
        self.error.is_none()
    }
    pub fn last(&self) -> &Snapshot {
        self.snapshots.last().expect("the initial state is always a snapshot")
    }
}

/// The creep scale of the velocity: the change of `u_hat` across one cell
/// at the inertial number `I_min`, for the largest grains at the plate's
/// pressure (the smallest shear rate that I_min can mean),
/// `I_min sqrt(p_w/rho) / d_l * dz / u_w`.
pub fn creep_velocity_scale(disc: &Discretisation) -> f64 {
    let p = &disc.p;
    p.rheology.i_min * (p.p_w / p.rho).sqrt() / p.d_l * disc.dz / p.u_w
}

/// The absolute tolerances actually used: `(u_hat, phi)`.
///
/// `solver.atol_u` when given; otherwise `atol`, capped by the creep scale.
/// A velocity tolerance looser than that lets the integrator's own errors
/// put strain rates above I_min into a bed that should be at rest, where
/// the stress is exponentially sensitive to the rate; it is what made the
/// start from rest fail at loose tolerances (README, "The start from rest").
pub fn effective_atol(disc: &Discretisation, case: &Case) -> (f64, f64) {
    let s = &case.solver;
    let u = s.atol_u.unwrap_or_else(|| s.atol.min(creep_velocity_scale(disc)));
    (u, s.atol_phi.unwrap_or(s.atol))
}

/// Builds the CVODE integrator the `solver.*` options describe.
pub fn build_integrator(disc: Rc<Discretisation>, y0: &[f64], case: &Case) -> Result<Cvode, sundials_wrap::Error> {
    let s = &case.solver;
    let method = match s.integrator {
        Integrator::Bdf => Method::Bdf,
        Integrator::Adams => Method::Adams,
    };
    let d = disc.clone();
    let mut cv = Cvode::new(method, 0.0, y0, move |_t, y, ydot| {
        d.rhs(y, ydot);
        // A non-finite derivative means the trial state left the model's
        // domain: ask CVODE for a smaller step.
        if ydot.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(CallbackError::Recoverable)
        }
    })?;
    let (atol_u, atol_phi) = effective_atol(&disc, case);
    let atol: Vec<f64> = (0..disc.len()).map(|k| if disc.is_velocity(k) { atol_u } else { atol_phi }).collect();
    cv.set_tolerances(s.rtol, &Tolerance::Vector(atol))?;
    cv.set_max_steps(s.max_steps)?;
    if let Some(q) = s.max_order {
        cv.set_max_order(q as i32)?;
    }
    if let Some(h) = s.init_step {
        cv.set_init_step(h)?;
    }
    if s.nonlinear == NonlinearKind::FixedPoint {
        cv.set_nonlinear(Nonlinear::FixedPoint { acceleration: 0 })?;
        return Ok(cv);
    }
    let (upper, lower) = disc.bandwidths();
    let ls = match s.linear_solver {
        LinearSolverKind::Band => LinearSolver::Band { upper, lower },
        LinearSolverKind::Dense => LinearSolver::Dense,
        LinearSolverKind::Klu => LinearSolver::Klu(SparsePattern::from_entries(disc.len(), disc.stencil())?),
        LinearSolverKind::Gmres => LinearSolver::Spgmr {
            max_krylov: 30,
            preconditioner: match s.preconditioner {
                PreconditionerKind::Band => Preconditioner::Band { upper, lower },
                PreconditionerKind::None => Preconditioner::None,
            },
        },
    };
    let has_matrix = ls.has_matrix();
    cv.set_linear_solver(ls)?;
    if s.jacobian == JacobianKind::Analytic && has_matrix {
        let d = disc;
        cv.set_jacobian(move |_t, y, _fy, jac| {
            d.jacobian(y, jac);
            Ok(())
        })?;
    }
    Ok(cv)
}

/// Integrates `problem` through its output times, calling `on_output` with
/// the initial state and each output state as soon as it is reached (so a
/// writer keeps everything computed before a failure).
pub fn simulate(problem: &Problem, on_output: &mut dyn FnMut(&Snapshot) -> Result<(), RunError>) -> Result<Outcome, RunError> {
    let start = Instant::now();
    let disc = Rc::new(problem.disc.clone());
    let mut cv = build_integrator(disc, &problem.y0, &problem.case)
        .map_err(|e| RunError::Solver { t_hat: 0.0, source: e })?;
    let setup_seconds = start.elapsed().as_secs_f64();
    let first = Snapshot { t_hat: 0.0, y: problem.y0.clone(), steps: 0 };
    on_output(&first)?;
    let mut snapshots = vec![first];
    let mut error = None;
    let t0 = Instant::now();
    for &t in &problem.case.output.times {
        match cv.solve(t) {
            Ok(_) => {
                let snap = Snapshot { t_hat: t, y: cv.y().to_vec(), steps: cv.stats().steps };
                on_output(&snap)?;
                snapshots.push(snap);
            }
            Err(e) => {
                error = Some(e);
                break;
            }
        }
    }
    let integrate_seconds = t0.elapsed().as_secs_f64();
    let stats = cv.stats();
    let t_hat_reached = error.as_ref().and_then(|e| e.t()).unwrap_or_else(|| cv.t());
    Ok(Outcome { snapshots, stats, error, t_hat_reached, setup_seconds, integrate_seconds })
}

/// [`simulate`] without output callbacks.
pub fn simulate_quiet(problem: &Problem) -> Result<Outcome, RunError> {
    simulate(problem, &mut |_| Ok(()))
}
