//! One interface to every integrator. A caller describes its problem once,
//! as a [`System`] (the right-hand side, its Jacobian and structure, which
//! components are algebraic), and [`build`] makes the integrator that a
//! [`SolverOptions`] names, configured by those options, as a
//! [`TimeStepper`]: advance to a time, read the state and the statistics,
//! change the tolerances and the maximum order, restart from the state
//! reached, and say what it can do. [`build`] is the one place that looks at
//! the integrator's kind; a new integrator is one more implementation of
//! [`TimeStepper`] and one more arm there.
//!
//! The Jacobian-times-vector product for GMRES with an analytic Jacobian is
//! formed here, from the system's Jacobian in a band array ([`BandJacobian`]),
//! and IDA's residual and iteration matrix from the right-hand side and its
//! Jacobian, so that a system needs to know none of them.

use std::cell::RefCell;
use std::rc::Rc;

use crate::callback::{CallbackError, CallbackResult};
use crate::error::{Error, Result};
use crate::matrix::{JacMatrix, SparsePattern};
use crate::options::{Shape, Tolerance};
use crate::solver_options::{Integrator, JacobianKind, LinearSolverKind, NonlinearKind, SolverOptions};
use crate::step_control::StepControl;
use crate::sens::{SensRhs, SensSettings};
use crate::stats::Stats;
use crate::ark::{Dirk, Erk};
use crate::mri::Mri;
use crate::{Cvode, Ida};

/// A problem `M y' = f(t, y)`, `M = diag(mass)`, as every integrator sees it.
pub trait System {
    /// The unknowns.
    fn len(&self) -> usize;
    /// `ydot = f(t, y)`. `Err(Recoverable)` asks for a smaller step.
    fn rhs(&self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult;
    /// IDA's residual `r = M y' - f(t, y)`; by default [`System::rhs`],
    /// then the mass (a system may fuse the two).
    fn residual(&self, t: f64, y: &[f64], yp: &[f64], mass: &[f64], r: &mut [f64]) -> CallbackResult {
        self.rhs(t, y, r)?;
        for ((rk, &m), &ypk) in r.iter_mut().zip(mass).zip(yp) {
            *rk = m * ypk - *rk;
        }
        Ok(())
    }
    /// `J = df/dy` at `(t, y)`, added into a zeroed matrix of any kind
    /// (dense, band or sparse; the band path may hand over the previous
    /// Jacobian when [`System::jacobian_fills_band`] says every band entry
    /// is assigned).
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut JacMatrix) -> CallbackResult;
    /// The half-bandwidths `(upper, lower)` of `J`.
    fn bandwidths(&self) -> (usize, usize);
    /// The `(row, column)` entries `J` may have (for KLU).
    fn stencil(&self) -> Vec<(usize, usize)>;
    /// Whether [`System::jacobian`] assigns every entry of a band matrix
    /// before it adds anything.
    fn jacobian_fills_band(&self) -> bool {
        false
    }
    /// `M`'s diagonal: 1 for a differential component, 0 for an algebraic
    /// one; `None` for an ODE (`M = I`).
    fn mass(&self) -> Option<Vec<f64>> {
        None
    }
    /// The rows of the slow (non-stiff) part of a split `f = f_fast +
    /// f_slow` by rows, for `imex` (the slow rows are its explicit part)
    /// and `mri` (its slow part); `None`: the system has no split.
    fn slow_rows(&self) -> Option<Vec<bool>> {
        None
    }
}

/// A [`System`] whose right-hand side has parameters `p_i`: what the
/// forward sensitivity equations `s_i' = J s_i + df/dp_i` need besides
/// the Jacobian ([`build_sensitive`]).
pub trait Parametric: System {
    /// The number of parameters.
    fn parameters(&self) -> usize;
    /// `out[i] = df/dp_i` at `(t, y)` for every parameter.
    fn df_dp(&self, t: f64, y: &[f64], out: &mut [Vec<f64>]) -> CallbackResult;
    /// `df/dp` at `(t, y)` into `out`, as [`Parametric::df_dp`], and the
    /// Jacobian there kept in a form of the system's own for
    /// [`Parametric::linearised_times_plus`], where the system has one
    /// (`Ok(true)`); `Ok(false)` (the default): the sensitivities' `J` is
    /// the system's [`System::jacobian`] in a band array.
    fn linearise(&self, _t: f64, _y: &[f64], _out: &mut [Vec<f64>]) -> std::result::Result<bool, CallbackError> {
        Ok(false)
    }
    /// `out = base + J v` with the `J` of the last [`Parametric::linearise`]
    /// that returned `Ok(true)`.
    fn linearised_times_plus(&self, _v: &[f64], _base: &[f64], _out: &mut [f64]) {
        unreachable!("linearised_times_plus() of a system that keeps no linearisation")
    }
}

/// Where the sensitivities start, and how they are integrated.
#[derive(Clone, Debug)]
pub struct Sensitive {
    /// `s_i(t0) = dy0/dp_i`, one vector per parameter.
    pub s0: Vec<Vec<f64>>,
    pub settings: SensSettings,
}

/// [`build`] with forward sensitivities: CVODES (`bdf`, `adams`) or IDAS
/// (`ida`) integrates `s_i = dy/dp_i` beside the state, from `sens.s0`,
/// with the sensitivity equations formed from the system's analytic
/// Jacobian and its `df/dp` ([`Parametric`]). Integrators without
/// sensitivities (ARKODE's) are refused.
pub fn build_sensitive(system: Rc<dyn Parametric>, start: &Start, options: &SolverOptions, sens: &Sensitive) -> Result<Box<dyn TimeStepper>> {
    let algebraic = system.mass().is_some_and(|m| m.contains(&0.0));
    options.validate(algebraic).map_err(|e| Error::Invalid(e.to_string()))?;
    if sens.s0.len() != system.parameters() {
        return Err(Error::Invalid(format!("{} initial sensitivities for {} parameters", sens.s0.len(), system.parameters())));
    }
    let plain: Rc<dyn System> = system.clone();
    match options.integrator {
        Integrator::Bdf | Integrator::Adams => {
            let mut cv = build_cvode(plain, start, options)?;
            let mut f = SensRhs::new(system);
            cv.set_sensitivities(&sens.s0, &sens.settings, move |t, y, _ydot, s, out| f.rhs(t, y, s, out))?;
            Ok(Box::new(cv))
        }
        Integrator::Ida => {
            let n = system.len();
            let mass = system.mass().unwrap_or_else(|| vec![1.0; n]);
            // s_i'(0) = M (J s_i + df/dp_i); IDACalcIC corrects the algebraic rows.
            let mut f = SensRhs::new(system.clone());
            let mut sp0 = vec![vec![0.0; n]; sens.s0.len()];
            {
                let s: Vec<&[f64]> = sens.s0.iter().map(Vec::as_slice).collect();
                let mut out: Vec<&mut [f64]> = sp0.iter_mut().map(Vec::as_mut_slice).collect();
                f.rhs(start.t0, start.y0, &s, &mut out).map_err(|e| Error::Invalid(format!("the sensitivity equations at the start: {e:?}")))?;
            }
            for v in sp0.iter_mut() {
                for (x, m) in v.iter_mut().zip(&mass) {
                    *x *= m;
                }
            }
            let settings = sens.settings.clone();
            let s0 = sens.s0.clone();
            let ida = build_ida_then(plain, start, options, move |ida| {
                ida.set_sensitivities(&s0, &sp0, &settings, move |t, y, _yp, _r, s, sp, out| {
                    // r_i = M s_i' - J s_i - df/dp_i
                    f.rhs(t, y, s, out)?;
                    for ((o, spi), _) in out.iter_mut().zip(sp).zip(0..) {
                        for ((x, &d), &m) in o.iter_mut().zip(spi.iter()).zip(&mass) {
                            *x = m * d - *x;
                        }
                    }
                    Ok(())
                })
            })?;
            Ok(Box::new(ida))
        }
        other => Err(Error::Invalid(format!("{} integrates no sensitivities: CVODES' bdf and adams and IDAS' ida do", other.word()))),
    }
}

/// The two parts of a split by rows, from one evaluation of `f`: ARKODE
/// asks for both parts at each stage's value, so the last `(t, y, f)` is
/// kept and the second part read from it.
struct SplitRhs {
    system: Rc<dyn System>,
    slow: Vec<bool>,
    /// The rows each part keeps in its Jacobian (fast, slow), made once.
    keep: [Vec<bool>; 2],
    last: RefCell<(f64, Vec<f64>, Vec<f64>, bool)>,
}

impl SplitRhs {
    fn new(system: Rc<dyn System>) -> Result<Rc<Self>> {
        let slow = system.slow_rows().ok_or_else(|| Error::Invalid("the system has no split into fast and slow rows".into()))?;
        let n = system.len();
        let keep = [slow.iter().map(|s| !s).collect(), slow.clone()];
        Ok(Rc::new(SplitRhs { system, slow, keep, last: RefCell::new((0.0, vec![0.0; n], vec![0.0; n], false)) }))
    }

    /// The slow rows of `f` (`slow`) or the fast ones, zero elsewhere.
    fn part(&self, slow: bool, t: f64, y: &[f64], out: &mut [f64]) -> CallbackResult {
        let mut last = self.last.borrow_mut();
        let (lt, ly, lf, valid) = &mut *last;
        if !(*valid && *lt == t && ly.as_slice() == y) {
            *valid = false;
            self.system.rhs(t, y, lf)?;
            (*lt, *valid) = (t, true);
            ly.copy_from_slice(y);
        }
        for ((o, &f), &s) in out.iter_mut().zip(lf.iter()).zip(&self.slow) {
            *o = if s == slow { f } else { 0.0 };
        }
        Ok(())
    }

    /// The Jacobian of one part: `J` with the other part's rows zeroed.
    fn jacobian(&self, slow: bool, t: f64, y: &[f64], jac: &mut JacMatrix) -> CallbackResult {
        self.system.jacobian(t, y, jac)?;
        jac.keep_rows(&self.keep[slow as usize]);
        Ok(())
    }
}

/// What an integrator can do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    /// The highest order of its method (a one-step method's: its table's).
    pub max_order: i32,
    /// It changes its order as it goes (the multistep methods), so that a
    /// lower maximum order is a remedy; a Runge–Kutta table's order is fixed.
    pub variable_order: bool,
    /// It integrates algebraic components (a DAE).
    pub algebraic: bool,
    /// Its library integrates forward sensitivities (CVODES, IDAS).
    pub sensitivities: bool,
}

/// An integrator made by [`build`], behind the calls a run needs.
pub trait TimeStepper {
    /// Integrates to `tout` (interpolated output); returns the time reached.
    fn advance(&mut self, tout: f64) -> Result<f64>;
    /// The time last returned.
    fn t(&self) -> f64;
    /// The state at [`TimeStepper::t`].
    fn y(&self) -> &[f64];
    /// The counters since the last (re)start.
    fn stats(&self) -> Stats;
    /// The last step's local error estimate times the error weights, per component.
    fn weighted_local_errors(&self) -> Result<Vec<f64>>;
    fn set_tolerances(&mut self, rtol: f64, atol: &Tolerance) -> Result<()>;
    fn set_max_order(&mut self, q: i32) -> Result<()>;
    /// Restarts from the state last returned (order 1, a fresh first step;
    /// the counters start again), keeping every option.
    fn restart_here(&mut self) -> Result<()>;
    fn capabilities(&self) -> Capabilities;
    /// The threads its kernels use (1 or 2).
    fn threads(&self) -> usize;
    /// The kernels installed into its objects (read from its state vector).
    fn kernels(&self) -> crate::Kernels;
    /// The forward sensitivities at [`TimeStepper::t`], one vector per
    /// parameter, when the integrator was built with them
    /// ([`build_sensitive`]).
    fn sensitivities(&mut self) -> Result<Option<Vec<Vec<f64>>>>;
}

/// Where an integration starts, besides the options.
#[derive(Clone, Debug)]
pub struct Start<'a> {
    pub t0: f64,
    pub y0: &'a [f64],
    pub atol: Tolerance,
    /// The kernels' threads (1, or 2 for large systems).
    pub threads: usize,
    /// The first output time (the scale of IDA's consistent initial conditions).
    pub first_output: f64,
}

/// Makes and configures the integrator `options` name for `system`.
pub fn build(system: Rc<dyn System>, start: &Start, options: &SolverOptions) -> Result<Box<dyn TimeStepper>> {
    let algebraic = system.mass().is_some_and(|m| m.contains(&0.0));
    options.validate(algebraic).map_err(|e| Error::Invalid(e.to_string()))?;
    match options.integrator {
        Integrator::Bdf | Integrator::Adams => Ok(Box::new(build_cvode(system, start, options)?)),
        Integrator::Ida => Ok(Box::new(build_ida(system, start, options)?)),
        Integrator::Erk => Ok(Box::new(build_erk(system, start, options)?)),
        Integrator::Dirk => Ok(Box::new(build_dirk(system, start, options)?)),
        Integrator::Imex => Ok(Box::new(build_imex(system, start, options)?)),
        Integrator::Mri => Ok(Box::new(build_mri(system, start, options)?)),
    }
}

/// ERKStep with the options' explicit table (`build` of `erk`).
pub fn build_erk(system: Rc<dyn System>, start: &Start, s: &SolverOptions) -> Result<Erk> {
    let table = s.table_name().expect("erk has a default table");
    let sys = system.clone();
    let mut erk = Erk::with_kernels(s.kernels, table, start.t0, start.y0, move |t, y, ydot| sys.rhs(t, y, ydot))?;
    erk.set_tolerances(s.rtol, &start.atol)?;
    erk.set_max_steps(s.max_steps)?;
    erk.set_threads(start.threads)?;
    if let Some(h) = s.init_step {
        erk.set_init_step(h)?;
    }
    Ok(erk)
}

/// ARKStep with the options' DIRK table, Newton with the options' linear
/// solver and Jacobian (`build` of `dirk`).
pub fn build_dirk(system: Rc<dyn System>, start: &Start, s: &SolverOptions) -> Result<Dirk> {
    let table = s.table_name().expect("dirk has a default table");
    let sys = system.clone();
    let mut ark = Dirk::with_kernels(s.kernels, table, start.t0, start.y0, move |t, y, ydot| sys.rhs(t, y, ydot))?;
    let sys = system.clone();
    configure_ark(&mut ark, &*system, start, s, move |t, y, jac| sys.jacobian(t, y, jac), system.clone())?;
    Ok(ark)
}

/// ARKStep ImEx with the options' additive pair on the system's split by
/// rows: the fast rows implicit, the slow rows explicit (`build` of `imex`).
pub fn build_imex(system: Rc<dyn System>, start: &Start, s: &SolverOptions) -> Result<Dirk> {
    let dirk = s.table_name().expect("imex has a default table");
    let split = SplitRhs::new(system.clone())?;
    let (fi, fe) = (split.clone(), split.clone());
    let mut ark = Dirk::imex(
        s.kernels,
        (dirk, &crate::solver_options::imex_partner(dirk)),
        start.t0,
        start.y0,
        move |t, y, out| fi.part(false, t, y, out),
        move |t, y, out| fe.part(true, t, y, out),
    )?;
    let j = split.clone();
    configure_ark(&mut ark, &*system, start, s, move |t, y, jac| j.jacobian(false, t, y, jac), Rc::new(Part(split, false)))?;
    Ok(ark)
}

/// MRIStep with the options' coupling on the system's split by rows: the
/// slow rows by the coupling at a fixed slow step (an implicit coupling
/// with the options' linear solver), the fast rows by an inner DIRK with
/// the options' inner table and linear solver (`build` of `mri`).
pub fn build_mri(system: Rc<dyn System>, start: &Start, s: &SolverOptions) -> Result<Mri> {
    let coupling = s.table_name().expect("mri has a default coupling");
    let split = SplitRhs::new(system.clone())?;
    let (ff, fs) = (split.clone(), split.clone());
    let mut mri = Mri::new(
        s.kernels,
        (s.inner_table(), coupling),
        start.t0,
        start.y0,
        move |t, y, out| ff.part(false, t, y, out),
        move |t, y, out| fs.part(true, t, y, out),
    )?;
    let j = split.clone();
    configure_ark(mri.inner_mut(), &*system, start, s, move |t, y, jac| j.jacobian(false, t, y, jac), Rc::new(Part(split.clone(), false)))?;
    mri.set_tolerances(s.rtol, &start.atol)?;
    mri.set_max_steps(s.max_steps)?;
    mri.set_slow_factor(s.slow_factor)?;
    if mri.implicit() {
        let kind = s.linear_solver;
        mri.set_linear_solver(kind, s.preconditioner, &shape(&*system, kind)?)?;
        if s.jacobian == JacobianKind::Analytic {
            let j = split.clone();
            mri.set_jacobian(move |t, y, _fy, jac| j.jacobian(true, t, y, jac))?;
        }
    }
    Ok(mri)
}

/// One part of a split as a [`System`] (for GMRES's band products).
struct Part(Rc<SplitRhs>, bool);

impl System for Part {
    fn len(&self) -> usize {
        self.0.system.len()
    }
    fn rhs(&self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        self.0.part(self.1, t, y, ydot)
    }
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut JacMatrix) -> CallbackResult {
        self.0.jacobian(self.1, t, y, jac)
    }
    fn bandwidths(&self) -> (usize, usize) {
        self.0.system.bandwidths()
    }
    fn stencil(&self) -> Vec<(usize, usize)> {
        self.0.system.stencil()
    }
}

/// Nonlinear convergence failures an ARKStep allows in one step. With
/// ARKODE's 10, `dirk` on fig3-rd2 (N = 200) stopped with ARK_CONV_FAILURE
/// at `t_hat` 8.3e3 (rtol 1e-3) and 4.9e4 (rtol 1e-7), each time at a step
/// cut to 1e-3 at the bottom cell, also after every restart; with 20 both
/// finish (docs/numerics.md).
const MAX_CONV_FAILS: i32 = 20;

/// An ARKStep's tolerances, limits and Newton iteration from the options:
/// `jacobian` is the Jacobian of its implicit function, `implicit` that
/// function as a system (for GMRES's band products).
fn configure_ark(
    ark: &mut Dirk,
    system: &dyn System,
    start: &Start,
    s: &SolverOptions,
    jacobian: impl FnMut(f64, &[f64], &mut JacMatrix) -> CallbackResult + 'static,
    implicit: Rc<dyn System>,
) -> Result<()> {
    let mut jacobian: Box<dyn FnMut(f64, &[f64], &mut JacMatrix) -> CallbackResult> = Box::new(jacobian);
    ark.set_tolerances(s.rtol, &start.atol)?;
    ark.set_max_steps(s.max_steps)?;
    ark.set_threads(start.threads)?;
    if let Some(h) = s.init_step {
        ark.set_init_step(h)?;
    }
    ark.set_linear_solver(s.linear_solver, s.preconditioner, &shape(system, s.linear_solver)?)?;
    ark.set_lsetup_frequency(s.lsetup_frequency.min(i32::MAX as i64) as i32)?;
    ark.set_jac_eval_frequency(s.jac_eval_frequency)?;
    ark.set_delta_gamma_max(s.delta_gamma_max)?;
    ark.set_max_conv_fails(MAX_CONV_FAILS)?;
    if let Some(c) = s.nonlin_conv_coef {
        ark.set_nonlin_conv_coef(c)?;
    }
    if let Some(e) = s.eps_lin {
        ark.set_eps_lin(e)?;
    }
    ark.set_step_control(s.step_control, &s.control_settings())?;
    ark.set_deduce_rhs(s.deduce_rhs)?;
    ark.set_predictor(s.predictor.unwrap_or_else(|| crate::step_control::default_predictor(s.step_control)) as i32)?;
    if let Some(n) = s.max_nonlin_iters {
        ark.set_max_nonlin_iters(n as i32)?;
    }
    if s.linear_solver == LinearSolverKind::Gmres && s.step_control == StepControl::Filtered {
        // GMRES has no matrix to filter with: the filter forms its own.
        ark.set_filter_jacobian(implicit.bandwidths(), jacobian)?;
        jacobian = Box::new(|_, _, _| Ok(()));
    }
    match (s.jacobian, s.linear_solver) {
        (JacobianKind::Dq, _) => {}
        (JacobianKind::Analytic, LinearSolverKind::Gmres) => {
            let band = Rc::new(RefCell::new(BandJacobian::new(&*implicit)));
            let b = band.clone();
            ark.set_jac_times(
                move |t, y, _fy| b.borrow_mut().fill(&*implicit, t, y),
                move |_t, _y, _fy, v, jv| {
                    band.borrow().times(v, jv);
                    Ok(())
                },
            )?;
        }
        (JacobianKind::Analytic, _) => ark.set_jacobian(move |t, y, _fy, jac| jacobian(t, y, jac))?,
    }
    Ok(())
}

/// The shape of `system`'s Jacobian that a `kind` linear solver needs.
fn shape(system: &dyn System, kind: LinearSolverKind) -> Result<Shape> {
    let (upper, lower) = system.bandwidths();
    Ok(match kind {
        LinearSolverKind::Klu => {
            let p = SparsePattern::from_entries(system.len(), system.stencil())?;
            Shape { n: system.len(), upper, lower, pattern: Some(p) }
        }
        _ => Shape::band(system.len(), upper, lower),
    })
}

/// CVODE (BDF or Adams) configured by `s`: the [`build`] of those.
pub fn build_cvode(system: Rc<dyn System>, start: &Start, s: &SolverOptions) -> Result<Cvode> {
    let sys = system.clone();
    let mut cv = Cvode::with_kernels(s.kernels, s.integrator, start.t0, start.y0, move |t, y, ydot| sys.rhs(t, y, ydot))?;
    cv.set_tolerances(s.rtol, &start.atol)?;
    cv.set_max_steps(s.max_steps)?;
    cv.set_threads(start.threads)?;
    if let Some(q) = s.max_order {
        cv.set_max_order(q as i32)?;
    }
    if let Some(h) = s.init_step {
        cv.set_init_step(h)?;
    }
    if s.nonlinear == NonlinearKind::FixedPoint {
        cv.set_nonlinear(NonlinearKind::FixedPoint)?;
        return Ok(cv);
    }
    cv.set_linear_solver(s.linear_solver, s.preconditioner, &shape(&*system, s.linear_solver)?)?;
    if let Some(n) = s.max_nonlin_iters {
        cv.set_max_nonlin_iters(n as i32)?;
    }
    cv.set_lsetup_frequency(s.lsetup_frequency)?;
    cv.set_jac_eval_frequency(s.jac_eval_frequency)?;
    cv.set_delta_gamma_max_lsetup(s.delta_gamma_max)?;
    if let Some(c) = s.nonlin_conv_coef {
        cv.set_nonlin_conv_coef(c)?;
    }
    if let Some(e) = s.eps_lin {
        cv.set_eps_lin(e)?;
    }
    match (s.jacobian, s.linear_solver) {
        (JacobianKind::Dq, _) => {}
        (JacobianKind::Analytic, LinearSolverKind::Gmres) => {
            // The exact product: the analytic Jacobian, formed at each setup
            // into a band array, times v.
            let band = Rc::new(RefCell::new(BandJacobian::new(&*system)));
            let b = band.clone();
            cv.set_jac_times(
                move |t, y, _fy| b.borrow_mut().fill(&*system, t, y),
                move |_t, _y, _fy, v, jv| {
                    band.borrow().times(v, jv);
                    Ok(())
                },
            )?;
        }
        (JacobianKind::Analytic, kind) => {
            cv.set_jacobian_fills_band(kind == LinearSolverKind::Band && system.jacobian_fills_band());
            cv.set_jacobian(move |t, y, _fy, jac| system.jacobian(t, y, jac))?;
        }
    }
    Ok(cv)
}

/// IDA on the residual `F(y, y') = M y' - f(y)` configured by `s`, with
/// `y'(0) = M f(y0)` and the iteration matrix `cj M - J`: the [`build`] of
/// `ida`. With algebraic components, `IDACalcIC` makes the initial state
/// consistent.
pub fn build_ida(system: Rc<dyn System>, start: &Start, s: &SolverOptions) -> Result<Ida> {
    build_ida_then(system, start, s, |_| Ok(()))
}

/// [`build_ida`], with `before_ic` run on the integrator before
/// `IDACalcIC` (which makes the sensitivities consistent too).
fn build_ida_then(system: Rc<dyn System>, start: &Start, s: &SolverOptions, before_ic: impl FnOnce(&mut Ida) -> Result<()>) -> Result<Ida> {
    let n = system.len();
    let mass = Rc::new(system.mass().unwrap_or_else(|| vec![1.0; n]));
    let mut yp0 = vec![0.0; n];
    system.rhs(start.t0, start.y0, &mut yp0).map_err(|e| Error::Invalid(format!("the right-hand side at the start: {e:?}")))?;
    for (v, m) in yp0.iter_mut().zip(mass.iter()) {
        *v *= m;
    }
    let (sys, m) = (system.clone(), mass.clone());
    let mut ida = Ida::with_kernels(s.kernels, start.t0, start.y0, &yp0, move |t, y, yp, r| sys.residual(t, y, yp, &m, r))?;
    ida.set_tolerances(s.rtol, &start.atol)?;
    ida.set_max_steps(s.max_steps)?;
    ida.set_threads(start.threads)?;
    if let Some(q) = s.max_order {
        ida.set_max_order(q as i32)?;
    }
    if let Some(h) = s.init_step {
        ida.set_init_step(h)?;
    }
    ida.set_id(&mass)?;
    ida.set_linear_solver(s.linear_solver, &shape(&*system, s.linear_solver)?)?;
    if let Some(n) = s.max_nonlin_iters {
        ida.set_max_nonlin_iters(n as i32)?;
    }
    if let Some(c) = s.nonlin_conv_coef {
        ida.set_nonlin_conv_coef(c)?;
    }
    if let Some(e) = s.eps_lin {
        ida.set_eps_lin(e)?;
    }
    match (s.jacobian, s.linear_solver) {
        (JacobianKind::Dq, _) => {}
        (JacobianKind::Analytic, LinearSolverKind::Gmres) => {
            // The exact product (cj M - J) v, J formed at each setup.
            let band = Rc::new(RefCell::new(BandJacobian::new(&*system)));
            let (b, sys, m) = (band.clone(), system.clone(), mass.clone());
            ida.set_jac_times(
                move |t, _cj, y, _yp| b.borrow_mut().fill(&*sys, t, y),
                move |_t, cj, _y, _yp, v, jv| {
                    band.borrow().times(v, jv);
                    for k in 0..jv.len() {
                        jv[k] = cj * m[k] * v[k] - jv[k];
                    }
                    Ok(())
                },
            )?;
        }
        (JacobianKind::Analytic, _) => {
            let (sys, m) = (system.clone(), mass.clone());
            ida.set_jacobian(move |t, cj, y, _yp, _r, jac| {
                sys.jacobian(t, y, jac)?;
                jac.scale(-1.0);
                for (k, mk) in m.iter().enumerate() {
                    if *mk != 0.0 {
                        jac.add(k, k, cj * mk);
                    }
                }
                Ok(())
            })?;
        }
    }
    before_ic(&mut ida)?;
    if mass.contains(&0.0) {
        ida.calc_ic(start.first_output)?;
    }
    Ok(ida)
}

/// A system's Jacobian in a plain column-major band array, for `J v`
/// products: column `j` holds rows `j - upper ..= j + lower` (SUNDIALS'
/// band layout without the fill-in rows).
pub struct BandJacobian {
    pub(crate) n: usize,
    pub(crate) upper: usize,
    pub(crate) lower: usize,
    /// Column `j` at `j (upper + lower + 1) ..`, its rows `j - upper ..= j + lower`.
    pub(crate) data: Vec<f64>,
}

impl BandJacobian {
    pub fn new(system: &dyn System) -> Self {
        let (upper, lower) = system.bandwidths();
        let n = system.len();
        BandJacobian { n, upper, lower, data: vec![0.0; n * (upper + lower + 1)] }
    }

    /// The system's Jacobian at `(t, y)`.
    pub fn fill(&mut self, system: &dyn System, t: f64, y: &[f64]) -> CallbackResult {
        self.data.fill(0.0);
        let (n, upper, lower) = (self.n, self.upper, self.lower);
        let mut m = JacMatrix::Band { data: &mut self.data, n, ldim: upper + lower + 1, smu: upper, upper, lower };
        system.jacobian(t, y, &mut m)
    }

    /// `jv = J v`: column by column, each column's rows a slice (no index
    /// checks in the inner loop).
    pub fn times(&self, v: &[f64], jv: &mut [f64]) {
        jv.fill(0.0);
        self.times_add(v, jv);
    }

    /// `jv += J v`, as [`BandJacobian::times`].
    pub fn times_add(&self, v: &[f64], jv: &mut [f64]) {
        let (n, upper, lower) = (self.n, self.upper, self.lower);
        let w = upper + lower + 1;
        for ((j, &vj), col) in v.iter().enumerate().zip(self.data.chunks_exact(w)) {
            let (top, end) = (j.saturating_sub(upper), (j + lower + 1).min(n));
            let first = top + upper - j;
            for (x, a) in jv[top..end].iter_mut().zip(&col[first..first + (end - top)]) {
                *x += a * vj;
            }
        }
    }
}

/// [`TimeStepper`] for an integrator whose inherent methods have its names;
/// `restart` restarts `$s` at the state reached, `caps` are its capabilities,
/// `sens` its sensitivities.
macro_rules! stepper {
    ($t:ident, |$s:ident| restart: $restart:expr, caps: $caps:expr, sens: $sens:expr) => {
        impl TimeStepper for $t {
            fn advance(&mut self, tout: f64) -> Result<f64> {
                self.solve(tout)
            }
            fn t(&self) -> f64 {
                $t::t(self)
            }
            fn y(&self) -> &[f64] {
                $t::y(self)
            }
            fn stats(&self) -> Stats {
                $t::stats(self)
            }
            fn weighted_local_errors(&self) -> Result<Vec<f64>> {
                $t::weighted_local_errors(self)
            }
            fn set_tolerances(&mut self, rtol: f64, atol: &Tolerance) -> Result<()> {
                $t::set_tolerances(self, rtol, atol)
            }
            fn set_max_order(&mut self, q: i32) -> Result<()> {
                $t::set_max_order(self, q)
            }
            fn restart_here(&mut self) -> Result<()> {
                let $s = self;
                $restart
            }
            #[allow(unused_variables)]
            fn capabilities(&self) -> Capabilities {
                let $s = self;
                $caps
            }
            fn threads(&self) -> usize {
                $t::threads(self)
            }
            fn kernels(&self) -> crate::Kernels {
                $t::kernels(self)
            }
            #[allow(unused_variables)]
            fn sensitivities(&mut self) -> Result<Option<Vec<Vec<f64>>>> {
                let $s = self;
                $sens
            }
        }
    };
}

stepper!(Cvode, |s| restart: {
    let (t, y) = (Cvode::t(s), Cvode::y(s).to_vec());
    s.reinit(t, &y)
}, caps: Capabilities { max_order: if s.method() == Integrator::Adams { 12 } else { 5 }, variable_order: true, algebraic: false, sensitivities: true }, sens: Cvode::sensitivities(s));

stepper!(Ida, |s| restart: {
    let (t, y, yp) = (Ida::t(s), Ida::y(s).to_vec(), s.yp().to_vec());
    s.reinit(t, &y, &yp)
}, caps: Capabilities { max_order: 5, variable_order: true, algebraic: true, sensitivities: true }, sens: Ida::sensitivities(s));

stepper!(Dirk, |s| restart: {
    let (t, y) = (Dirk::t(s), Dirk::y(s).to_vec());
    s.reinit(t, &y)
}, caps: Capabilities { max_order: s.order(), variable_order: false, algebraic: false, sensitivities: false }, sens: Ok(None));

stepper!(Mri, |s| restart: {
    let (t, y) = (Mri::t(s), Mri::y(s).to_vec());
    s.reinit(t, &y)
}, caps: Capabilities { max_order: s.order(), variable_order: false, algebraic: false, sensitivities: false }, sens: Ok(None));

stepper!(Erk, |s| restart: {
    let (t, y) = (Erk::t(s), Erk::y(s).to_vec());
    s.reinit(t, &y)
}, caps: Capabilities { max_order: s.order(), variable_order: false, algebraic: false, sensitivities: false }, sens: Ok(None));
