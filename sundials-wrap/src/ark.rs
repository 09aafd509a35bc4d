//! ARKODE's one-step methods: ARKStep with a diagonally implicit
//! Runge–Kutta table (`y' = f_I(t, y)`, Newton with a dense, band, KLU or
//! SPGMR linear solver, as CVODE's), alone or with its explicit partner on
//! an additive split (ImEx, `y' = f_I + f_E`), and ERKStep with an explicit one
//! (`y' = f_E(t, y)`). Tables are chosen by SUNDIALS' own names
//! (`ARKStepSetTableName`, `ERKStepSetTableName`), checked by the caller
//! against [`crate::solver_options::ERK_TABLES`] and `DIRK_TABLES`. The
//! ownership is CVODE's: each owns its context and every object made in
//! it, frees them in the order of SUNDIALS' examples, and runs its
//! closures through the trampolines of `cvode.rs` (the same signatures),
//! behind `catch_unwind`.

use std::ffi::CString;
use std::os::raw::{c_int, c_long, c_void};

use crate::callback::{error_handler, CallbackResult};
use crate::context::Context;
use crate::callback::guarded;
use crate::cvode::{cv_jac, cv_jt_setup, cv_jt_times, cv_rhs, CvData, RhsFn};
use crate::step_control::{ControlSettings, StepControl};
use crate::tableau::Tableau;

mod filtered;
pub use filtered::FILTER_DELTA_GAMMA;
pub(crate) use filtered::StageRecord;
use filtered::{Filtered, OwnFilter};
use crate::nvector::{slice, slice_mut};
use crate::error::{check, flag_name, non_null, setters, Error, Package, Result};
use crate::ffi;
use crate::linsol::{self, LinSol};
use crate::matrix::{JacMatrix, Matrix};
use crate::nvector::NVector;
use crate::options::{Shape, Tolerance};
use crate::solver_options::{Kernels, LinearSolverKind, PreconditionerKind};
use crate::stats::{read_counters, Stats};

pub(crate) struct ArkMem(pub(crate) *mut c_void);
impl Drop for ArkMem {
    fn drop(&mut self) {
        // SAFETY: made by ARKStepCreate; ARKStepFree nulls the pointer.
        unsafe { ffi::ARKStepFree(&mut self.0) }
    }
}

struct ErkMem(*mut c_void);
impl Drop for ErkMem {
    fn drop(&mut self) {
        // SAFETY: made by ERKStepCreate; ERKStepFree nulls the pointer.
        unsafe { ffi::ERKStepFree(&mut self.0) }
    }
}

/// ARKODE's right-hand-side function type.
pub(crate) type ArkFn = unsafe extern "C" fn(f64, ffi::N_Vector, ffi::N_Vector, *mut c_void) -> c_int;

/// The second function (`f2` of the callback data: ARKStep's explicit part,
/// MRIStep's explicit slow part), as `cv_rhs` runs the first.
unsafe extern "C" fn ark_f2(t: f64, y: ffi::N_Vector, ydot: ffi::N_Vector, ud: *mut c_void) -> c_int {
    // SAFETY: ud is the callback box set at creation, which has f2; y and
    // ydot are serial vectors of length n for the duration of the call.
    let d = &mut *(ud as *mut CvData);
    let n = d.n;
    let Some(f) = d.f2.as_mut() else { return -1 };
    let rc = guarded(&mut d.panic, t, || f(t, slice(y, n), slice_mut(ydot, n)));
    if let Some(rec) = d.stages.as_mut() {
        rec.explicit_rhs(rc, slice(ydot, n));
    }
    rc
}

/// ARKStep's implicit function: `cv_rhs`, and the filtered control's
/// record of the evaluation that follows a stage ([`StageRecord`]).
unsafe extern "C" fn ark_fi(t: f64, y: ffi::N_Vector, ydot: ffi::N_Vector, ud: *mut c_void) -> c_int {
    let rc = cv_rhs(t, y, ydot, ud);
    // SAFETY: as cv_rhs (whose borrow of the box has ended).
    let d = &mut *(ud as *mut CvData);
    if let Some(rec) = d.stages.as_mut() {
        rec.implicit_rhs(rc, slice(ydot, d.n));
    }
    rc
}

/// A C string of a table's name (names are ASCII identifiers).
pub(crate) fn c_name(name: &str) -> Result<CString> {
    CString::new(name).map_err(|_| Error::Invalid(format!("a table's name has no NUL: {name:?}")))
}

/// The weighted local errors from an estimate and the weights getters.
fn weighted(ctx: &Context, n: usize, get: impl FnOnce(ffi::N_Vector, ffi::N_Vector) -> Result<()>) -> Result<Vec<f64>> {
    let mut e = NVector::from_slice(ctx, &vec![0.0; n])?;
    let mut w = NVector::from_slice(ctx, &vec![0.0; n])?;
    get(e.raw, w.raw)?;
    let w = w.as_mut_slice().to_vec();
    Ok(e.as_mut_slice().iter().zip(w).map(|(a, b)| a * b).collect())
}

/// The methods ARKStep's and ERKStep's wrappers share, from their
/// modules' functions of the same role: the threads and kernels, the fixed
/// order, the tolerances, the local error estimate and the state.
macro_rules! one_step_common {
    ($pkg:expr, $ss:ident, $sv:ident, $est:ident, $wts:ident) => {
        /// As [`crate::Cvode::set_threads`].
        pub fn set_threads(&mut self, threads: usize) -> Result<()> {
            self.ctx.set_threads(threads)
        }
        pub fn threads(&self) -> usize {
            self.ctx.threads()
        }
        /// The kernels its objects run (read from its state vector's ops table).
        pub fn kernels(&self) -> Kernels {
            self.y.kernels()
        }
        /// The table's order.
        pub fn order(&self) -> i32 {
            self.order
        }
        /// A Runge–Kutta table's order is fixed: nothing to set.
        pub fn set_max_order(&mut self, _q: i32) -> Result<()> {
            Ok(())
        }
        pub fn set_tolerances(&mut self, rtol: f64, atol: &Tolerance) -> Result<()> {
            let m = self.mem.0;
            // SAFETY (both): mem is live; ARKODE copies the vector.
            atol.apply(
                &self.ctx,
                self.n,
                rtol,
                |r, a| check($pkg, unsafe { ffi::$ss(m, r, a) }, stringify!($ss)).map(drop),
                |r, v| check($pkg, unsafe { ffi::$sv(m, r, v.raw) }, stringify!($sv)).map(drop),
            )?;
            self.remember_tolerances(rtol, atol);
            Ok(())
        }
        /// The last step's local error estimates times the error weights.
        pub fn weighted_local_errors(&self) -> Result<Vec<f64>> {
            weighted(&self.ctx, self.n, |e, w| {
                // SAFETY: mem, e and w are live vectors of length n.
                unsafe {
                    check($pkg, ffi::$est(self.mem.0, e), stringify!($est))?;
                    check($pkg, ffi::$wts(self.mem.0, w), stringify!($wts))?;
                }
                Ok(())
            })
        }
        pub fn y(&self) -> &[f64] {
            self.y.as_slice()
        }
        pub fn t(&self) -> f64 {
            self.t
        }
    };
}

/// ARKStep with a DIRK table on `y' = f(t, y)` (all of it implicit): fields
/// drop in declaration order (the memory, solvers, matrix, vectors, data,
/// the context last).
pub struct Dirk {
    pub(crate) mem: ArkMem,
    ls: Option<LinSol>,
    mat: Option<Matrix>,
    y: NVector,
    pub(crate) data: Box<CvData>,
    pub(crate) n: usize,
    pub(crate) t: f64,
    linear: Option<LinearSolverKind>,
    /// The table's order.
    order: i32,
    /// Steps per call of `solve` ([`land`] counts them: one-step mode).
    max_steps: i64,
    /// The step control: `None` for ARKODE's own, else the program's
    /// filtered controller (`filtered.rs`).
    control: Option<Box<Filtered>>,
    /// The first step and the tolerances, as last set (the filtered
    /// controller's first step needs them).
    init_step: Option<f64>,
    tolerances: (f64, Tolerance),
    pub(crate) ctx: Context,
}

impl Dirk {
    /// ARKStep for `y' = rhs(t, y)` from `(t0, y0)` with the DIRK table
    /// `table` (a name of `DIRK_TABLES`), tolerances rtol 1e-6, atol 1e-10
    /// until changed.
    pub fn with_kernels(
        kernels: Kernels,
        table: &str,
        t0: f64,
        y0: &[f64],
        rhs: impl FnMut(f64, &[f64], &mut [f64]) -> CallbackResult + 'static,
    ) -> Result<Self> {
        Self::create(kernels, (table, "ARKODE_ERK_NONE"), t0, y0, Box::new(rhs), None)
    }

    /// ARKStep ImEx for `y' = f_I(t, y) + f_E(t, y)`: `implicit` is `f_I`
    /// (Newton, the linear solver and the Jacobian are its), `explicit`
    /// `f_E`, with the additive pair `(dirk, erk)` (names of `IMEX_TABLES`
    /// and their ERK partners).
    pub fn imex(
        kernels: Kernels,
        (dirk, erk): (&str, &str),
        t0: f64,
        y0: &[f64],
        implicit: impl FnMut(f64, &[f64], &mut [f64]) -> CallbackResult + 'static,
        explicit: impl FnMut(f64, &[f64], &mut [f64]) -> CallbackResult + 'static,
    ) -> Result<Self> {
        Self::create(kernels, (dirk, erk), t0, y0, Box::new(implicit), Some(Box::new(explicit)))
    }

    fn create(kernels: Kernels, (dirk, erk): (&str, &str), t0: f64, y0: &[f64], fi: Box<RhsFn>, fe: Option<Box<RhsFn>>) -> Result<Self> {
        let ctx = Context::new(kernels.effective())?;
        let y = NVector::from_slice(&ctx, y0)?;
        let fe_c = fe.is_some().then_some(ark_f2 as ArkFn);
        // SAFETY: y and ctx are live; the implicit function is ark_fi, the explicit ark_f2.
        let mem = ArkMem(non_null(unsafe { ffi::ARKStepCreate(fe_c, Some(ark_fi), t0, y.raw, ctx.raw) }, "ARKStepCreate")?);
        let mut data = CvData::new(y0.len(), fi);
        data.f2 = fe;
        let dp = &mut *data as *mut CvData as *mut c_void;
        let mp = &mut data.message as *mut Option<String> as *mut c_void;
        let (itable, etable) = (c_name(dirk)?, c_name(erk)?);
        let mut order = 0;
        // SAFETY: mem is live; the box outlives it (dropped after it).
        unsafe {
            check(Package::Ark, ffi::ARKStepSetUserData(mem.0, dp), "ARKStepSetUserData")?;
            check(Package::Ark, ffi::ARKStepSetErrHandlerFn(mem.0, Some(error_handler), mp), "ARKStepSetErrHandlerFn")?;
            check(Package::Ark, ffi::ARKStepSStolerances(mem.0, 1e-6, 1e-10), "ARKStepSStolerances")?;
            if let Some(user) = crate::tables::user_table(dirk) {
                // ARKStepSetTables copies the table.
                let t = user.create()?;
                check(Package::Ark, ffi::ARKStepSetTables(mem.0, user.q, user.p, t.0, std::ptr::null_mut()), "ARKStepSetTables")?;
            } else {
                check(Package::Ark, ffi::ARKStepSetTableName(mem.0, itable.as_ptr(), etable.as_ptr()), "ARKStepSetTableName")?;
            }
            let (mut bi, mut be): (ffi::ARKodeButcherTable, ffi::ARKodeButcherTable) = (std::ptr::null_mut(), std::ptr::null_mut());
            if ffi::ARKStepGetCurrentButcherTables(mem.0, &mut bi, &mut be) >= 0 && !bi.is_null() {
                order = (*bi).q;
            }
        }
        Ok(Dirk {
            mem,
            ls: None,
            mat: None,
            y,
            data,
            n: y0.len(),
            t: t0,
            linear: None,
            order,
            max_steps: DEFAULT_MAX_STEPS,
            control: None,
            init_step: None,
            tolerances: (1e-6, Tolerance::Scalar(1e-10)),
            ctx,
        })
    }

    one_step_common!(Package::Ark, ARKStepSStolerances, ARKStepSVtolerances, ARKStepGetEstLocalErrors, ARKStepGetErrWeights);

    /// The filtered controller's first step is estimated in these tolerances' norm.
    fn remember_tolerances(&mut self, rtol: f64, atol: &Tolerance) {
        self.tolerances = (rtol, atol.clone());
        if let Some(c) = self.control.as_mut() {
            c.tolerances = self.tolerances.clone();
        }
    }

    /// Attaches the Newton iteration's linear solver (once), for a system
    /// of `shape` (GMRES with ARKODE's band preconditioner or none).
    pub fn set_linear_solver(&mut self, kind: LinearSolverKind, prec: PreconditionerKind, shape: &Shape) -> Result<()> {
        let m = self.mem.0;
        // SAFETY: mem, the solver and the matrix are live (kept in self).
        let (mat, lsol) = linsol::attach(&self.ctx, &self.y, self.n, self.ls.is_some(), &mut self.data.pattern, (kind, prec), shape, |ls, a| {
            check(Package::ArkLs, unsafe { ffi::ARKStepSetLinearSolver(m, ls, a) }, "ARKStepSetLinearSolver").map(drop)
        })?;
        if (kind, prec) == (LinearSolverKind::Gmres, PreconditionerKind::Band) {
            // SAFETY: mem is live with an iterative solver attached.
            check(Package::ArkLs, unsafe { ffi::ARKBandPrecInit(m, self.n as _, shape.upper as _, shape.lower as _) }, "ARKBandPrecInit")?;
        }
        self.ls = Some(lsol);
        self.mat = mat;
        self.linear = Some(kind);
        Ok(())
    }

    /// The Jacobian `df/dy` for the linear solver's matrix.
    pub fn set_jacobian(&mut self, jac: impl FnMut(f64, &[f64], &[f64], &mut JacMatrix) -> CallbackResult + 'static) -> Result<()> {
        linsol::takes_jacobian(self.linear)?;
        self.data.jac = Some(Box::new(jac));
        // SAFETY: mem is live with a matrix-based linear solver.
        check(Package::ArkLs, unsafe { ffi::ARKStepSetJacFn(self.mem.0, Some(cv_jac)) }, "ARKStepSetJacFn").map(drop)
    }

    /// GMRES's product `jv = J v` (and its setup at each linear-solver setup).
    pub fn set_jac_times(
        &mut self,
        setup: impl FnMut(f64, &[f64], &[f64]) -> CallbackResult + 'static,
        times: impl FnMut(f64, &[f64], &[f64], &[f64], &mut [f64]) -> CallbackResult + 'static,
    ) -> Result<()> {
        if self.linear != Some(LinearSolverKind::Gmres) {
            return Err(Error::Invalid("a Jacobian-times-vector function is for GMRES".into()));
        }
        self.data.jt_setup = Some(Box::new(setup));
        self.data.jt_times = Some(Box::new(times));
        // SAFETY: mem is live with an iterative linear solver; the closures
        // live in the callback box, which outlives mem's use of them.
        check(Package::ArkLs, unsafe { ffi::ARKStepSetJacTimes(self.mem.0, Some(cv_jt_setup), Some(cv_jt_times)) }, "ARKStepSetJacTimes").map(drop)
    }

    /// Maximum steps per call of `solve` (counted by [`land`]), and per
    /// evolve call as MRIStep's inner integrator.
    pub fn set_max_steps(&mut self, n: i64) -> Result<()> {
        self.max_steps = positive_steps(n)?;
        // SAFETY: mem is live.
        check(Package::Ark, unsafe { ffi::ARKStepSetMaxNumSteps(self.mem.0, n as c_long) }, "ARKStepSetMaxNumSteps").map(drop)
    }

    /// The first step (the filtered control's too).
    pub fn set_init_step(&mut self, h: f64) -> Result<()> {
        self.init_step = Some(h);
        if let Some(c) = self.control.as_mut() {
            c.init = Some(h);
        }
        // SAFETY: mem is live.
        check(Package::Ark, unsafe { ffi::ARKStepSetInitStep(self.mem.0, h) }, "ARKStepSetInitStep").map(drop)
    }

    setters! { Package::Ark;
        /// Safety factor of the nonlinear convergence test (ARKODE's default 0.1).
        set_nonlin_conv_coef(c: f64) => ARKStepSetNonlinConvCoef;
        /// Steps between linear-solver setups (ARKODE's default 20).
        set_lsetup_frequency(n: i32) => ARKStepSetLSetupFrequency as c_int;
        /// Relative change of gamma that forces a setup (ARKODE's default 0.2).
        set_delta_gamma_max(d: f64) => ARKStepSetDeltaGammaMax;
        /// Nonlinear convergence failures allowed in one step, each cutting
        /// the step by 4 (ARKODE's default 10).
        set_max_conv_fails(n: i32) => ARKStepSetMaxConvFails as c_int;
        /// Newton iterations allowed in one stage (ARKODE's default 3).
        set_max_nonlin_iters(n: i32) => ARKStepSetMaxNonlinIters as c_int;
    }
    setters! { Package::ArkLs;
        /// Steps between Jacobian evaluations (ARKODE's default 51).
        set_jac_eval_frequency(n: i64) => ARKStepSetJacEvalFrequency as c_long;
        /// Krylov solvers: the linear tolerance as a fraction of the nonlinear one.
        set_eps_lin(e: f64) => ARKStepSetEpsLin;
    }

    /// Restarts from `(t0, y0)` with the same options; resets the counters.
    pub fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<()> {
        if y0.len() != self.n {
            return Err(Error::Invalid(format!("y0 has {} components, the system {}", y0.len(), self.n)));
        }
        self.y.as_mut_slice().copy_from_slice(y0);
        // SAFETY: mem and y are live.
        let fe = self.data.f2.is_some().then_some(ark_f2 as ArkFn);
        check(Package::Ark, unsafe { ffi::ARKStepReInit(self.mem.0, fe, Some(ark_fi), t0, self.y.raw) }, "ARKStepReInit")?;
        self.t = t0;
        if let Some(c) = self.control.as_mut() {
            c.restart();
        }
        Ok(())
    }

    /// Moves to `(t, y)` keeping the options and counters (ARKStepReset).
    pub fn reset(&mut self, t: f64, y: &[f64]) -> Result<()> {
        if y.len() != self.n {
            return Err(Error::Invalid(format!("y has {} components, the system {}", y.len(), self.n)));
        }
        self.y.as_mut_slice().copy_from_slice(y);
        // SAFETY: mem and y are live.
        check(Package::Ark, unsafe { ffi::ARKStepReset(self.mem.0, t, self.y.raw) }, "ARKStepReset")?;
        self.t = t;
        if let Some(c) = self.control.as_mut() {
            c.moved();
        }
        Ok(())
    }

    /// Integrates to `tout`, landing on it; returns the time reached.
    pub fn solve(&mut self, tout: f64) -> Result<f64> {
        if self.ls.is_none() {
            return Err(Error::Invalid("a DIRK method's Newton iteration needs a linear solver".into()));
        }
        if self.linear == Some(LinearSolverKind::Klu) && self.data.jac.is_none() {
            return Err(Error::Invalid("KLU needs a user Jacobian (set_jacobian)".into()));
        }
        if let Some(c) = self.control.as_ref() {
            if self.linear == Some(LinearSolverKind::Gmres) && c.own.is_none() {
                return Err(Error::Invalid("the filtered control with GMRES needs the filter's Jacobian (set_filter_jacobian)".into()));
            }
            return self.solve_filtered(tout);
        }
        self.data.message = None;
        let _scope = self.ctx.enter();
        let (m, y) = (self.mem.0, self.y.raw);
        // SAFETY (the four calls): mem and y are live; callbacks are guarded.
        let t = land(
            &mut self.t,
            tout,
            (self.max_steps, &mut self.data.message),
            |_| unsafe {
                let mut h = 0.0;
                ffi::ARKStepGetCurrentStep(m, &mut h);
                h
            },
            |t0, h| unsafe {
                ffi::ARKStepReset(m, t0, y);
                ffi::ARKStepSetInitStep(m, h);
            },
            |t| unsafe { ffi::ARKStepEvolve(m, tout, y, t, ffi::ARK_ONE_STEP as c_int) },
        );
        let (t, rc) = t;
        finish(&mut self.data, Package::Ark, "ARKStepEvolve", rc, t)
    }

    /// ARKStep's counters (`rhs_evals`: the implicit function's).
    pub fn stats(&self) -> Stats {
        let m = self.mem.0;
        let mut s = Stats::default();
        // SAFETY: mem is live; the getters only read.
        unsafe {
            read_counters!(m, s;
                ARKStepGetNumSteps => steps,
                ARKStepGetNumLinSolvSetups => lin_setups,
                ARKStepGetNumErrTestFails => err_test_fails,
                ARKStepGetNumNonlinSolvIters => nonlin_iters,
                ARKStepGetNumNonlinSolvConvFails => nonlin_conv_fails);
            if self.ls.is_some() {
                read_counters!(m, s;
                    ARKStepGetNumJacEvals => jac_evals,
                    ARKStepGetNumLinRhsEvals => rhs_evals_jac,
                    ARKStepGetNumLinIters => lin_iters,
                    ARKStepGetNumLinConvFails => lin_conv_fails,
                    ARKStepGetNumPrecEvals => prec_evals,
                    ARKStepGetNumPrecSolves => prec_solves);
            }
            let (mut fe, mut fi): (c_long, c_long) = (0, 0);
            if ffi::ARKStepGetNumRhsEvals(m, &mut fe, &mut fi) >= 0 {
                s.rhs_evals = (fe + fi) as i64;
            }
            let mut h = 0.0;
            if ffi::ARKStepGetLastStep(m, &mut h) >= 0 {
                s.last_step = h;
            }
            if ffi::ARKStepGetCurrentTime(m, &mut h) >= 0 {
                s.current_time = h;
            }
        }
        s.last_order = self.order;
        if let Some(c) = self.control.as_ref() {
            // The controller's own counts: accepted steps, rejected ones,
            // steps cut after a Newton failure (ARKODE's count every attempt).
            s.steps = c.counts.steps;
            s.err_test_fails = c.counts.rejects;
            s.nonlin_conv_fails = c.counts.conv_fails;
            s.last_step = c.counts.last_step;
            s.current_time = self.t;
        }
        s
    }

    /// Who controls the steps, with which settings. `Filtered` (the
    /// program's controller on the filtered estimate, `filtered.rs`) takes
    /// ARKStep into fixed-step mode with the implicit stages' derivatives
    /// deduced and a setup when `γ` has moved by [`FILTER_DELTA_GAMMA`];
    /// `Arkode` gives the settings to ARKODE's adaptivity. Set after the
    /// linear solver and the tolerances; [`Dirk::set_deduce_rhs`] and
    /// [`Dirk::set_predictor`] after it.
    pub fn set_step_control(&mut self, control: StepControl, settings: &ControlSettings) -> Result<()> {
        settings.check().map_err(|(k, why)| Error::Invalid(format!("{k}: {why}")))?;
        let m = self.mem.0;
        if control == StepControl::Arkode {
            self.control = None;
            self.data.stages = None;
            // SAFETY (all): mem is live.
            unsafe {
                check(Package::Ark, ffi::ARKStepSetFixedStep(m, 0.0), "ARKStepSetFixedStep")?;
                check(Package::Ark, ffi::ARKStepSetPostprocessStageFn(m, None), "ARKStepSetPostprocessStageFn")?;
                check(Package::Ark, ffi::ARKStepSetSafetyFactor(m, settings.safety), "ARKStepSetSafetyFactor")?;
                check(Package::Ark, ffi::ARKStepSetErrorBias(m, settings.bias), "ARKStepSetErrorBias")?;
                check(Package::Ark, ffi::ARKStepSetMaxGrowth(m, settings.growth), "ARKStepSetMaxGrowth")?;
                check(Package::Ark, ffi::ARKStepSetMaxEFailGrowth(m, settings.shrink), "ARKStepSetMaxEFailGrowth")?;
                check(Package::Ark, ffi::ARKStepSetFixedStepBounds(m, 1.0, settings.hold), "ARKStepSetFixedStepBounds")?;
                check(Package::Ark, ffi::ARKStepSetMaxErrTestFails(m, settings.max_rejects as c_int), "ARKStepSetMaxErrTestFails")?;
                // ARKODE's PI: h e^(-k1/k) e_prev^(k2/k); its I controller: h e^(-k1/k).
                let (method, mut k) = if settings.k_p == 0.0 { (2, [settings.k_i, 0.0, 0.0]) } else { (1, [settings.k_i + settings.k_p, settings.k_p, 0.0]) };
                check(Package::Ark, ffi::ARKStepSetAdaptivityMethod(m, method, 0, 0, k.as_mut_ptr()), "ARKStepSetAdaptivityMethod")?;
            }
            return Ok(());
        }
        let (mut bi, mut be): (ffi::ARKodeButcherTable, ffi::ARKodeButcherTable) = (std::ptr::null_mut(), std::ptr::null_mut());
        // SAFETY: mem is live; the tables are ARKODE's and read at once.
        let (implicit, explicit) = unsafe {
            check(Package::Ark, ffi::ARKStepGetCurrentButcherTables(m, &mut bi, &mut be), "ARKStepGetCurrentButcherTables")?;
            if bi.is_null() {
                return Err(Error::Invalid("ARKStep has no implicit table".into()));
            }
            (Tableau::read("implicit", bi)?, if be.is_null() { None } else { Some(Tableau::read("explicit", be)?) })
        };
        let (mut f, rec) = Filtered::new(&self.ctx, self.n, *settings, &implicit, explicit.as_ref())?;
        f.init = self.init_step;
        f.tolerances = self.tolerances.clone();
        self.data.stages = Some(rec);
        self.control = Some(Box::new(f));
        // SAFETY (all): mem is live; ark_stage reads the callback box set at creation.
        unsafe {
            check(Package::Ark, ffi::ARKStepSetDeduceImplicitRhs(m, 1), "ARKStepSetDeduceImplicitRhs")?;
            check(Package::Ark, ffi::ARKStepSetPostprocessStageFn(m, Some(filtered::ark_stage)), "ARKStepSetPostprocessStageFn")?;
            check(Package::Ark, ffi::ARKStepSetDeltaGammaMax(m, FILTER_DELTA_GAMMA), "ARKStepSetDeltaGammaMax")?;
        }
        Ok(())
    }

    /// Whether ARKODE deduces the implicit stages' derivatives from their
    /// values (`ARKStepSetDeduceImplicitRhs`) rather than evaluating `f_I`
    /// there: the filtered control needs it (its estimate is formed from
    /// the stage values).
    pub fn set_deduce_rhs(&mut self, deduce: bool) -> Result<()> {
        if self.control.is_some() && !deduce {
            return Err(Error::Invalid("the filtered control forms its estimate from deduced stage derivatives".into()));
        }
        // SAFETY: mem is live.
        check(Package::Ark, unsafe { ffi::ARKStepSetDeduceImplicitRhs(self.mem.0, deduce as c_int) }, "ARKStepSetDeduceImplicitRhs").map(drop)
    }

    /// The first guess of each stage's Newton iteration
    /// (`ARKStepSetPredictorMethod`: 0 the step's start, 1 the last step's
    /// interpolant of highest order, …, 5 ARKODE's minimum-correction one).
    pub fn set_predictor(&mut self, method: i32) -> Result<()> {
        // SAFETY: mem is live.
        check(Package::Ark, unsafe { ffi::ARKStepSetPredictorMethod(self.mem.0, method as c_int) }, "ARKStepSetPredictorMethod").map(drop)
    }

    /// The filtered control with GMRES: the Jacobian of the filter's own
    /// band matrix `I − hγJ` (half-bandwidths `upper`, `lower`).
    pub fn set_filter_jacobian(&mut self, (upper, lower): (usize, usize), jac: impl FnMut(f64, &[f64], &mut JacMatrix) -> CallbackResult + 'static) -> Result<()> {
        let own = OwnFilter::new(&self.ctx, &self.y, self.n, (upper, lower), Box::new(jac))?;
        match self.control.as_mut() {
            Some(c) => {
                c.own = Some(own);
                Ok(())
            }
            None => Err(Error::Invalid("the filter's Jacobian is for the filtered control".into())),
        }
    }

    /// Whether the steps are the program's filtered control's.
    pub fn step_control(&self) -> StepControl {
        if self.control.is_some() {
            StepControl::Filtered
        } else {
            StepControl::Arkode
        }
    }
}

/// ERKStep with an explicit table on `y' = f(t, y)`: no linear algebra.
pub struct Erk {
    mem: ErkMem,
    y: NVector,
    data: Box<CvData>,
    n: usize,
    t: f64,
    order: i32,
    max_steps: i64,
    ctx: Context,
}

impl Erk {
    /// ERKStep for `y' = rhs(t, y)` from `(t0, y0)` with the explicit table
    /// `table` (a name of `ERK_TABLES`).
    pub fn with_kernels(
        kernels: Kernels,
        table: &str,
        t0: f64,
        y0: &[f64],
        rhs: impl FnMut(f64, &[f64], &mut [f64]) -> CallbackResult + 'static,
    ) -> Result<Self> {
        let ctx = Context::new(kernels.effective())?;
        let y = NVector::from_slice(&ctx, y0)?;
        // SAFETY: y and ctx are live.
        let mem = ErkMem(non_null(unsafe { ffi::ERKStepCreate(Some(cv_rhs), t0, y.raw, ctx.raw) }, "ERKStepCreate")?);
        let mut data = CvData::new(y0.len(), Box::new(rhs));
        let dp = &mut *data as *mut CvData as *mut c_void;
        let mp = &mut data.message as *mut Option<String> as *mut c_void;
        let name = c_name(table)?;
        let mut order = 0;
        // SAFETY: mem is live; the box outlives it.
        unsafe {
            check(Package::Erk, ffi::ERKStepSetUserData(mem.0, dp), "ERKStepSetUserData")?;
            check(Package::Erk, ffi::ERKStepSetErrHandlerFn(mem.0, Some(error_handler), mp), "ERKStepSetErrHandlerFn")?;
            check(Package::Erk, ffi::ERKStepSStolerances(mem.0, 1e-6, 1e-10), "ERKStepSStolerances")?;
            if let Some(user) = crate::tables::user_table(table) {
                // ERKStepSetTable copies the table.
                let t = user.create()?;
                check(Package::Erk, ffi::ERKStepSetTable(mem.0, t.0), "ERKStepSetTable")?;
            } else {
                check(Package::Erk, ffi::ERKStepSetTableName(mem.0, name.as_ptr()), "ERKStepSetTableName")?;
            }
            let mut b: ffi::ARKodeButcherTable = std::ptr::null_mut();
            if ffi::ERKStepGetCurrentButcherTable(mem.0, &mut b) >= 0 && !b.is_null() {
                order = (*b).q;
            }
        }
        Ok(Erk { mem, y, data, n: y0.len(), t: t0, order, max_steps: DEFAULT_MAX_STEPS, ctx })
    }

    one_step_common!(Package::Erk, ERKStepSStolerances, ERKStepSVtolerances, ERKStepGetEstLocalErrors, ERKStepGetErrWeights);

    /// ARKODE's own control keeps them.
    fn remember_tolerances(&mut self, _rtol: f64, _atol: &Tolerance) {}

    /// Maximum steps per call of `solve` (counted by [`land`]).
    pub fn set_max_steps(&mut self, n: i64) -> Result<()> {
        self.max_steps = positive_steps(n)?;
        Ok(())
    }

    setters! { Package::Erk;
        set_init_step(h: f64) => ERKStepSetInitStep;
    }

    /// Restarts from `(t0, y0)`; resets the counters.
    pub fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<()> {
        if y0.len() != self.n {
            return Err(Error::Invalid(format!("y0 has {} components, the system {}", y0.len(), self.n)));
        }
        self.y.as_mut_slice().copy_from_slice(y0);
        // SAFETY: mem and y are live.
        check(Package::Erk, unsafe { ffi::ERKStepReInit(self.mem.0, Some(cv_rhs), t0, self.y.raw) }, "ERKStepReInit")?;
        self.t = t0;
        Ok(())
    }

    /// Integrates to `tout`, landing on it ([`land`]); returns the time reached.
    pub fn solve(&mut self, tout: f64) -> Result<f64> {
        self.data.message = None;
        let _scope = self.ctx.enter();
        let (m, y) = (self.mem.0, self.y.raw);
        // SAFETY (the four calls): mem and y are live; callbacks are guarded.
        let (t, rc) = land(
            &mut self.t,
            tout,
            (self.max_steps, &mut self.data.message),
            |_| unsafe {
                let mut h = 0.0;
                ffi::ERKStepGetCurrentStep(m, &mut h);
                h
            },
            |t0, h| unsafe {
                ffi::ERKStepReset(m, t0, y);
                ffi::ERKStepSetInitStep(m, h);
            },
            |t| unsafe { ffi::ERKStepEvolve(m, tout, y, t, ffi::ARK_ONE_STEP as c_int) },
        );
        finish(&mut self.data, Package::Erk, "ERKStepEvolve", rc, t)
    }

    pub fn stats(&self) -> Stats {
        let m = self.mem.0;
        let mut s = Stats::default();
        // SAFETY: mem is live; the getters only read.
        unsafe {
            read_counters!(m, s;
                ERKStepGetNumSteps => steps,
                ERKStepGetNumRhsEvals => rhs_evals,
                ERKStepGetNumErrTestFails => err_test_fails);
            let mut h = 0.0;
            if ffi::ERKStepGetLastStep(m, &mut h) >= 0 {
                s.last_step = h;
            }
            if ffi::ERKStepGetCurrentTime(m, &mut h) >= 0 {
                s.current_time = h;
            }
        }
        s.last_order = self.order;
        s
    }
}

/// SUNDIALS' default of steps per output (500).
pub(crate) const DEFAULT_MAX_STEPS: i64 = 500;

pub(crate) fn positive_steps(n: i64) -> Result<i64> {
    if n > 0 {
        Ok(n)
    } else {
        Err(Error::Invalid(format!("the maximum number of steps must be > 0, got {n}")))
    }
}

/// Steps one at a time to `tout` and lands on it: when the next step
/// (`next_step()`) would reach or pass `tout`, the stepper is reset at the
/// state reached with that remaining interval as its first step
/// (`reset(t, h)`), so that the output is a step's own end (ARK_ONE_STEP
/// copies it), never ARKODE 5.4's interpolation, which at a step's end
/// evaluates the previous step's interpolant and writes it into the state
/// (docs/numerics.md). `step(&mut t)` takes one step; `*t_now` is the time
/// reached. More than `limit.0` steps in one call stop it with
/// `ARK_TOO_MUCH_WORK` and a message in `limit.1` (ARKODE's own limit
/// counts the steps of one evolve call, here always one). Returns the time
/// and the last return code.
pub(crate) fn land(
    t_now: &mut f64,
    tout: f64,
    limit: (i64, &mut Option<String>),
    next_step: impl Fn(f64) -> f64,
    reset: impl Fn(f64, f64),
    mut step: impl FnMut(&mut f64) -> c_int,
) -> (f64, c_int) {
    let close = |t: f64| (tout - t).abs() <= 1e-14 * tout.abs().max(1e-300);
    let mut rc = 0;
    let mut fresh = false;
    let mut taken = 0i64;
    while !close(*t_now) && *t_now < tout {
        if taken >= limit.0 {
            *limit.1 = Some(format!("mxstep ({}) steps taken before reaching tout", limit.0));
            return (*t_now, ffi::ARK_TOO_MUCH_WORK);
        }
        taken += 1;
        let h = next_step(*t_now);
        if !fresh && h > 0.0 && *t_now + h >= tout {
            reset(*t_now, tout - *t_now);
            fresh = true;
        }
        let mut t = *t_now;
        rc = step(&mut t);
        if rc < 0 {
            *t_now = t;
            return (t, rc);
        }
        if t > *t_now {
            fresh = false;
        }
        *t_now = t;
    }
    if close(*t_now) {
        *t_now = tout;
    }
    (*t_now, rc)
}

/// The outcome of an evolve call: a caught panic first, then a failure flag.
pub(crate) fn finish(data: &mut CvData, pkg: Package, func: &'static str, rc: c_int, t: f64) -> Result<f64> {
    if let Some((tp, message)) = data.panic.take() {
        return Err(Error::CallbackPanic { func, t: tp, message });
    }
    if rc < 0 {
        return Err(Error::Sundials { func, flag: rc, name: flag_name(pkg, rc), t: Some(t), message: data.message.take() });
    }
    Ok(t)
}
