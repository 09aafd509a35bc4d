//! Problem assembly and time integration: a [`Scene`] becomes a [`Problem`]
//! (discretisation and initial state), which is handed to the sundials-wrap
//! integrator its [`SolverOptions`] describe. Physics code never names
//! SUNDIALS; this is the one place where the two meet.

use std::rc::Rc;
use std::time::Instant;

use sundials_wrap::par;
use sundials_wrap::{
    BandAdder, CallbackError, Cvode, Ida, Integrator, JacMatrix, JacobianKind, LinearSolver, LinearSolverKind, Method, Nonlinear, NonlinearKind,
    Preconditioner, PreconditionerKind, SolverOptions, SparsePattern, Stats, Tolerance,
};

use crate::diagnosis::Locus;
use crate::error::RunError;
use crate::fv::{Discretisation, JacobianSink, Model};
use crate::scene::Scene;

/// A scene made ready to integrate.
#[derive(Clone, Debug)]
pub struct Problem {
    pub scene: Scene,
    pub disc: Discretisation,
    pub phi0: Vec<f64>,
    pub y0: Vec<f64>,
}

impl Problem {
    pub fn new(scene: &Scene) -> Problem {
        let phi0 = scene.phi0();
        let disc = Discretisation::new(scene.params.clone(), scene.model, &phi0);
        let mut y0 = disc.initial_state(&phi0);
        if scene.model == Model::QuasiStatic {
            quasi_static_guess(&disc, &phi0, &mut y0);
        }
        Problem { scene: scene.clone(), disc, phi0, y0 }
    }
}

/// The quasi-static model has no velocity at rest: its initial velocity is
/// the steady one for the initial concentration (docs/model.md §4.2, the
/// "rhomboid" for the step profiles), which IDACalcIC then makes consistent
/// with the discrete equations.
fn quasi_static_guess(disc: &Discretisation, phi0: &[f64], y0: &mut [f64]) {
    let n = disc.n;
    let h = disc.p.depth;
    let phi = |z: f64| phi0[((z / h * n as f64) as usize).min(n - 1)];
    let faces: Vec<f64> = (1..n).map(|f| f as f64 * disc.dz).collect();
    let z: Vec<f64> = (0..n).map(|i| disc.z(i)).collect();
    let v = crate::analytic::steady_velocity(&disc.p, &phi, crate::analytic::FrictionForm::Exact, &z, &faces);
    for i in 0..n {
        y0[2 * i] = v.u[i] / disc.p.u_w;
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

pub use crate::error::Failure;

/// What a run produced, complete or not.
#[derive(Debug)]
pub struct Outcome {
    pub snapshots: Vec<Snapshot>,
    pub stats: Stats,
    /// Why the run stopped early, if it did.
    pub error: Option<Failure>,
    /// Where the integrator failed, when it did (the cell of the largest
    /// weighted local error of the step it could not take).
    pub failed_at: Option<Locus>,
    /// The automatic recoveries, in order.
    pub recoveries: Vec<Recovery>,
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

/// The default cap of the velocity's absolute tolerance, as a fraction of
/// the creep scale (docs/numerics.md, "The start from rest").
pub const CREEP_MARGIN: f64 = 0.1;

/// The default cap of `u_hat`'s absolute tolerance:
/// `CREEP_MARGIN * creep_velocity_scale`.
pub fn velocity_atol_cap(disc: &Discretisation) -> f64 {
    CREEP_MARGIN * creep_velocity_scale(disc)
}

/// The absolute tolerances actually used: `(u_hat, phi)`.
///
/// `solver.atol_u` when given; otherwise `atol`, capped by a tenth of the
/// creep scale ([`velocity_atol_cap`]). A velocity tolerance looser than
/// the creep scale lets the integrator's own errors put strain rates above
/// I_min into a bed that should be at rest, where the stress is
/// exponentially sensitive to the rate; it is what made the start from rest
/// fail at loose tolerances. At the creep scale itself, a still layer next
/// to the graded interface can chatter (a sawtooth of amplitude atol_u whose
/// strain rates straddle I_min) and stall the step size for a thousand
/// steps; a tenth of it keeps that sawtooth below I_min.
pub fn effective_atol(disc: &Discretisation, scene: &Scene) -> (f64, f64) {
    let atol = scene.solver.atol;
    let u = scene.atol_u.unwrap_or_else(|| atol.min(velocity_atol_cap(disc)));
    (u, scene.atol_phi.unwrap_or(atol))
}

/// The per-component absolute tolerances of [`effective_atol`].
fn atol_vector(disc: &Discretisation, scene: &Scene) -> Tolerance {
    let (u, phi) = effective_atol(disc, scene);
    Tolerance::Vector((0..disc.len()).map(|k| if disc.is_velocity(k) { u } else { phi }).collect())
}

/// A non-finite derivative or residual (`finite` false) means the trial
/// state left the model's domain: ask SUNDIALS for a smaller step.
fn retry_unless(finite: bool) -> sundials_wrap::CallbackResult {
    if finite {
        Ok(())
    } else {
        Err(CallbackError::Recoverable)
    }
}

fn all_finite(v: &[f64]) -> bool {
    // A count without an early exit, which the compiler vectorises (the
    // check runs after every right-hand side).
    v.iter().filter(|x| !x.is_finite()).count() == 0
}

/// Where a large two-field system's cells split for two threads (where
/// the kernels split its unknowns, `par::split`, in cells), or `None` when
/// the system is small, single-field, or the integrator runs one thread.
fn split_cells(disc: &Discretisation) -> Option<usize> {
    let two_field = disc.len() == 2 * disc.n;
    par::split(disc.len()).filter(|_| two_field).map(|h| h / 2)
}

/// `out = f(y)`, then `finish(first, part)` on each part of `out` (`first`:
/// the part's first index): for a large two-field system its two halves of
/// cells on two threads ([`split_cells`]; the same bits), else the whole.
/// True when `finish` is for every part.
fn rhs_by_halves(disc: &Discretisation, y: &[f64], out: &mut [f64], finish: impl Fn(usize, &mut [f64]) -> bool + Sync) -> bool {
    let Some(m) = split_cells(disc) else {
        disc.rhs(y, out);
        return finish(0, out);
    };
    let (lo, hi) = out.split_at_mut(2 * m);
    let (mut ok_lo, mut ok_hi) = (false, false);
    let finish = &finish;
    par::join(
        || {
            disc.rhs_cells(y, lo, 0..m);
            ok_lo = finish(0, lo);
        },
        || {
            disc.rhs_cells(y, hi, m..disc.n);
            ok_hi = finish(2 * m, hi);
        },
    );
    ok_lo && ok_hi
}

/// `ydot = f(y)` ([`rhs_by_halves`]), checked finite.
fn rhs_checked(disc: &Discretisation, y: &[f64], ydot: &mut [f64]) -> sundials_wrap::CallbackResult {
    retry_unless(rhs_by_halves(disc, y, ydot, |_, part| all_finite(part)))
}

/// What every right-hand side and residual evaluation at `t` first does:
/// stop the integration after a signal (`interrupt`), and tell the progress
/// bar where it is.
#[inline]
fn watched(t: f64) -> sundials_wrap::CallbackResult {
    if crate::interrupt::received().is_some() {
        return Err(CallbackError::Fatal);
    }
    crate::progress::note(t);
    Ok(())
}

/// SUNDIALS' band storage as the discretisation's [`JacobianSink`]: entries
/// through the band's bounds-checked index, whole columns where the model
/// writes them.
struct BandSink<'b>(BandAdder<'b>);

impl JacobianSink for BandSink<'_> {
    #[inline]
    fn add(&mut self, row: usize, col: usize, v: f64) {
        self.0.add(row, col, v)
    }
    fn band_widths(&self) -> Option<(usize, usize)> {
        Some(self.0.bandwidths())
    }
    #[inline(always)]
    fn column(&mut self, j: usize) -> &mut [f64] {
        self.0.column(j)
    }
}

/// A dense or sparse SUNDIALS matrix as a [`JacobianSink`], entry by entry.
struct MatrixSink<'a, 'b>(&'a mut JacMatrix<'b>);

impl JacobianSink for MatrixSink<'_, '_> {
    #[inline]
    fn add(&mut self, row: usize, col: usize, v: f64) {
        self.0.add(row, col, v)
    }
}

/// The discretisation's analytic Jacobian into whichever SUNDIALS matrix a
/// linear solver attached (dense, band or sparse).
pub fn fill_jacobian(disc: &Discretisation, y: &[f64], jac: &mut JacMatrix) {
    match jac.band_adder() {
        Some(mut band) => match split_cells(disc) {
            // A large two-field band in two halves of columns on two
            // threads, then the walls' terms (the same bits as jacobian()).
            Some(m) if disc.jacobian_fills_band() && band.bandwidths() == (3, 3) => {
                {
                    let (lo, hi) = band.split_at(2 * m);
                    let (mut lo, mut hi) = (BandSink(lo), BandSink(hi));
                    par::join(|| disc.band_columns_of(y, &mut lo, 0..m), || disc.band_columns_of(y, &mut hi, m..disc.n));
                }
                disc.band_walls(y, &mut BandSink(band));
            }
            _ => disc.jacobian(y, &mut BandSink(band)),
        },
        None => disc.jacobian(y, &mut MatrixSink(jac)),
    }
}

/// The threads the kernels get (`solver.threads`; 0: two where the
/// machine has two cores, unless the run is one of a batch's, which runs
/// on a thread pool of its own; never more than the machine's cores): 1
/// for a system below `par::PAR_MIN` unknowns, whose loops do not split.
pub fn kernel_threads(disc: &Discretisation, scene: &Scene) -> usize {
    if disc.len() < par::PAR_MIN {
        return 1;
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    match scene.solver.threads {
        0 if rayon::current_thread_index().is_some() => 1,
        // Never more threads than cores: two threads on one core wait
        // for each other's time slices.
        t => (if t == 0 { 2 } else { t as usize }).min(cores),
    }
}

/// Builds the CVODE integrator the scene's solver options describe.
pub fn build_integrator(disc: Rc<Discretisation>, y0: &[f64], scene: &Scene) -> Result<Cvode, sundials_wrap::Error> {
    let s = &scene.solver;
    let method = match s.integrator {
        Integrator::Adams => Method::Adams,
        _ => Method::Bdf,
    };
    let d = disc.clone();
    let mut cv = Cvode::with_kernels(s.kernels, method, 0.0, y0, move |t, y, ydot| {
        watched(t)?;
        rhs_checked(&d, y, ydot)
    })?;
    cv.set_tolerances(s.rtol, &atol_vector(&disc, scene))?;
    cv.set_max_steps(s.max_steps)?;
    cv.set_threads(kernel_threads(&disc, scene))?;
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
    let ls = linear_solver(&disc, s)?;
    let has_matrix = ls.has_matrix();
    cv.set_linear_solver(ls)?;
    cv.set_lsetup_frequency(s.lsetup_frequency)?;
    cv.set_jac_eval_frequency(s.jac_eval_frequency)?;
    cv.set_delta_gamma_max_lsetup(s.delta_gamma_max)?;
    if let Some(c) = s.nonlin_conv_coef {
        cv.set_nonlin_conv_coef(c)?;
    }
    if let Some(e) = s.eps_lin {
        cv.set_eps_lin(e)?;
    }
    if s.jacobian == JacobianKind::Analytic && has_matrix {
        // The band matrix has the discretisation's bandwidths (linear_solver()).
        cv.set_jacobian_fills_band(s.linear_solver == LinearSolverKind::Band && disc.jacobian_fills_band());
        let d = disc;
        cv.set_jacobian(move |_t, y, _fy, jac| {
            fill_jacobian(&d, y, jac);
            Ok(())
        })?;
    } else if s.jacobian == JacobianKind::Analytic {
        // GMRES with the exact product: the analytic Jacobian, formed at each
        // setup into a band array, times v.
        let band = Rc::new(std::cell::RefCell::new(BandArray::new(&disc)));
        let (d, b) = (disc, band.clone());
        cv.set_jac_times(
            move |_t, y, _fy| {
                b.borrow_mut().fill(&d, y);
                Ok(())
            },
            move |_t, _y, _fy, v, jv| {
                band.borrow().times(v, jv);
                Ok(())
            },
        )?;
    }
    Ok(cv)
}

/// The Jacobian in a plain column-major band array (for `J v` products):
/// column `j` holds rows `j - upper ..= j + lower`.
struct BandArray {
    n: usize,
    upper: usize,
    lower: usize,
    data: Vec<f64>,
}

impl BandArray {
    fn new(disc: &Discretisation) -> Self {
        let (upper, lower) = disc.bandwidths();
        let n = disc.len();
        BandArray { n, upper, lower, data: vec![0.0; n * (upper + lower + 1)] }
    }

    /// The analytic Jacobian at `y`, through the same band path as CVODE's
    /// band matrix (this array is SUNDIALS' band layout without fill-in rows).
    fn fill(&mut self, disc: &Discretisation, y: &[f64]) {
        self.data.fill(0.0);
        let (n, upper, lower) = (self.n, self.upper, self.lower);
        let mut m = JacMatrix::Band { data: &mut self.data, n, ldim: upper + lower + 1, smu: upper, upper, lower };
        fill_jacobian(disc, y, &mut m);
    }

    /// `jv = J v`.
    fn times(&self, v: &[f64], jv: &mut [f64]) {
        jv.fill(0.0);
        let w = self.upper + self.lower + 1;
        for (j, &vj) in v.iter().enumerate() {
            let col = &self.data[j * w..(j + 1) * w];
            let top = j.saturating_sub(self.upper);
            for i in top..(j + self.lower + 1).min(self.n) {
                jv[i] += col[i + self.upper - j] * vj;
            }
        }
    }
}

/// The linear solver the options describe, for this system.
fn linear_solver(disc: &Discretisation, s: &SolverOptions) -> Result<LinearSolver, sundials_wrap::Error> {
    let (upper, lower) = disc.bandwidths();
    Ok(match s.linear_solver {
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
    })
}

/// Builds IDA on the residual `F(y, y') = M y' - f(y)`, `M = diag(id)`:
/// `id = 1` everywhere for the ODE models (the same system CVODE solves), and
/// `id = 0` on the velocity rows of the quasi-static model, whose momentum
/// balance is then the algebraic `0 = f_u(y)`. The iteration matrix is
/// `cj M - J`, from the same analytic Jacobian. For the quasi-static model,
/// IDACalcIC makes the initial velocity consistent.
pub fn build_ida(disc: Rc<Discretisation>, y0: &[f64], scene: &Scene) -> Result<Ida, sundials_wrap::Error> {
    let s = &scene.solver;
    let n = disc.len();
    let quasi = disc.model == Model::QuasiStatic;
    let id: Vec<f64> = (0..n).map(|k| if quasi && disc.is_velocity(k) { 0.0 } else { 1.0 }).collect();
    let mut yp0 = vec![0.0; n];
    disc.rhs(y0, &mut yp0);
    for (v, m) in yp0.iter_mut().zip(&id) {
        *v *= m;
    }
    let (d, mask) = (disc.clone(), id.clone());
    let mut ida = Ida::with_kernels(s.kernels, 0.0, y0, &yp0, move |t, y, yp, r| {
        watched(t)?;
        // F = M y' - f(y), checked finite, by halves of cells where large.
        let residual = |first: usize, part: &mut [f64]| {
            for (k, rk) in part.iter_mut().enumerate() {
                *rk = mask[first + k] * yp[first + k] - *rk;
            }
            all_finite(part)
        };
        retry_unless(rhs_by_halves(&d, y, r, residual))
    })?;
    ida.set_tolerances(s.rtol, &atol_vector(&disc, scene))?;
    ida.set_max_steps(s.max_steps)?;
    ida.set_threads(kernel_threads(&disc, scene))?;
    if let Some(q) = s.max_order {
        ida.set_max_order(q as i32)?;
    }
    if let Some(h) = s.init_step {
        ida.set_init_step(h)?;
    }
    ida.set_id(&id)?;
    let ls = linear_solver(&disc, s)?;
    let has_matrix = ls.has_matrix();
    ida.set_linear_solver(ls)?;
    if let Some(c) = s.nonlin_conv_coef {
        ida.set_nonlin_conv_coef(c)?;
    }
    if let Some(e) = s.eps_lin {
        ida.set_eps_lin(e)?;
    }
    if s.jacobian == JacobianKind::Analytic && !has_matrix {
        // GMRES with the exact product (cj M - J) v, J formed at each setup.
        let band = Rc::new(std::cell::RefCell::new(BandArray::new(&disc)));
        let (d, b, mask) = (disc.clone(), band.clone(), id.clone());
        ida.set_jac_times(
            move |_t, _cj, y, _yp| {
                b.borrow_mut().fill(&d, y);
                Ok(())
            },
            move |_t, cj, _y, _yp, v, jv| {
                band.borrow().times(v, jv);
                for k in 0..jv.len() {
                    jv[k] = cj * mask[k] * v[k] - jv[k];
                }
                Ok(())
            },
        )?;
    }
    if s.jacobian == JacobianKind::Analytic && has_matrix {
        let (d, mask) = (disc.clone(), id);
        ida.set_jacobian(move |_t, cj, y, _yp, _r, jac| {
            fill_jacobian(&d, y, jac);
            jac.scale(-1.0);
            for (k, m) in mask.iter().enumerate() {
                if *m != 0.0 {
                    jac.add(k, k, cj);
                }
            }
            Ok(())
        })?;
    }
    if quasi {
        ida.calc_ic(scene.times[0])?;
    }
    Ok(ida)
}

/// One integrator, CVODE or IDA, behind the few calls a run needs.
enum Stepper {
    Cvode(Cvode),
    Ida(Ida),
}

impl Stepper {
    fn solve(&mut self, t: f64) -> Result<f64, sundials_wrap::Error> {
        match self {
            Stepper::Cvode(c) => c.solve(t),
            Stepper::Ida(i) => i.solve(t),
        }
    }
    fn y(&self) -> &[f64] {
        match self {
            Stepper::Cvode(c) => c.y(),
            Stepper::Ida(i) => i.y(),
        }
    }
    fn t(&self) -> f64 {
        match self {
            Stepper::Cvode(c) => c.t(),
            Stepper::Ida(i) => i.t(),
        }
    }
    fn stats(&self) -> Stats {
        match self {
            Stepper::Cvode(c) => c.stats(),
            Stepper::Ida(i) => i.stats(),
        }
    }
    fn weighted_local_errors(&self) -> Option<Vec<f64>> {
        match self {
            Stepper::Cvode(c) => c.weighted_local_errors().ok(),
            Stepper::Ida(i) => i.weighted_local_errors().ok(),
        }
    }
    /// Restarts from the last accepted state (order 1, a fresh first step)
    /// with at most `max_order` and the relative tolerance `rtol`.
    fn restart(&mut self, max_order: i32, rtol: f64, atol: &Tolerance) -> Result<(), sundials_wrap::Error> {
        let (t, y) = (self.t(), self.y().to_vec());
        match self {
            Stepper::Cvode(c) => {
                c.reinit(t, &y)?;
                c.set_max_order(max_order)?;
                c.set_tolerances(rtol, atol)
            }
            Stepper::Ida(i) => {
                let yp = i.yp().to_vec();
                i.reinit(t, &y, &yp)?;
                i.set_max_order(max_order)?;
                i.set_tolerances(rtol, atol)
            }
        }
    }
}

/// An automatic recovery: where the integrator failed, and what it went
/// on with (docs/numerics.md, "Automatic recovery").
#[derive(Clone, Debug, serde::Serialize)]
pub struct Recovery {
    pub t_hat: f64,
    pub flag: String,
    /// Where the failed step's weighted local error was largest.
    pub at: Option<Locus>,
    /// The maximum order and the relative tolerance from then on.
    pub max_order: i32,
    pub rtol: f64,
}

/// Failures that a restart from the last accepted state can get past: too
/// much work, and repeated error-test or convergence failures (CVODE's and
/// IDA's flags -1, -3 and -4).
fn recoverable(e: &sundials_wrap::Error) -> bool {
    matches!(e.flag(), Some(-1 | -3 | -4))
}

/// The next rung of the recovery ladder: one order lower, down to 2 (BDF2
/// is A-stable), then a tenfold tighter rtol, down to 1e-12.
fn next_rung(order: i32, rtol: f64) -> (i32, f64) {
    if order > 2 {
        (order.min(5) - 1, rtol)
    } else {
        (order, (rtol * 0.1).max(1e-12))
    }
}

/// Integrates `problem` through its output times, calling `on_output` with
/// the initial state and each output state as soon as it is reached (so a
/// writer keeps everything computed before a failure). A recoverable
/// failure restarts the integrator from the last accepted state one rung
/// down the recovery ladder ([`next_rung`]), at most
/// `solver.recoveries` times; each restart is kept in
/// [`Outcome::recoveries`].
pub fn simulate(problem: &Problem, on_output: &mut dyn FnMut(&Snapshot) -> Result<(), RunError>) -> Result<Outcome, RunError> {
    let start = Instant::now();
    let disc = Rc::new(problem.disc.clone());
    let scene = &problem.scene;
    let built = if scene.solver.integrator == Integrator::Ida {
        build_ida(disc, &problem.y0, scene).map(Stepper::Ida)
    } else {
        build_integrator(disc, &problem.y0, scene).map(Stepper::Cvode)
    };
    let mut cv = built.map_err(|e| RunError::Solver { t_hat: 0.0, source: e.into() })?;
    let setup_seconds = start.elapsed().as_secs_f64();
    // The quasi-static model's initial velocity is the consistent one.
    let first = Snapshot { t_hat: 0.0, y: cv.y().to_vec(), steps: 0 };
    on_output(&first)?;
    let mut snapshots = vec![first];
    let mut error = None;
    let mut failed_at = None;
    let mut recoveries: Vec<Recovery> = Vec::new();
    // The counters of the segments before the last restart.
    let mut before = Stats::default();
    let total = |before: &Stats, cv: &Stepper| {
        let mut s = before.clone();
        s.accumulate(&cv.stats());
        s
    };
    let top = if scene.solver.integrator == Integrator::Adams { 12 } else { 5 };
    let (mut order, mut rtol) = (scene.solver.max_order.map_or(top, |q| q as i32), scene.solver.rtol);
    let t0 = Instant::now();
    'times: for &t in &scene.times {
        loop {
            match cv.solve(t) {
                Ok(_) => {
                    if let Some(k) = cv.y().iter().position(|v| !v.is_finite()) {
                        let (kind, cell) = (if problem.disc.is_velocity(k) { "u_hat" } else { "phi" }, problem.disc.cell_of(k));
                        let what = format!("{kind} = {} in cell {cell}", cv.y()[k]);
                        error = Some(Failure::NonFinite { t_hat: t, what });
                        break 'times;
                    }
                    let snap = Snapshot { t_hat: t, y: cv.y().to_vec(), steps: total(&before, &cv).steps };
                    on_output(&snap)?;
                    snapshots.push(snap);
                    break;
                }
                Err(e) => {
                    if let Some(signal) = crate::interrupt::received() {
                        error = Some(Failure::Interrupted { t_hat: cv.t(), signal });
                        break 'times;
                    }
                    let at = cv.weighted_local_errors().and_then(|w| crate::diagnosis::locus(&problem.disc, cv.y(), &w));
                    if recoverable(&e) && (recoveries.len() as i64) < scene.solver.recoveries {
                        // Counted and recorded only once the restart has happened.
                        let (segment, t_failed) = (cv.stats(), cv.t());
                        let (o, r) = next_rung(order, rtol);
                        if cv.restart(o, r, &atol_vector(&problem.disc, scene)).is_ok() {
                            (order, rtol) = (o, r);
                            before.accumulate(&segment);
                            let flag = e.flag_name().unwrap_or("?").to_string();
                            recoveries.push(Recovery { t_hat: t_failed, flag, at, max_order: order, rtol });
                            continue;
                        }
                    }
                    failed_at = at;
                    error = Some(Failure::Solver(e));
                    break 'times;
                }
            }
        }
    }
    let integrate_seconds = t0.elapsed().as_secs_f64();
    let stats = total(&before, &cv);
    let t_hat_reached = match &error {
        Some(Failure::NonFinite { .. }) => snapshots.last().map_or(0.0, |s| s.t_hat),
        e => e.as_ref().and_then(|e| e.t()).unwrap_or_else(|| cv.t()),
    };
    Ok(Outcome { snapshots, stats, error, failed_at, recoveries, t_hat_reached, setup_seconds, integrate_seconds })
}

/// [`simulate`] without output callbacks.
pub fn simulate_quiet(problem: &Problem) -> Result<Outcome, RunError> {
    simulate(problem, &mut |_| Ok(()))
}
