//! Problem assembly and time integration: a [`Scene`] becomes a [`Problem`]
//! (discretisation and initial state), which is handed to the sundials-wrap
//! integrator its [`SolverOptions`] describe. Physics code never names
//! SUNDIALS; this is the one place where the two meet.

use std::rc::Rc;
use std::sync::Arc;
use std::time::Instant;

use sundials_wrap::par;
use sundials_wrap::{BandAdder, CallbackError, CallbackResult, JacMatrix, Start, Stats, System, TimeStepper, Tolerance};

use crate::integration::diagnosis::Locus;
use crate::integration::error::RunError;
use crate::physics::{all_finite, Discretisation, JacobianSink, Model};
use crate::integration::scene::Scene;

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
    for (i, u) in quasi_static_velocity(disc, phi0).into_iter().enumerate() {
        y0[2 * i] = u;
    }
}

/// `u_hat` at the cell centres of the balanced momentum for the cells'
/// concentrations `phi` (docs/model.md §4.2, `phi` constant in each cell):
/// the velocity a layer relaxes to while its concentration holds still.
pub fn quasi_static_velocity(disc: &Discretisation, phi: &[f64]) -> Vec<f64> {
    let n = disc.n;
    let h = disc.p.depth;
    let at = |z: f64| phi[((z / h * n as f64) as usize).min(n - 1)];
    let faces: Vec<f64> = (1..n).map(|f| f as f64 * disc.dz).collect();
    let z: Vec<f64> = (0..n).map(|i| disc.z(i)).collect();
    let v = crate::physics::steady_velocity(&disc.p, &at, crate::physics::FrictionForm::Exact, &z, &faces);
    v.u.iter().map(|u| u / disc.p.u_w).collect()
}

/// The state at one output time.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub t_hat: f64,
    pub y: Vec<f64>,
    /// Steps taken so far.
    pub steps: i64,
    /// The forward sensitivities `dy/dp_i` at this time, one vector per
    /// parameter, in a sensitivity run (`sensitivity`); `None` otherwise.
    pub sens: Option<Vec<Vec<f64>>>,
}

pub use crate::integration::error::Failure;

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
pub(crate) fn rhs_checked(disc: &Discretisation, y: &[f64], ydot: &mut [f64]) -> sundials_wrap::CallbackResult {
    retry_unless(rhs_by_halves(disc, y, ydot, |_, part| all_finite(part)))
}

/// What a run consults while it integrates, from the integrator's
/// callbacks (on any thread): whether it is to stop (a signal, for the
/// command line; Ctrl-C in Python) and where it is (a progress bar). It is
/// the caller's: the integration layer holds no state of its own.
pub trait Watch: Send + Sync {
    /// The signal that asks the run to stop, once one has.
    fn stop(&self) -> Option<i32>;
    /// The integrator evaluated its right-hand side at `t_hat`.
    fn note(&self, _t_hat: f64) {}
}

/// A run nobody stops or watches (tests, benchmarks).
pub struct Unwatched;

impl Watch for Unwatched {
    fn stop(&self) -> Option<i32> {
        None
    }
}

/// What a caller of [`run`] gives it: the [`Watch`], and what to do with
/// each output state as soon as it is reached (the initial one first; an
/// error stops the run).
pub trait Observer {
    fn watch(&self) -> Arc<dyn Watch>;
    fn output(&mut self, _disc: &Discretisation, _s: &Snapshot) -> Result<(), RunError> {
        Ok(())
    }
}

/// An [`Observer`] that only watches.
pub struct Watching(pub Arc<dyn Watch>);

impl Observer for Watching {
    fn watch(&self) -> Arc<dyn Watch> {
        self.0.clone()
    }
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

/// The threads a batch of independent runs uses (a many-run command's
/// `--jobs`, Python's `run_many`): `asked` (all cores when `None`), never
/// more than the runs or the cores.
pub fn effective_jobs(asked: Option<usize>, runs: usize) -> usize {
    asked.unwrap_or(cores()).min(cores()).min(runs.max(1)).max(1)
}

/// Runs `f` on every item on `jobs` threads (a pool of their own, so that
/// each run's kernels take one thread: `kernel_threads`), keeping the
/// items' order: the runner of a many-run command and of Python's
/// `run_many`.
pub fn in_parallel<T: Sync, R: Send>(items: &[T], jobs: usize, f: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
    use rayon::prelude::*;
    match rayon::ThreadPoolBuilder::new().num_threads(jobs.max(1)).build() {
        Ok(pool) => pool.install(|| items.par_iter().map(&f).collect()),
        // No thread could be made: one after the other, on this thread.
        Err(_) => items.iter().map(f).collect(),
    }
}

/// `asked` threads are at least one (`key` names the flag or argument).
pub fn check_jobs(asked: Option<usize>, key: &str) -> Result<(), crate::integration::error::InputError> {
    match asked {
        Some(0) => Err(crate::integration::error::InputError::new(key, "must be at least 1")),
        _ => Ok(()),
    }
}

/// The machine's cores.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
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

/// The discretisation as the system every integrator integrates
/// (`sundials_wrap::System`): its right-hand side after the watch (a
/// signal stops the run, the progress bar is told the time), checked
/// finite, by halves of cells where large; IDA's residual `M y' - f(y)`
/// fused with it; the analytic Jacobian into any matrix; and for the
/// quasi-static model the velocity rows as algebraic (`M = 0` there).
pub struct ModelSystem {
    pub disc: Discretisation,
    watch: Arc<dyn Watch>,
}

impl ModelSystem {
    pub fn new(disc: &Discretisation, watch: Arc<dyn Watch>) -> Rc<ModelSystem> {
        Rc::new(ModelSystem { disc: disc.clone(), watch })
    }

    /// What every right-hand side and residual evaluation at `t` first
    /// does: stop the integration when the watch says so, and tell it where
    /// the integration is.
    #[inline]
    fn watched(&self, t: f64) -> CallbackResult {
        if self.watch.stop().is_some() {
            return Err(CallbackError::Fatal);
        }
        self.watch.note(t);
        Ok(())
    }
}

impl System for ModelSystem {
    fn len(&self) -> usize {
        self.disc.len()
    }
    fn rhs(&self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        self.watched(t)?;
        rhs_checked(&self.disc, y, ydot)
    }
    fn residual(&self, t: f64, y: &[f64], yp: &[f64], mass: &[f64], r: &mut [f64]) -> CallbackResult {
        self.watched(t)?;
        // F = M y' - f(y), checked finite, by halves of cells where large.
        let residual = |first: usize, part: &mut [f64]| {
            for (k, rk) in part.iter_mut().enumerate() {
                *rk = mass[first + k] * yp[first + k] - *rk;
            }
            all_finite(part)
        };
        retry_unless(rhs_by_halves(&self.disc, y, r, residual))
    }
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut JacMatrix) -> CallbackResult {
        fill_jacobian(&self.disc, y, jac);
        Ok(())
    }
    fn bandwidths(&self) -> (usize, usize) {
        self.disc.bandwidths()
    }
    fn stencil(&self) -> Vec<(usize, usize)> {
        self.disc.stencil()
    }
    fn jacobian_fills_band(&self) -> bool {
        self.disc.jacobian_fills_band()
    }
    /// The quasi-static model's momentum balance is the algebraic `0 = f_u(y)`.
    fn mass(&self) -> Option<Vec<f64>> {
        (self.disc.model == Model::QuasiStatic).then(|| (0..self.disc.len()).map(|k| if self.disc.is_velocity(k) { 0.0 } else { 1.0 }).collect())
    }
    /// The split of `imex` and `mri` (docs/numerics.md): the momentum rows
    /// fast (implicit), the segregation rows slow (explicit for `imex`).
    fn slow_rows(&self) -> Option<Vec<bool>> {
        (self.disc.model == Model::Coupled).then(|| (0..self.disc.len()).map(|k| !self.disc.is_velocity(k)).collect())
    }
}

/// Where `problem`'s integration starts: the initial state, the absolute
/// tolerances, the kernels' threads and the first output time.
pub fn start_of(problem: &Problem) -> Start<'_> {
    let scene = &problem.scene;
    Start {
        t0: 0.0,
        y0: &problem.y0,
        atol: atol_vector(&problem.disc, scene),
        threads: kernel_threads(&problem.disc, scene),
        first_output: scene.times[0],
    }
}

/// The integrator the scene's solver options name, for `problem`.
pub fn integrator(problem: &Problem, watch: Arc<dyn Watch>) -> Result<Box<dyn TimeStepper>, sundials_wrap::Error> {
    sundials_wrap::build(ModelSystem::new(&problem.disc, watch), &start_of(problem), &problem.scene.solver)
}

/// What ran: the solver options as the integrator was given them (with
/// the threads it used), the model, the system's size and widths, and the
/// absolute tolerances of the two fields.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Ran {
    pub options: sundials_wrap::SolverOptions,
    pub model: Model,
    pub unknowns: usize,
    pub bandwidths: (usize, usize),
    /// The absolute tolerances used for u_hat and phi ([`effective_atol`]).
    pub atol_u: f64,
    pub atol_phi: f64,
    /// The threads the kernels used ([`kernel_threads`]).
    pub threads: usize,
    pub sundials_version: String,
}

impl Ran {
    pub fn of(problem: &Problem) -> Ran {
        let (d, scene) = (&problem.disc, &problem.scene);
        let (atol_u, atol_phi) = effective_atol(d, scene);
        let threads = kernel_threads(d, scene);
        let mut options = scene.solver.clone();
        options.threads = threads as i64;
        options.kernels = options.kernels.effective();
        Ran {
            options,
            model: scene.model,
            unknowns: d.len(),
            bandwidths: d.bandwidths(),
            atol_u,
            atol_phi,
            threads,
            sundials_version: sundials_wrap::library_version(),
        }
    }
}

/// A run: what ran, what it produced, and its warnings.
#[derive(Debug)]
pub struct Report {
    pub ran: Ran,
    pub outcome: Outcome,
    /// A layer that creeps below the regularisation's scale, shears beyond
    /// the calibrated inertial numbers, or a velocity plate's friction far
    /// from `wall.friction` (`diagnosis::warnings`).
    pub warnings: Vec<crate::integration::diagnosis::Warning>,
}

/// The one run entry of the command line and the Python package:
/// integrates `problem` through its output times ([`simulate`]), handing
/// each output state to `observer` and stopping when its watch says so,
/// and reports what ran, the outcome and the warnings.
pub fn run(problem: &Problem, observer: &mut dyn Observer) -> Result<Report, RunError> {
    let ran = Ran::of(problem);
    let watch = observer.watch();
    let outcome = simulate(problem, watch, &mut |s| observer.output(&problem.disc, s))?;
    let warnings = warnings_of(problem, &outcome);
    Ok(Report { ran, outcome, warnings })
}

/// The warnings of a run's output states (`diagnosis::warnings`).
pub fn warnings_of(problem: &Problem, outcome: &Outcome) -> Vec<crate::integration::diagnosis::Warning> {
    let states: Vec<(f64, &[f64])> = outcome.snapshots.iter().map(|s| (s.t_hat, s.y.as_slice())).collect();
    crate::integration::diagnosis::warnings(&problem.disc, &states)
}

/// An automatic recovery: where the integrator failed, and what it went
/// on with (docs/numerics.md, "Automatic recovery").
#[derive(Clone, Debug, serde::Serialize)]
pub struct Recovery {
    pub t_hat: f64,
    pub flag: String,
    /// Where the failed step's weighted local error was largest.
    pub at: Option<Locus>,
    /// The maximum order (a method that varies its order) and the
    /// relative tolerance from then on.
    pub max_order: Option<i32>,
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
        (order, (rtol / 10.0).max(1e-12))
    }
}

/// Integrates `problem` through its output times, calling `on_output` with
/// the initial state and each output state as soon as it is reached (so a
/// writer keeps everything computed before a failure). A recoverable
/// failure restarts the integrator from the last accepted state one rung
/// down the recovery ladder ([`next_rung`]), at most
/// `solver.recoveries` times; each restart is kept in
/// [`Outcome::recoveries`].
pub fn simulate(problem: &Problem, watch: Arc<dyn Watch>, on_output: &mut dyn FnMut(&Snapshot) -> Result<(), RunError>) -> Result<Outcome, RunError> {
    simulate_on(problem, watch, &|w| integrator(problem, w), on_output)
}

/// [`simulate`] with the integrator that `build` makes (a sensitivity
/// run's: its snapshots carry the sensitivities).
pub(crate) fn simulate_on(
    problem: &Problem,
    watch: Arc<dyn Watch>,
    build: &dyn Fn(Arc<dyn Watch>) -> Result<Box<dyn TimeStepper>, sundials_wrap::Error>,
    on_output: &mut dyn FnMut(&Snapshot) -> Result<(), RunError>,
) -> Result<Outcome, RunError> {
    let start = Instant::now();
    let scene = &problem.scene;
    let solver_error = |t_hat: f64| move |e: sundials_wrap::Error| RunError::Solver { t_hat, source: e.into() };
    let mut cv = build(watch.clone()).map_err(solver_error(0.0))?;
    let setup_seconds = start.elapsed().as_secs_f64();
    // The quasi-static model's initial velocity is the consistent one.
    let first = Snapshot { t_hat: 0.0, y: cv.y().to_vec(), steps: 0, sens: cv.sensitivities().map_err(solver_error(0.0))? };
    on_output(&first)?;
    let mut snapshots = vec![first];
    let mut error = None;
    let mut failed_at = None;
    let mut recoveries: Vec<Recovery> = Vec::new();
    // The counters of the segments before the last restart.
    let mut before = Stats::default();
    let total = |before: &Stats, cv: &Box<dyn TimeStepper>| {
        let mut s = before.clone();
        s.accumulate(&cv.stats());
        s
    };
    let (top, variable_order) = (cv.capabilities().max_order, cv.capabilities().variable_order);
    let (mut order, mut rtol) = (scene.solver.max_order.map_or(top, |q| q as i32), scene.solver.rtol);
    let t0 = Instant::now();
    'times: for &t in &scene.times {
        loop {
            match cv.advance(t) {
                Ok(_) => {
                    if let Some(k) = cv.y().iter().position(|v| !v.is_finite()) {
                        let (kind, cell) = (if problem.disc.is_velocity(k) { "u_hat" } else { "phi" }, problem.disc.cell_of(k));
                        let what = format!("{kind} = {} in cell {cell}", cv.y()[k]);
                        error = Some(Failure::NonFinite { t_hat: t, what });
                        break 'times;
                    }
                    let sens = cv.sensitivities().map_err(solver_error(t))?;
                    let snap = Snapshot { t_hat: t, y: cv.y().to_vec(), steps: total(&before, &cv).steps, sens };
                    on_output(&snap)?;
                    snapshots.push(snap);
                    break;
                }
                Err(e) => {
                    if let Some(signal) = watch.stop() {
                        error = Some(Failure::Interrupted { t_hat: cv.t(), signal });
                        break 'times;
                    }
                    let at = cv.weighted_local_errors().ok().and_then(|w| crate::integration::diagnosis::locus(&problem.disc, cv.y(), &w));
                    if recoverable(&e) && (recoveries.len() as i64) < scene.solver.recoveries {
                        // Counted and recorded only once the restart has happened.
                        let (segment, t_failed) = (cv.stats(), cv.t());
                        // A Runge–Kutta table's order is fixed: only a tighter rtol.
                        let (o, r) = if variable_order { next_rung(order, rtol) } else { (order, (rtol / 10.0).max(1e-12)) };
                        let restarted = cv.restart_here().and_then(|()| cv.set_max_order(o)).and_then(|()| cv.set_tolerances(r, &atol_vector(&problem.disc, scene)));
                        if restarted.is_ok() {
                            (order, rtol) = (o, r);
                            before.accumulate(&segment);
                            let flag = e.flag_name().unwrap_or("?").to_string();
                            recoveries.push(Recovery { t_hat: t_failed, flag, at, max_order: variable_order.then_some(order), rtol });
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

/// [`simulate`] without output callbacks, stopped by `watch`.
pub fn simulate_watched(problem: &Problem, watch: Arc<dyn Watch>) -> Result<Outcome, RunError> {
    simulate(problem, watch, &mut |_| Ok(()))
}

/// [`simulate`] without output callbacks, unwatched.
pub fn simulate_quiet(problem: &Problem) -> Result<Outcome, RunError> {
    simulate_watched(problem, Arc::new(Unwatched))
}
