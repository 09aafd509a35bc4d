//! CVODE: `y' = f(t, y)` by BDF or Adams, Newton or fixed-point iteration,
//! with a dense, band, KLU or SPGMR linear solver; as CVODES, with forward
//! sensitivities (staggered corrector, [`Cvode::set_sensitivities`]).

use std::os::raw::{c_int, c_long, c_void};

use crate::callback::{error_handler, guarded, CallbackData, CallbackResult};
use crate::context::Context;
use crate::error::{check, flag_name, non_null, setters, Error, Package, Result};
use crate::ffi;
use crate::linsol::{self, LinSol, NonlinSol};
use crate::matrix::{JacMatrix, Matrix};
use crate::nvector::{slice, slice_mut, NVector};
use crate::options::{Shape, Tolerance};
use crate::solver_options::{Integrator, Kernels, LinearSolverKind, NonlinearKind, PreconditionerKind};
use crate::sens::VectorArray;
use crate::stats::{read_counters, read_step_info, Stats};

/// Right-hand side `f(t, y) -> ydot`.
pub type RhsFn = dyn FnMut(f64, &[f64], &mut [f64]) -> CallbackResult;
/// Jacobian `J = df/dy` at `(t, y)`, with `fy = f(t, y)` given.
pub type JacFn = dyn FnMut(f64, &[f64], &[f64], &mut JacMatrix) -> CallbackResult;

pub(crate) type CvData = CallbackData<RhsFn, JacFn>;

mod sens;

struct CvMem(*mut c_void);
impl Drop for CvMem {
    fn drop(&mut self) {
        // SAFETY: made by CVodeCreate; CVodeFree nulls the pointer.
        unsafe { ffi::CVodeFree(&mut self.0) }
    }
}

/// A CVODE integrator that owns its context and every SUNDIALS object.
///
/// Fields drop in declaration order, which is the order of SUNDIALS'
/// examples (cvAdvDiff_bnd.c): the integrator memory first (it refers to
/// everything else), then the linear and nonlinear solvers, the matrix, the
/// vectors, the callback data, and the context last.
pub struct Cvode {
    mem: CvMem,
    ls: Option<LinSol>,
    nls: Option<NonlinSol>,
    /// The staggered sensitivities' Newton solver, where it is the
    /// optimised one (`gs_fast_newton_sens`; else CVODES' own).
    sens_nls: Option<NonlinSol>,
    mat: Option<Matrix>,
    /// The saved Jacobian of the band path through `cv_linsys`.
    saved_jac: Option<Matrix>,
    y: NVector,
    /// The sensitivities at the time last returned (CVodeGetSens's
    /// target), when they are integrated.
    sens: Option<VectorArray>,
    data: Box<CvData>,
    n: usize,
    t: f64,
    method: Integrator,
    nonlinear: NonlinearKind,
    /// The linear solver attached, and its preconditioner.
    linear: Option<(LinearSolverKind, PreconditionerKind)>,
    /// A band linear solver's half-bandwidths.
    band: Option<(usize, usize)>,
    /// Whether `nls` is the optimised Newton solver (`gs_fast_newton`).
    fast_newton: bool,
    ctx: Context,
}

pub(crate) unsafe extern "C" fn cv_rhs(t: f64, y: ffi::N_Vector, ydot: ffi::N_Vector, ud: *mut c_void) -> c_int {
    // SAFETY: ud is the CvData box set by Cvode::new; y and ydot are serial
    // vectors of length n owned by CVODE for the duration of the call.
    let d = &mut *(ud as *mut CvData);
    let n = d.n;
    let rhs = &mut d.f;
    guarded(&mut d.panic, t, || rhs(t, slice(y, n), slice_mut(ydot, n)))
}

pub(crate) unsafe extern "C" fn cv_jac(
    t: f64,
    y: ffi::N_Vector,
    fy: ffi::N_Vector,
    jm: ffi::SUNMatrix,
    ud: *mut c_void,
    _t1: ffi::N_Vector,
    _t2: ffi::N_Vector,
    _t3: ffi::N_Vector,
) -> c_int {
    // SAFETY: as cv_rhs; jm is the matrix attached with the linear solver.
    call_jacobian(&mut *(ud as *mut CvData), t, y, fy, jm)
}

pub(crate) unsafe extern "C" fn cv_jt_setup(t: f64, y: ffi::N_Vector, fy: ffi::N_Vector, ud: *mut c_void) -> c_int {
    // SAFETY: as cv_rhs.
    let d = &mut *(ud as *mut CvData);
    let n = d.n;
    let Some(setup) = d.jt_setup.as_mut() else { return 0 };
    guarded(&mut d.panic, t, || setup(t, slice(y, n), slice(fy, n)))
}

pub(crate) unsafe extern "C" fn cv_jt_times(
    v: ffi::N_Vector,
    jv: ffi::N_Vector,
    t: f64,
    y: ffi::N_Vector,
    fy: ffi::N_Vector,
    ud: *mut c_void,
    _tmp: ffi::N_Vector,
) -> c_int {
    // SAFETY: as cv_rhs; v and jv are serial vectors of length n.
    let d = &mut *(ud as *mut CvData);
    let n = d.n;
    let Some(times) = d.jt_times.as_mut() else { return -1 };
    guarded(&mut d.panic, t, || times(t, slice(y, n), slice(fy, n), slice(v, n), slice_mut(jv, n)))
}

/// Runs the Jacobian closure into `m` under the guard (0, 1 or -1).
///
/// # Safety
/// `y` and `fy` are serial vectors of length `d.n`, `m` a live matrix of
/// the linear solver's kind (or the saved band matrix), all for the call.
unsafe fn call_jacobian(d: &mut CvData, t: f64, y: ffi::N_Vector, fy: ffi::N_Vector, m: ffi::SUNMatrix) -> c_int {
    let n = d.n;
    let Some(jac) = d.jac.as_mut() else { return -1 };
    let pattern = d.pattern.as_ref();
    guarded(&mut d.panic, t, || {
        let mut view = JacMatrix::of(m, pattern);
        jac(t, slice(y, n), slice(fy, n), &mut view)
    })
}

/// CVODE's error weights `w_i = 1 / (rtol |y_i| + atol_i)` (CVEwtFn) in one
/// pass, with the tolerances of [`Cvode::set_tolerances`]. CVODE's own rule
/// for scalar or vector tolerances makes four or five passes over the
/// vectors (`|y|`, `rtol |y| + atol`, their minimum, the reciprocals); this
/// computes the same values, bit for bit (`1.0 atol` is `atol`), and fails
/// (-1) where a denominator is not positive, as CVODE's does.
unsafe extern "C" fn cv_ewt(y: ffi::N_Vector, w: ffi::N_Vector, ud: *mut c_void) -> c_int {
    // SAFETY: ud is the CvData box set by Cvode::new; y and w are serial
    // vectors of length n owned by CVODE for the duration of the call.
    let d = &*(ud as *const CvData);
    let (y, w) = (slice(y, d.n), slice_mut(w, d.n));
    let rtol = d.ewt_rtol;
    let weights = |w: &mut [f64], y: &[f64], a: &[f64]| {
        let mut ok = true;
        for ((wi, &yi), &ai) in w.iter_mut().zip(y).zip(a) {
            let t = rtol * yi.abs() + ai;
            ok &= t > 0.0;
            *wi = 1.0 / t;
        }
        ok
    };
    let mut ok = d.ewt_atol.len() == d.n;
    let split = if ok { crate::par::split(d.n) } else { None };
    if let Some(h) = split {
        // In the kernels' two halves, on two threads.
        let (w0, w1) = w.split_at_mut(h);
        let (a0, a1) = d.ewt_atol.split_at(h);
        let (mut ok0, mut ok1) = (false, false);
        crate::par::join(|| ok0 = weights(w0, &y[..h], a0), || ok1 = weights(w1, &y[h..], a1));
        ok = ok0 && ok1;
    } else if ok {
        ok = weights(w, y, &d.ewt_atol);
    }
    if ok {
        0
    } else {
        -1
    }
}

/// CVODE's linear system `A = I - gamma J` (CVLsLinSysFn) for a band
/// matrix: when CVODE asks for a fresh Jacobian (`jok` false) the callback
/// writes it into the saved matrix; then `A` is formed from the saved one in
/// one pass (`gs_band_linsys`). CVODE's own path zeroes `A`, writes the
/// Jacobian into it, copies it to its saved matrix and scales `A` in place:
/// the same values with two passes over `A` fewer.
unsafe extern "C" fn cv_linsys(
    t: f64,
    y: ffi::N_Vector,
    fy: ffi::N_Vector,
    a: ffi::SUNMatrix,
    jok: c_int,
    jcur: *mut c_int,
    gamma: f64,
    ud: *mut c_void,
    _t1: ffi::N_Vector,
    _t2: ffi::N_Vector,
    _t3: ffi::N_Vector,
) -> c_int {
    // SAFETY: as cv_rhs; a is the matrix attached with the linear solver and
    // saved_jac the band matrix that set_jacobian made with a's widths.
    let d = &mut *(ud as *mut CvData);
    let saved = d.saved_jac;
    if saved.is_null() {
        return -1;
    }
    if jok == 0 {
        if !d.jac_fills_band && ffi::SUNMatZero(saved) != 0 {
            return -1;
        }
        let r = call_jacobian(d, t, y, fy, saved);
        if r != 0 {
            return r;
        }
        *jcur = 1;
    } else {
        *jcur = 0;
    }
    if crate::fast::band_linsys(a, saved, gamma) != 0 {
        return -1;
    }
    0
}

impl Cvode {
    /// Creates CVODE for `y' = rhs(t, y)`, `y(t0) = y0`, with Newton
    /// iteration and tolerances rtol 1e-6, atol 1e-10 until changed, and
    /// the optimised kernels (unless the environment says otherwise,
    /// [`Kernels::effective`]).
    pub fn new(
        method: Integrator,
        t0: f64,
        y0: &[f64],
        rhs: impl FnMut(f64, &[f64], &mut [f64]) -> CallbackResult + 'static,
    ) -> Result<Self> {
        Self::with_kernels(Kernels::Optimised, method, t0, y0, rhs)
    }

    /// [`Cvode::new`] with the given kernels (`kernels.effective()`): every
    /// vector, matrix and solver this integrator makes gets them. `method`
    /// is [`Integrator::Bdf`] or [`Integrator::Adams`].
    pub fn with_kernels(
        kernels: Kernels,
        method: Integrator,
        t0: f64,
        y0: &[f64],
        rhs: impl FnMut(f64, &[f64], &mut [f64]) -> CallbackResult + 'static,
    ) -> Result<Self> {
        let lmm = match method {
            Integrator::Bdf => ffi::CV_BDF,
            Integrator::Adams => ffi::CV_ADAMS,
            other => return Err(Error::Invalid(format!("CVODE integrates by BDF or Adams, not {other:?}"))),
        };
        let ctx = Context::new(kernels.effective())?;
        let y = NVector::from_slice(&ctx, y0)?;
        // SAFETY: ctx is live.
        let mem = CvMem(non_null(unsafe { ffi::CVodeCreate(lmm as _, ctx.raw) }, "CVodeCreate")?);
        let mut data = CvData::new(y0.len(), Box::new(rhs));
        let dp = &mut *data as *mut CvData as *mut c_void;
        let mp = &mut data.message as *mut Option<String> as *mut c_void;
        // SAFETY: mem and y are live; dp and mp point into the box, which
        // lives as long as mem (it is dropped after it).
        unsafe {
            check(Package::Cvode, ffi::CVodeInit(mem.0, Some(cv_rhs), t0, y.raw), "CVodeInit")?;
            check(Package::Cvode, ffi::CVodeSetUserData(mem.0, dp), "CVodeSetUserData")?;
            check(Package::Cvode, ffi::CVodeSetErrHandlerFn(mem.0, Some(error_handler), mp), "CVodeSetErrHandlerFn")?;
            check(Package::Cvode, ffi::CVodeSStolerances(mem.0, 1e-6, 1e-10), "CVodeSStolerances")?;
        }
        Ok(Cvode {
            mem,
            ls: None,
            nls: None,
            sens_nls: None,
            mat: None,
            saved_jac: None,
            y,
            sens: None,
            data,
            n: y0.len(),
            t: t0,
            method,
            nonlinear: NonlinearKind::Newton,
            linear: None,
            band: None,
            fast_newton: false,
            ctx,
        })
    }

    /// Number of unknowns.
    pub fn len(&self) -> usize {
        self.n
    }
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// The method this integrator was created with.
    pub fn method(&self) -> Integrator {
        self.method
    }
    /// Lets the kernels (and callbacks that use [`crate::par::join`]) split
    /// loops over large systems in two halves on two threads (`threads >=
    /// 2`), or keeps them on the calling thread (1, the default). The
    /// results are the same either way.
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        self.ctx.set_threads(threads)
    }

    /// How many threads the kernels may use (1 or 2).
    pub fn threads(&self) -> usize {
        self.ctx.threads()
    }

    /// The kernels its vectors, matrices and solvers run, as read from its
    /// state vector's ops table (the context installs them into every
    /// object it makes).
    pub fn kernels(&self) -> Kernels {
        self.y.kernels()
    }

    /// Relative tolerance and scalar or per-component absolute tolerance.
    /// With the optimised kernels ([`Cvode::kernels`]) CVODE gets
    /// them as an error-weight function (`cv_ewt`: the same weights in one
    /// pass), otherwise as CVodeSStolerances / CVodeSVtolerances.
    pub fn set_tolerances(&mut self, rtol: f64, atol: &Tolerance) -> Result<()> {
        if !(rtol > 0.0) {
            return Err(Error::Invalid(format!("rtol must be > 0, got {rtol}")));
        }
        if self.ctx.optimised() {
            let atol = match atol {
                Tolerance::Scalar(a) => vec![*a; self.n],
                Tolerance::Vector(v) if v.len() == self.n => v.clone(),
                Tolerance::Vector(v) => return Err(Error::Invalid(format!("atol has {} components, the system {}", v.len(), self.n))),
            };
            if let Some(a) = atol.iter().find(|a| !(**a >= 0.0 && a.is_finite())) {
                return Err(Error::Invalid(format!("atol must be finite and >= 0, got {a}")));
            }
            if !rtol.is_finite() {
                return Err(Error::Invalid(format!("rtol must be finite, got {rtol}")));
            }
            (self.data.ewt_rtol, self.data.ewt_atol) = (rtol, atol);
            // SAFETY: mem is live; cv_ewt reads the CvData box (CVODE's
            // user data), which lives as long as mem.
            check(Package::Cvode, unsafe { ffi::CVodeWFtolerances(self.mem.0, Some(cv_ewt)) }, "CVodeWFtolerances")?;
            return Ok(());
        }
        match atol {
            Tolerance::Scalar(a) => {
                // SAFETY: mem is live.
                check(Package::Cvode, unsafe { ffi::CVodeSStolerances(self.mem.0, rtol, *a) }, "CVodeSStolerances")?;
            }
            Tolerance::Vector(v) => {
                if v.len() != self.n {
                    return Err(Error::Invalid(format!("atol has {} components, the system {}", v.len(), self.n)));
                }
                // CVODE copies the vector, so a temporary will do.
                let nv = NVector::from_slice(&self.ctx, v)?;
                // SAFETY: mem and nv are live.
                check(Package::Cvode, unsafe { ffi::CVodeSVtolerances(self.mem.0, rtol, nv.raw) }, "CVodeSVtolerances")?;
            }
        }
        Ok(())
    }

    /// Chooses Newton (the default) or fixed-point iteration (without
    /// Anderson acceleration).
    pub fn set_nonlinear(&mut self, nl: NonlinearKind) -> Result<()> {
        match nl {
            NonlinearKind::Newton => {
                if self.nls.is_some() && !self.fast_newton {
                    return Err(Error::Invalid("the nonlinear solver can be chosen once".into()));
                }
            }
            NonlinearKind::FixedPoint => {
                if self.nls.is_some() && !self.fast_newton {
                    return Err(Error::Invalid("the nonlinear solver can be chosen once".into()));
                }
                // SAFETY: y and ctx are live.
                let raw = unsafe { ffi::SUNNonlinSol_FixedPoint(self.y.raw, 0, self.ctx.raw) };
                let nls = NonlinSol(non_null(raw, "SUNNonlinSol_FixedPoint")?);
                // SAFETY: mem and nls are live; nls outlives mem's use of it.
                check(Package::Cvode, unsafe { ffi::CVodeSetNonlinearSolver(self.mem.0, nls.0) }, "CVodeSetNonlinearSolver")?;
                self.nls = Some(nls);
                self.fast_newton = false;
            }
        }
        self.nonlinear = nl;
        Ok(())
    }

    /// Attaches the linear solver of the Newton iteration (once), made for
    /// a system of `shape` (GMRES with the preconditioner `prec`, CVODE's
    /// band preconditioner of `shape`'s widths or none). Dense and band use
    /// SUNDIALS' difference-quotient Jacobian until [`Cvode::set_jacobian`]
    /// gives one; KLU requires it.
    pub fn set_linear_solver(&mut self, kind: LinearSolverKind, prec: PreconditionerKind, shape: &Shape) -> Result<()> {
        let m = self.mem.0;
        // SAFETY: mem, the solver and the matrix are live (kept in self).
        let (mat, lsol) = linsol::attach(&self.ctx, &self.y, self.n, self.ls.is_some(), &mut self.data.pattern, (kind, prec), shape, |ls, a| {
            check(Package::CvodeLs, unsafe { ffi::CVodeSetLinearSolver(m, ls, a) }, "CVodeSetLinearSolver").map(drop)
        })?;
        if (kind, prec) == (LinearSolverKind::Gmres, PreconditionerKind::Band) {
            // SAFETY: mem is live with an iterative solver attached.
            check(
                Package::CvodeLs,
                unsafe { ffi::CVBandPrecInit(self.mem.0, self.n as _, shape.upper as _, shape.lower as _) },
                "CVBandPrecInit",
            )?;
        }
        self.ls = Some(lsol);
        self.mat = mat;
        self.linear = Some((kind, prec));
        self.band = (kind == LinearSolverKind::Band).then_some((shape.upper, shape.lower));
        if let (Integrator::Bdf, NonlinearKind::Newton, None, LinearSolverKind::Band, true) =
            (self.method, self.nonlinear, &self.nls, kind, self.ctx.optimised())
        {
            if let Some(nls) = self.attach_fast_newton(None)? {
                self.nls = Some(nls);
                self.fast_newton = true;
            }
        }
        Ok(())
    }

    /// The optimised Newton solver from y, the band solver and its matrix,
    /// for the state (`None`) or for the staggered sensitivities of `count`
    /// parameters (`Some(count)`), attached to CVODE(S); `None` where the
    /// linear solver is not the optimised band solver (or there is none).
    fn attach_fast_newton(&self, sensitivities: Option<usize>) -> Result<Option<NonlinSol>> {
        let (Some(l), Some(m)) = (&self.ls, &self.mat) else { return Ok(None) };
        // SAFETY: y, the solver and its matrix are live; the optimised
        // Newton keeps pointers to the latter two, which self keeps as long
        // as mem (and drops after it).
        let raw = unsafe {
            match sensitivities {
                None => crate::fast::newton(self.y.raw, l.0, m.raw),
                Some(count) => crate::fast::newton_sens(count, self.y.raw, l.0, m.raw),
            }
        };
        if raw.is_null() {
            return Ok(None);
        }
        let nls = NonlinSol(raw);
        // SAFETY: mem and nls are live; nls outlives mem's use of it (the
        // caller keeps it in self, which drops it after mem). CVODES frees
        // its own staggered solver when given this one.
        let (flag, name) = unsafe {
            match sensitivities {
                None => (ffi::CVodeSetNonlinearSolver(self.mem.0, nls.0), "CVodeSetNonlinearSolver"),
                Some(_) => (ffi::CVodeSetNonlinearSolverSensStg(self.mem.0, nls.0), "CVodeSetNonlinearSolverSensStg"),
            }
        };
        check(Package::Cvode, flag, name)?;
        Ok(Some(nls))
    }

    /// Whether BDF's Newton iteration is the optimised one (`gs_fast_newton`: with
    /// a band solver and the optimised kernels, installed by
    /// [`Cvode::set_linear_solver`]; the iterates of SUNDIALS' own Newton,
    /// with fewer passes over the vectors per iteration).
    pub fn fast_newton(&self) -> bool {
        self.fast_newton
    }

    /// Puts SUNDIALS' own Newton solver (SUNNonlinSol_Newton) back in place
    /// of the optimised one (for comparisons: the two take the same steps). Call
    /// it before [`Cvode::set_max_nonlin_iters`]: CVODE gives a new
    /// nonlinear solver its default of 3.
    pub fn use_sundials_newton(&mut self) -> Result<()> {
        if !self.fast_newton {
            return Ok(());
        }
        // SAFETY: y and ctx are live.
        let raw = unsafe { ffi::SUNNonlinSol_Newton(self.y.raw, self.ctx.raw) };
        let nls = NonlinSol(non_null(raw, "SUNNonlinSol_Newton")?);
        // SAFETY: mem and nls are live; the optimised solver is dropped only
        // after CVODE has let go of it.
        check(Package::Cvode, unsafe { ffi::CVodeSetNonlinearSolver(self.mem.0, nls.0) }, "CVodeSetNonlinearSolver")?;
        self.nls = Some(nls);
        self.fast_newton = false;
        self.use_sundials_sens_newton()
    }

    /// Gives the Jacobian `df/dy` for the matrix of the linear solver (dense,
    /// band or KLU; the closure sees a [`JacMatrix`] of that kind).
    pub fn set_jacobian(
        &mut self,
        jac: impl FnMut(f64, &[f64], &[f64], &mut JacMatrix) -> CallbackResult + 'static,
    ) -> Result<()> {
        linsol::takes_jacobian(self.linear.map(|(k, _)| k))?;
        self.data.jac = Some(Box::new(jac));
        if let (Some((upper, lower)), true) = (self.band, self.ctx.optimised()) {
            // The band path through cv_linsys, with a saved Jacobian of our own.
            let saved = Matrix::band_without_fill(&self.ctx, self.n, upper, lower)?;
            self.data.saved_jac = saved.raw;
            self.saved_jac = Some(saved);
            // SAFETY: mem is live with a band linear solver; the saved
            // matrix lives in self as long as mem.
            check(Package::CvodeLs, unsafe { ffi::CVodeSetLinSysFn(self.mem.0, Some(cv_linsys)) }, "CVodeSetLinSysFn")?;
            return Ok(());
        }
        // SAFETY: mem is live with a matrix-based linear solver.
        check(Package::CvodeLs, unsafe { ffi::CVodeSetJacFn(self.mem.0, Some(cv_jac)) }, "CVodeSetJacFn")?;
        Ok(())
    }

    /// Gives an iterative linear solver (GMRES) the Jacobian-times-vector
    /// product `jv = J v` at `(t, y)` (with `fy = f(t, y)`) instead of
    /// SUNDIALS' difference quotients of the right-hand side; `setup` is
    /// called when CVODE wants fresh Jacobian data (a linear-solver setup),
    /// so `times` may use data it prepared.
    pub fn set_jac_times(
        &mut self,
        setup: impl FnMut(f64, &[f64], &[f64]) -> CallbackResult + 'static,
        times: impl FnMut(f64, &[f64], &[f64], &[f64], &mut [f64]) -> CallbackResult + 'static,
    ) -> Result<()> {
        match self.linear {
            Some((LinearSolverKind::Gmres, _)) => {}
            Some((l, _)) => {
                return Err(Error::Invalid(format!("a Jacobian-times-vector function is for GMRES; linear solver {} has a matrix", linsol::name(l))))
            }
            None => return Err(Error::Invalid("attach a linear solver before the Jacobian-times-vector function".into())),
        }
        self.data.jt_setup = Some(Box::new(setup));
        self.data.jt_times = Some(Box::new(times));
        // SAFETY: mem is live with an iterative linear solver; the closures
        // live in the callback box, which outlives mem's use of them.
        check(Package::CvodeLs, unsafe { ffi::CVodeSetJacTimes(self.mem.0, Some(cv_jt_setup), Some(cv_jt_times)) }, "CVodeSetJacTimes")?;
        Ok(())
    }

    /// Declares that the Jacobian callback assigns every entry of a band
    /// [`JacMatrix`] (rows `j - upper ..= j + lower` of every column `j`)
    /// before it adds anything, so that the band path (a band linear
    /// solver with the optimised kernels: the saved Jacobian of `cv_linsys`,
    /// which has no fill-in rows) need not zero the matrix first: it then
    /// arrives holding the previous Jacobian. Other paths are unaffected
    /// (their matrices arrive zeroed).
    pub fn set_jacobian_fills_band(&mut self, fills: bool) {
        self.data.jac_fills_band = fills;
    }

    setters! { Package::Cvode;
        /// Maximum number of internal steps per call of `solve` (CVODE's default is 500).
        set_max_steps(n: i64) => CVodeSetMaxNumSteps as c_long;
        /// Maximum order (BDF: up to 5, Adams: up to 12).
        set_max_order(q: i32) => CVodeSetMaxOrd;
        /// Maximum nonlinear iterations per step (default 3).
        set_max_nonlin_iters(n: i32) => CVodeSetMaxNonlinIters;
        /// Maximum nonlinear convergence failures per step (default 10).
        set_max_conv_fails(n: i32) => CVodeSetMaxConvFails;
        /// Steps between linear-solver setups (default 20; 1 = a fresh
        /// iteration matrix every step).
        set_lsetup_frequency(n: i64) => CVodeSetLSetupFrequency as c_long;
        /// Safety factor of the nonlinear convergence test (default 0.1).
        set_nonlin_conv_coef(c: f64) => CVodeSetNonlinConvCoef;
        /// First step size (default: CVODE's estimate).
        set_init_step(h: f64) => CVodeSetInitStep;
        set_min_step(h: f64) => CVodeSetMinStep;
        set_max_step(h: f64) => CVodeSetMaxStep;
        /// A time CVODE must not step past. One-shot in SUNDIALS 6.4: it is
        /// cleared once reached, so set it again for the next interval.
        set_stop_time(t: f64) => CVodeSetStopTime;
        /// Relative change of gamma (h times the method's leading
        /// coefficient) that forces a linear-solver setup (default 0.3).
        set_delta_gamma_max_lsetup(d: f64) => CVodeSetDeltaGammaMaxLSetup;
    }
    setters! { Package::CvodeLs;
        /// Maximum steps between Jacobian evaluations (default 51; needs a
        /// linear solver attached).
        set_jac_eval_frequency(n: i64) => CVodeSetJacEvalFrequency as c_long;
        /// Krylov solvers: the linear tolerance as a fraction of the
        /// nonlinear one (default 0.05; needs a linear solver attached).
        set_eps_lin(e: f64) => CVodeSetEpsLin;
    }

    /// Restarts from `(t0, y0)` with the same options; resets the counters.
    /// The sensitivities, when integrated, restart from those at the time
    /// last returned (a restart from the state reached keeps them).
    pub fn reinit(&mut self, t0: f64, y0: &[f64]) -> Result<()> {
        if y0.len() != self.n {
            return Err(Error::Invalid(format!("y0 has {} components, the system {}", y0.len(), self.n)));
        }
        let sens = self.sensitivities()?;
        self.y.as_mut_slice().copy_from_slice(y0);
        // SAFETY: mem and y are live.
        check(Package::Cvode, unsafe { ffi::CVodeReInit(self.mem.0, t0, self.y.raw) }, "CVodeReInit")?;
        if let Some(s) = sens {
            let start = VectorArray::new(&self.y, self.n, &s)?;
            // SAFETY: mem and start are live; CVODES copies the vectors.
            check(Package::Cvode, unsafe { ffi::CVodeSensReInit(self.mem.0, ffi::CV_STAGGERED as c_int, start.raw) }, "CVodeSensReInit")?;
        }
        self.t = t0;
        Ok(())
    }

    fn advance(&mut self, tout: f64, mode: c_int) -> Result<f64> {
        if self.nonlinear == NonlinearKind::Newton && self.ls.is_none() {
            return Err(Error::Invalid("Newton iteration needs a linear solver (set_linear_solver)".into()));
        }
        if matches!(self.linear, Some((LinearSolverKind::Klu, _))) && self.data.jac.is_none() {
            return Err(Error::Invalid("KLU needs a user Jacobian (set_jacobian): SUNDIALS has no difference-quotient sparse Jacobian".into()));
        }
        let mut t = self.t;
        self.data.message = None;
        let _scope = self.ctx.enter();
        // SAFETY: mem and y are live; callbacks are guarded.
        let rc = unsafe { ffi::CVode(self.mem.0, tout, self.y.raw, &mut t, mode) };
        self.t = t;
        if let Some((tp, message)) = self.data.panic.take() {
            return Err(Error::CallbackPanic { func: "CVode", t: tp, message });
        }
        if rc < 0 {
            return Err(Error::Sundials {
                func: "CVode",
                flag: rc,
                name: flag_name(Package::Cvode, rc),
                t: Some(t),
                message: self.data.message.take(),
            });
        }
        Ok(t)
    }

    /// Integrates to `tout` (CV_NORMAL: interpolated output at `tout`, or the
    /// stop time if that comes first). Returns the time reached.
    pub fn solve(&mut self, tout: f64) -> Result<f64> {
        self.advance(tout, ffi::CV_NORMAL as c_int)
    }

    /// Takes one internal step towards `tout` (CV_ONE_STEP).
    pub fn step(&mut self, tout: f64) -> Result<f64> {
        self.advance(tout, ffi::CV_ONE_STEP as c_int)
    }

    /// The weighted local error estimate of the last step, per component
    /// (`CVodeGetEstLocalErrors` times `CVodeGetErrWeights`): which unknowns
    /// limit the step.
    pub fn weighted_local_errors(&self) -> Result<Vec<f64>> {
        let mut e = NVector::from_slice(&self.ctx, &vec![0.0; self.n])?;
        let mut w = NVector::from_slice(&self.ctx, &vec![0.0; self.n])?;
        // SAFETY: mem, e and w are live vectors of length n.
        unsafe {
            check(Package::Cvode, ffi::CVodeGetEstLocalErrors(self.mem.0, e.raw), "CVodeGetEstLocalErrors")?;
            check(Package::Cvode, ffi::CVodeGetErrWeights(self.mem.0, w.raw), "CVodeGetErrWeights")?;
        }
        let w = w.as_mut_slice().to_vec();
        Ok(e.as_mut_slice().iter().zip(w).map(|(a, b)| a * b).collect())
    }

    /// The solution at the time last returned.
    pub fn y(&self) -> &[f64] {
        self.y.as_slice()
    }
    /// The time last returned.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// All of CVODE's counters.
    pub fn stats(&self) -> Stats {
        let m = self.mem.0;
        let mut s = Stats::default();
        // SAFETY: mem is live; the getters only read.
        unsafe {
            read_counters!(m, s;
                CVodeGetNumSteps => steps,
                CVodeGetNumRhsEvals => rhs_evals,
                CVodeGetNumLinSolvSetups => lin_setups,
                CVodeGetNumErrTestFails => err_test_fails,
                CVodeGetNumNonlinSolvIters => nonlin_iters,
                CVodeGetNumNonlinSolvConvFails => nonlin_conv_fails);
            if self.ls.is_some() {
                read_counters!(m, s;
                    CVodeGetNumJacEvals => jac_evals,
                    CVodeGetNumLinRhsEvals => rhs_evals_jac,
                    CVodeGetNumLinIters => lin_iters,
                    CVodeGetNumLinConvFails => lin_conv_fails,
                    CVodeGetNumPrecEvals => prec_evals,
                    CVodeGetNumPrecSolves => prec_solves);
            }
            if self.linear == Some((LinearSolverKind::Gmres, PreconditionerKind::Band)) {
                read_counters!(m, s; CVBandPrecGetNumRhsEvals => rhs_evals_precond);
            }
            read_step_info!(m, s; CVodeGetLastOrder, CVodeGetLastStep, CVodeGetCurrentTime);
            if self.sens.is_some() {
                read_counters!(m, s;
                    CVodeGetSensNumRhsEvals => sens_rhs_evals,
                    CVodeGetSensNumErrTestFails => sens_err_test_fails,
                    CVodeGetSensNumNonlinSolvIters => sens_nonlin_iters,
                    CVodeGetSensNumNonlinSolvConvFails => sens_nonlin_conv_fails,
                    CVodeGetSensNumLinSolvSetups => sens_lin_setups);
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `cv_ewt` gives CVODE's error weights for vector tolerances bit for
    /// bit: SUNDIALS' own serial operations in cvEwtSetSV's order (`|y|`,
    /// `rtol |y| + 1 atol`, the reciprocals), on values spanning many
    /// decades and both signs; and fails where `rtol |y_i| + atol_i` is 0.
    #[test]
    fn error_weights_equal_cvodes_rule() {
        let ctx = Context::new(Kernels::Optimised).unwrap();
        let n = 37;
        let y0: Vec<f64> = (0..n).map(|i| (if i % 3 == 0 { -1.0 } else { 1.0 }) * 10f64.powf(i as f64 * 0.41 - 9.0) * (1.0 + 0.1 * i as f64)).collect();
        let atol: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { 1e-8 } else { 3.7e-11 }).collect();
        let rtol = 3.16e-7;
        let mut data = CvData::new(n, Box::new(|_: f64, _: &[f64], _: &mut [f64]| Ok(())));
        (data.ewt_rtol, data.ewt_atol) = (rtol, atol.clone());
        let (y, mut w) = (NVector::from_slice(&ctx, &y0).unwrap(), NVector::from_slice(&ctx, &vec![0.0; n]).unwrap());
        let (a, mut t) = (NVector::from_slice(&ctx, &atol).unwrap(), NVector::from_slice(&ctx, &vec![0.0; n]).unwrap());
        let ud = &mut *data as *mut CvData as *mut c_void;
        // SAFETY: live serial vectors of length n; ud points at the CvData box.
        unsafe {
            assert_eq!(cv_ewt(y.raw, w.raw, ud), 0);
            ffi::N_VAbs_Serial(y.raw, t.raw);
            ffi::N_VLinearSum_Serial(rtol, t.raw, 1.0, a.raw, t.raw);
            ffi::N_VInv_Serial(t.raw, t.raw);
        }
        for (i, (x, z)) in w.as_mut_slice().iter().zip(t.as_mut_slice().iter()).enumerate() {
            assert_eq!(x.to_bits(), z.to_bits(), "component {i}: {x} against {z}");
        }
        data.ewt_atol[5] = 0.0;
        let z = NVector::from_slice(&ctx, &vec![0.0; n]).unwrap();
        // SAFETY: as above.
        assert_eq!(unsafe { cv_ewt(z.raw, w.raw, &mut *data as *mut CvData as *mut c_void) }, -1);
    }
}
