//! ARKODE's MRIStep: a multirate infinitesimal GARK method on `y' =
//! f_S(t, y) + f_F(t, y)` (docs/numerics.md, "ARKODE's one-step and
//! multirate methods"): the slow part by an explicit or implicit coupling
//! at a fixed slow step set before each step, the fast part by a custom
//! inner stepper around a [`Dirk`] that adds MRIStep's forcing and lands
//! on each stage's end. Ownership as in `ark.rs`: the inner ARKStep owns
//! the context, which drops last.

use std::cell::{Cell, RefCell};
use std::os::raw::{c_int, c_long, c_void};
use std::rc::Rc;

use crate::ark::{c_name, finish, land, positive_steps, ArkFn, Dirk, DEFAULT_MAX_STEPS};
use crate::callback::{error_handler, guarded, CallbackResult};
use crate::cvode::{cv_jac, cv_rhs, CvData, RhsFn};
use crate::error::{check, non_null, Error, Package, Result};
use crate::ffi;
use crate::linsol::{self, LinSol};
use crate::matrix::{JacMatrix, Matrix};
use crate::nvector::{slice, slice_mut, NVector};
use crate::options::{Shape, Tolerance};
use crate::solver_options::{Kernels, LinearSolverKind, PreconditionerKind};
use crate::stats::{read_counters, Stats};

struct MriMem(*mut c_void);
impl Drop for MriMem {
    fn drop(&mut self) {
        // SAFETY: made by MRIStepCreate; MRIStepFree nulls the pointer.
        unsafe { ffi::MRIStepFree(&mut self.0) }
    }
}

struct InnerStepper(ffi::MRIStepInnerStepper);
impl Drop for InnerStepper {
    fn drop(&mut self) {
        // SAFETY: made by ARKStepCreateMRIStepInnerStepper; freed after the
        // MRIStep memory that used it, before the ARKStep it wraps.
        unsafe {
            ffi::MRIStepInnerStepper_Free(&mut self.0);
        }
    }
}

/// How an MRI coupling treats the slow part.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlowKind {
    Explicit,
    Implicit,
    ImEx,
}

/// The kind and order of an MRI coupling of `MRI_COUPLINGS`, loaded by name.
pub fn coupling_kind(name: &str) -> Result<(SlowKind, i32)> {
    let c = c_name(name)?;
    // SAFETY: the loader returns a new coupling or null; freed here.
    unsafe {
        let m = ffi::MRIStepCoupling_LoadTableByName(c.as_ptr());
        let m = non_null(m, "MRIStepCoupling_LoadTableByName")?;
        let kind = match (!(*m).W.is_null(), !(*m).G.is_null()) {
            (true, true) => SlowKind::ImEx,
            (false, true) => SlowKind::Implicit,
            _ => SlowKind::Explicit,
        };
        let q = (*m).q;
        ffi::MRIStepCoupling_Free(m);
        Ok((kind, q))
    }
}

/// MRIStep on `y' = f_S(t, y) + f_F(t, y)`: the slow part by a multirate
/// infinitesimal GARK coupling (explicit or implicit; an implicit one with
/// its own Newton iteration and linear solver) at a fixed slow step, the
/// fast part by an inner ARKStep (a [`Dirk`], adaptive, with its own
/// linear solver) over each slow stage. ARKODE 5.4 holds the slow step
/// fixed within a call; [`Mri::solve`] sets it at each call from
/// [`Mri::slow_step`]. The inner ARKStep owns the context, which everything
/// here was made in; it drops last.
pub struct Mri {
    mem: MriMem,
    /// Kept for its drop (after `mem`, before `inner`).
    _stepper: InnerStepper,
    ls: Option<LinSol>,
    mat: Option<Matrix>,
    y: NVector,
    data: Box<CvData>,
    n: usize,
    t: f64,
    kind: SlowKind,
    order: i32,
    rtol: f64,
    /// The slow step's factor `c` of [`Mri::slow_step`].
    slow_factor: f64,
    max_steps: i64,
    linear: Option<LinearSolverKind>,
    /// The first output time asked for (the floor of [`Mri::slow_step`]).
    first_output: Option<f64>,
    inner: Box<Inner>,
}

/// The fast integrator behind MRIStep's custom inner stepper: a DIRK whose
/// right-hand side is the fast part plus MRIStep's forcing, evolved over
/// each slow stage by [`Dirk::solve`] (so that a stage ends on a step's own
/// end, never on ARKODE 5.4's interpolation at a stop time, which
/// `ARKStepCreateMRIStepInnerStepper`'s stepper returns).
struct Inner {
    dirk: Dirk,
    /// The fast part without the forcing (MRIStep's full right-hand side).
    fast: Rc<RefCell<Box<RhsFn>>>,
    /// The last failure of an evolve call.
    message: Option<String>,
}

/// `f += sum_k ((t - t_shift)/t_scale)^k forcing_k`, MRIStep's forcing of
/// the current slow stage.
///
/// # Safety
/// `stepper` is the live inner stepper during one of MRIStep's calls.
unsafe fn add_forcing(stepper: ffi::MRIStepInnerStepper, t: f64, f: &mut [f64]) -> CallbackResult {
    let (mut shift, mut scale, mut forcing, mut k) = (0.0, 1.0, std::ptr::null_mut(), 0);
    if ffi::MRIStepInnerStepper_GetForcingData(stepper, &mut shift, &mut scale, &mut forcing, &mut k) < 0 {
        return Err(crate::CallbackError::Fatal);
    }
    let tau = (t - shift) / scale;
    let mut p = 1.0;
    for j in 0..k.max(0) as usize {
        let v = slice(*forcing.add(j), f.len());
        for (fi, vi) in f.iter_mut().zip(v) {
            *fi += p * vi;
        }
        p *= tau;
    }
    Ok(())
}

/// The inner state of `stepper`'s content.
///
/// # Safety
/// The content was set to a live `Inner`.
unsafe fn inner_of<'a>(stepper: ffi::MRIStepInnerStepper) -> Option<&'a mut Inner> {
    let mut c: *mut c_void = std::ptr::null_mut();
    if ffi::MRIStepInnerStepper_GetContent(stepper, &mut c) < 0 || c.is_null() {
        return None;
    }
    Some(&mut *(c as *mut Inner))
}

/// Evolves the fast integrator from `(t0, y)` to `tout` (resetting it
/// there unless it stands at that state), the result in `y`.
unsafe extern "C" fn inner_evolve(stepper: ffi::MRIStepInnerStepper, t0: f64, tout: f64, y: ffi::N_Vector) -> c_int {
    let Some(inner) = inner_of(stepper) else { return -1 };
    let n = inner.dirk.n;
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let ys = slice_mut(y, n);
        if !(inner.dirk.t == t0 && inner.dirk.y() == &ys[..]) {
            inner.dirk.reset(t0, ys)?;
        }
        inner.dirk.solve(tout)?;
        ys.copy_from_slice(inner.dirk.y());
        Ok::<(), Error>(())
    }));
    match r {
        Ok(Ok(())) => 0,
        Ok(Err(e)) => {
            inner.message = Some(e.to_string());
            -1
        }
        Err(_) => {
            inner.message = Some("the fast integrator panicked".into());
            -1
        }
    }
}

/// The fast part without the forcing.
unsafe extern "C" fn inner_full_rhs(stepper: ffi::MRIStepInnerStepper, t: f64, y: ffi::N_Vector, f: ffi::N_Vector, _mode: c_int) -> c_int {
    let Some(inner) = inner_of(stepper) else { return -1 };
    let n = inner.dirk.n;
    let fast = inner.fast.clone();
    guarded(&mut inner.dirk.data.panic, t, || (fast.borrow_mut())(t, slice(y, n), slice_mut(f, n)))
}

unsafe extern "C" fn inner_reset(stepper: ffi::MRIStepInnerStepper, t: f64, y: ffi::N_Vector) -> c_int {
    let Some(inner) = inner_of(stepper) else { return -1 };
    let n = inner.dirk.n;
    match inner.dirk.reset(t, slice(y, n)) {
        Ok(()) => 0,
        Err(_) => -1,
    }
}

impl Mri {
    /// MRIStep with the coupling `coupling` (a name of `MRI_COUPLINGS`)
    /// from `(t0, y0)`: `slow` is `f_S` (taken explicitly or implicitly as
    /// the coupling says; ImEx couplings are refused: the slow part here is
    /// one function), `inner` integrates `f_F` (made from the same `y0`).
    pub fn new(
        kernels: Kernels,
        (inner_table, coupling): (&str, &str),
        t0: f64,
        y0: &[f64],
        fast: impl FnMut(f64, &[f64], &mut [f64]) -> CallbackResult + 'static,
        slow: impl FnMut(f64, &[f64], &mut [f64]) -> CallbackResult + 'static,
    ) -> Result<Self> {
        let (kind, order) = coupling_kind(coupling)?;
        if kind == SlowKind::ImEx {
            return Err(Error::Invalid(format!("{coupling} is an ImEx coupling; the slow part is one function (an explicit or implicit coupling)")));
        }
        let fast: Rc<RefCell<Box<RhsFn>>> = Rc::new(RefCell::new(Box::new(fast)));
        let handle: Rc<Cell<ffi::MRIStepInnerStepper>> = Rc::new(Cell::new(std::ptr::null_mut()));
        let (f, hd) = (fast.clone(), handle.clone());
        let dirk = Dirk::with_kernels(kernels, inner_table, t0, y0, move |t, y, ydot| {
            (f.borrow_mut())(t, y, ydot)?;
            // SAFETY: the stepper is set before MRIStep calls anything.
            unsafe { add_forcing(hd.get(), t, ydot) }
        })?;
        let mut inner = Box::new(Inner { dirk, fast, message: None });
        let ctx = inner.dirk.ctx.raw;
        let y = NVector::from_slice(&inner.dirk.ctx, y0)?;
        let mut raw: ffi::MRIStepInnerStepper = std::ptr::null_mut();
        // SAFETY: the context is live; the content (the boxed Inner) outlives the stepper.
        unsafe {
            check(Package::Mri, ffi::MRIStepInnerStepper_Create(ctx, &mut raw), "MRIStepInnerStepper_Create")?;
        }
        let stepper = InnerStepper(raw);
        // SAFETY: the stepper is live; the trampolines read the content.
        unsafe {
            check(Package::Mri, ffi::MRIStepInnerStepper_SetContent(raw, &mut *inner as *mut Inner as *mut c_void), "MRIStepInnerStepper_SetContent")?;
            check(Package::Mri, ffi::MRIStepInnerStepper_SetEvolveFn(raw, Some(inner_evolve)), "MRIStepInnerStepper_SetEvolveFn")?;
            check(Package::Mri, ffi::MRIStepInnerStepper_SetFullRhsFn(raw, Some(inner_full_rhs)), "MRIStepInnerStepper_SetFullRhsFn")?;
            check(Package::Mri, ffi::MRIStepInnerStepper_SetResetFn(raw, Some(inner_reset)), "MRIStepInnerStepper_SetResetFn")?;
        }
        handle.set(raw);
        let (fse, fsi) = match kind {
            SlowKind::Explicit => (Some(cv_rhs as ArkFn), None),
            _ => (None, Some(cv_rhs as ArkFn)),
        };
        // SAFETY: y, the stepper and the context are live.
        let mem = MriMem(non_null(unsafe { ffi::MRIStepCreate(fse, fsi, t0, y.raw, stepper.0, ctx) }, "MRIStepCreate")?);
        let mut data = CvData::new(y0.len(), Box::new(slow));
        let dp = &mut *data as *mut CvData as *mut c_void;
        let mp = &mut data.message as *mut Option<String> as *mut c_void;
        let name = c_name(coupling)?;
        // SAFETY: mem is live; the coupling is copied by MRIStepSetCoupling
        // and freed here; the box outlives mem.
        unsafe {
            check(Package::Mri, ffi::MRIStepSetUserData(mem.0, dp), "MRIStepSetUserData")?;
            check(Package::Mri, ffi::MRIStepSetErrHandlerFn(mem.0, Some(error_handler), mp), "MRIStepSetErrHandlerFn")?;
            let c = non_null(ffi::MRIStepCoupling_LoadTableByName(name.as_ptr()), "MRIStepCoupling_LoadTableByName")?;
            let rc = ffi::MRIStepSetCoupling(mem.0, c);
            ffi::MRIStepCoupling_Free(c);
            check(Package::Mri, rc, "MRIStepSetCoupling")?;
            check(Package::Mri, ffi::MRIStepSStolerances(mem.0, 1e-6, 1e-10), "MRIStepSStolerances")?;
            if kind == SlowKind::Implicit {
                check(Package::Mri, ffi::MRIStepSetNonlinConvCoef(mem.0, SLOW_NONLIN_COEF), "MRIStepSetNonlinConvCoef")?;
                check(Package::Mri, ffi::MRIStepSetMaxNonlinIters(mem.0, 10), "MRIStepSetMaxNonlinIters")?;
            }
        }
        Ok(Mri {
            mem,
            _stepper: stepper,
            ls: None,
            mat: None,
            y,
            data,
            n: y0.len(),
            t: t0,
            kind,
            order,
            rtol: 1e-6,
            slow_factor: 1.0,
            max_steps: DEFAULT_MAX_STEPS,
            linear: None,
            first_output: None,
            inner,
        })
    }

    /// Whether the coupling takes the slow part implicitly (it then needs
    /// a linear solver).
    pub fn implicit(&self) -> bool {
        self.kind == SlowKind::Implicit
    }
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        self.inner.dirk.set_threads(threads)
    }
    pub fn threads(&self) -> usize {
        self.inner.dirk.threads()
    }
    pub fn kernels(&self) -> Kernels {
        self.y.kernels()
    }
    /// The coupling's order.
    pub fn order(&self) -> i32 {
        self.order
    }
    /// A coupling's order is fixed: nothing to set.
    pub fn set_max_order(&mut self, _q: i32) -> Result<()> {
        Ok(())
    }
    /// The factor `c` of [`Mri::slow_step`] (default 1).
    pub fn set_slow_factor(&mut self, c: f64) -> Result<()> {
        if !(c > 0.0 && c.is_finite()) {
            return Err(Error::Invalid(format!("the slow step's factor must be > 0, got {c}")));
        }
        self.slow_factor = c;
        Ok(())
    }

    /// The slow step's rule at `t`: `c r max(t, r t_1)`, `r = rtol^(1/q)`,
    /// `q` the coupling's order, `t_1` the first output time. A solution
    /// that starts from rest changes on the time scale of its age, so a
    /// slow step proportional to `t` keeps the slow part's local error per
    /// step near `c^(q+1) rtol^((q+1)/q)`, about `rtol` per unit of `ln t`;
    /// the floor `r t_1` starts it. A sweep's tolerance axis moves it.
    pub fn slow_step(&self, t: f64) -> f64 {
        self.slow_rule()(t)
    }

    fn slow_rule(&self) -> impl Fn(f64) -> f64 {
        let r = self.rtol.powf(1.0 / self.order.max(1) as f64);
        let (c, floor) = (self.slow_factor, r * self.first_output.unwrap_or(0.0));
        move |t: f64| c * r * t.abs().max(floor)
    }

    /// Both the slow and the fast integrator's tolerances.
    pub fn set_tolerances(&mut self, rtol: f64, atol: &Tolerance) -> Result<()> {
        self.inner.dirk.set_tolerances(rtol, atol)?;
        let m = self.mem.0;
        // SAFETY (both): mem is live; MRIStep copies the vector.
        atol.apply(
            &self.inner.dirk.ctx,
            self.n,
            rtol,
            |r, a| check(Package::Mri, unsafe { ffi::MRIStepSStolerances(m, r, a) }, "MRIStepSStolerances").map(drop),
            |r, v| check(Package::Mri, unsafe { ffi::MRIStepSVtolerances(m, r, v.raw) }, "MRIStepSVtolerances").map(drop),
        )?;
        self.rtol = rtol;
        Ok(())
    }

    /// The inner (fast) integrator, to configure its Newton iteration.
    pub fn inner_mut(&mut self) -> &mut Dirk {
        &mut self.inner.dirk
    }

    /// Slow steps per call of `solve` (counted by [`land`]); the inner
    /// integrator's steps per slow stage are limited by the same number.
    pub fn set_max_steps(&mut self, n: i64) -> Result<()> {
        self.max_steps = positive_steps(n)?;
        self.inner.dirk.set_max_steps(n)
    }

    /// An implicit coupling's linear solver, for a system of `shape`.
    pub fn set_linear_solver(&mut self, kind: LinearSolverKind, prec: PreconditionerKind, shape: &Shape) -> Result<()> {
        if self.kind != SlowKind::Implicit {
            return Err(Error::Invalid("an explicit coupling solves no slow nonlinear system".into()));
        }
        let m = self.mem.0;
        // SAFETY: mem, the solver and the matrix are live (kept in self).
        let (mat, lsol) = linsol::attach(&self.inner.dirk.ctx, &self.y, self.n, self.ls.is_some(), &mut self.data.pattern, (kind, prec), shape, |ls, a| {
            check(Package::MriLs, unsafe { ffi::MRIStepSetLinearSolver(m, ls, a) }, "MRIStepSetLinearSolver").map(drop)
        })?;
        self.ls = Some(lsol);
        self.mat = mat;
        self.linear = Some(kind);
        Ok(())
    }

    /// The slow part's Jacobian `df_S/dy` (implicit couplings).
    pub fn set_jacobian(&mut self, jac: impl FnMut(f64, &[f64], &[f64], &mut JacMatrix) -> CallbackResult + 'static) -> Result<()> {
        linsol::takes_jacobian(self.linear)?;
        self.data.jac = Some(Box::new(jac));
        // SAFETY: mem is live with a matrix-based linear solver.
        check(Package::MriLs, unsafe { ffi::MRIStepSetJacFn(self.mem.0, Some(cv_jac)) }, "MRIStepSetJacFn").map(drop)
    }

    /// Restarts from `(t0, y0)`; resets the counters.
    pub fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<()> {
        if y0.len() != self.n {
            return Err(Error::Invalid(format!("y0 has {} components, the system {}", y0.len(), self.n)));
        }
        self.y.as_mut_slice().copy_from_slice(y0);
        let (fse, fsi) = match self.kind {
            SlowKind::Explicit => (Some(cv_rhs as ArkFn), None),
            _ => (None, Some(cv_rhs as ArkFn)),
        };
        // SAFETY: mem and y are live.
        check(Package::Mri, unsafe { ffi::MRIStepReInit(self.mem.0, fse, fsi, t0, self.y.raw) }, "MRIStepReInit")?;
        self.inner.dirk.reset(t0, y0)?;
        self.t = t0;
        Ok(())
    }

    /// Integrates to `tout` with slow steps of [`Mri::slow_step`], fixed
    /// within each step, the last one landing on `tout` ([`land`]).
    pub fn solve(&mut self, tout: f64) -> Result<f64> {
        if self.kind == SlowKind::Implicit && self.ls.is_none() {
            return Err(Error::Invalid("an implicit coupling's Newton iteration needs a linear solver".into()));
        }
        if !(tout > self.t) {
            return Ok(self.t);
        }
        self.data.message = None;
        let _scope = self.inner.dirk.ctx.enter();
        self.first_output.get_or_insert(tout);
        let (m, y) = (self.mem.0, self.y.raw);
        let rule = self.slow_rule();
        // SAFETY (the calls): mem and y are live; callbacks are guarded.
        let (t, rc) = land(
            &mut self.t,
            tout,
            (self.max_steps, &mut self.data.message),
            &rule,
            |_, _| {},
            |t| unsafe {
                let rc = ffi::MRIStepSetFixedStep(m, rule(*t).min(tout - *t));
                if rc < 0 {
                    return rc;
                }
                ffi::MRIStepEvolve(m, tout, y, t, ffi::ARK_ONE_STEP as c_int)
            },
        );
        if let Some(message) = self.inner.message.take() {
            self.data.message.get_or_insert(message);
        }
        if let Some(p) = self.inner.dirk.data.panic.take() {
            self.data.panic.get_or_insert(p);
        }
        finish(&mut self.data, Package::Mri, "MRIStepEvolve", rc, t)
    }

    /// A fixed slow step has no local error estimate.
    pub fn weighted_local_errors(&self) -> Result<Vec<f64>> {
        Err(Error::Invalid("MRIStep at a fixed slow step estimates no local error".into()))
    }

    pub fn y(&self) -> &[f64] {
        self.y.as_slice()
    }
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The slow counters, with the inner integrator's added (its steps as
    /// `fast_steps`; right-hand sides, Jacobians, setups and iterations
    /// summed).
    pub fn stats(&self) -> Stats {
        let m = self.mem.0;
        let mut s = Stats::default();
        // SAFETY: mem is live; the getters only read.
        unsafe {
            read_counters!(m, s;
                MRIStepGetNumSteps => steps,
                MRIStepGetNumLinSolvSetups => lin_setups,
                MRIStepGetNumNonlinSolvIters => nonlin_iters,
                MRIStepGetNumNonlinSolvConvFails => nonlin_conv_fails);
            if self.ls.is_some() {
                read_counters!(m, s;
                    MRIStepGetNumJacEvals => jac_evals,
                    MRIStepGetNumLinRhsEvals => rhs_evals_jac,
                    MRIStepGetNumLinIters => lin_iters,
                    MRIStepGetNumLinConvFails => lin_conv_fails);
            }
            let (mut fe, mut fi): (c_long, c_long) = (0, 0);
            if ffi::MRIStepGetNumRhsEvals(m, &mut fe, &mut fi) >= 0 {
                s.rhs_evals = (fe + fi) as i64;
            }
            let mut h = 0.0;
            if ffi::MRIStepGetLastStep(m, &mut h) >= 0 {
                s.last_step = h;
            }
            if ffi::MRIStepGetCurrentTime(m, &mut h) >= 0 {
                s.current_time = h;
            }
        }
        let mut fast = self.inner.dirk.stats();
        (fast.fast_steps, fast.steps) = (fast.steps, 0);
        s.add_counts(&fast);
        s.last_order = self.order;
        s
    }
}

/// The safety factor of the slow Newton iteration's convergence test
/// (ARKODE's default 0.1): at a fixed slow step no error test catches the
/// iteration's error, which then adds up over the stages of a run; with
/// 0.1 it dominated (fig3-rd2, N = 50, rtol 1e-7: 3.3e-6 in phi against
/// 2.2e-7 with 0.01; docs/numerics.md).
const SLOW_NONLIN_COEF: f64 = 0.01;
