//! IDA: implicit DAEs `F(t, y, y') = 0`, with the differential/algebraic id
//! vector, consistent initial conditions by `IDACalcIC`, inequality
//! constraints, and a dense, band, KLU or (unpreconditioned) SPGMR solver;
//! as IDAS, with forward sensitivities (staggered corrector,
//! [`Ida::set_sensitivities`]).

use std::os::raw::{c_int, c_long, c_void};

use crate::callback::{error_handler, guarded, CallbackData, CallbackResult};
use crate::context::Context;
use crate::error::{check, flag_name, non_null, setters, Error, Package, Result};
use crate::ffi;
use crate::linsol::{self, LinSol};
use crate::matrix::{JacMatrix, Matrix};
use crate::nvector::{slice, slice_mut, NVector};
use crate::options::{Shape, Tolerance};
use crate::solver_options::{Kernels, LinearSolverKind, PreconditionerKind};
use crate::sens::{SensSettings, VectorArray};
use crate::stats::{read_counters, read_step_info, Stats};

/// Residual `F(t, y, y') -> r`.
pub type ResFn = dyn FnMut(f64, &[f64], &[f64], &mut [f64]) -> CallbackResult;
/// Jacobian `dF/dy + cj dF/dy'` at `(t, y, y')`, with `r = F` given:
/// arguments `(t, cj, y, yp, r, J)`.
pub type IdaJacFn = dyn FnMut(f64, f64, &[f64], &[f64], &[f64], &mut JacMatrix) -> CallbackResult;

type IdaData = CallbackData<ResFn, IdaJacFn>;

/// The sensitivities and their time derivatives, one vector per parameter each.
pub type SensAndDerivatives = (Vec<Vec<f64>>, Vec<Vec<f64>>);

struct IdaMem(*mut c_void);
impl Drop for IdaMem {
    fn drop(&mut self) {
        // SAFETY: made by IDACreate; IDAFree nulls the pointer.
        unsafe { ffi::IDAFree(&mut self.0) }
    }
}

/// An IDA integrator owning its context and every SUNDIALS object; fields
/// drop in declaration order (memory, solver, matrix, vectors, data, context).
pub struct Ida {
    mem: IdaMem,
    ls: Option<LinSol>,
    mat: Option<Matrix>,
    y: NVector,
    yp: NVector,
    /// The sensitivities and their derivatives at the time last returned
    /// (IDAGetSens's and IDAGetSensDky's targets), when integrated.
    sens: Option<(VectorArray, VectorArray)>,
    data: Box<IdaData>,
    n: usize,
    t: f64,
    linear: Option<LinearSolverKind>,
    ctx: Context,
}

unsafe extern "C" fn ida_res(t: f64, y: ffi::N_Vector, yp: ffi::N_Vector, r: ffi::N_Vector, ud: *mut c_void) -> c_int {
    // SAFETY: ud is the IdaData box; the vectors are IDA's, of length n.
    let d = &mut *(ud as *mut IdaData);
    let n = d.n;
    let res = &mut d.f;
    guarded(&mut d.panic, t, || res(t, slice(y, n), slice(yp, n), slice_mut(r, n)))
}

unsafe extern "C" fn ida_jac(
    t: f64,
    cj: f64,
    y: ffi::N_Vector,
    yp: ffi::N_Vector,
    r: ffi::N_Vector,
    jm: ffi::SUNMatrix,
    ud: *mut c_void,
    _t1: ffi::N_Vector,
    _t2: ffi::N_Vector,
    _t3: ffi::N_Vector,
) -> c_int {
    // SAFETY: as ida_res; jm is the attached matrix.
    let d = &mut *(ud as *mut IdaData);
    let n = d.n;
    let Some(jac) = d.jac.as_mut() else { return -1 };
    let pattern = d.pattern.as_ref();
    guarded(&mut d.panic, t, || {
        let mut view = JacMatrix::of(jm, pattern);
        jac(t, cj, slice(y, n), slice(yp, n), slice(r, n), &mut view)
    })
}

unsafe extern "C" fn ida_jt_setup(
    t: f64,
    y: ffi::N_Vector,
    yp: ffi::N_Vector,
    _r: ffi::N_Vector,
    cj: f64,
    ud: *mut c_void,
) -> c_int {
    // SAFETY: as ida_res.
    let d = &mut *(ud as *mut IdaData);
    let n = d.n;
    let Some(setup) = d.ida_jt_setup.as_mut() else {
        return 0;
    };
    guarded(&mut d.panic, t, || setup(t, cj, slice(y, n), slice(yp, n)))
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn ida_jt_times(
    t: f64,
    y: ffi::N_Vector,
    yp: ffi::N_Vector,
    _r: ffi::N_Vector,
    v: ffi::N_Vector,
    jv: ffi::N_Vector,
    cj: f64,
    ud: *mut c_void,
    _t1: ffi::N_Vector,
    _t2: ffi::N_Vector,
) -> c_int {
    // SAFETY: as ida_res; v and jv are serial vectors of length n.
    let d = &mut *(ud as *mut IdaData);
    let n = d.n;
    let Some(times) = d.ida_jt_times.as_mut() else {
        return -1;
    };
    guarded(&mut d.panic, t, || {
        times(
            t,
            cj,
            slice(y, n),
            slice(yp, n),
            slice(v, n),
            slice_mut(jv, n),
        )
    })
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn ida_sens_res(
    ns: c_int,
    t: f64,
    y: ffi::N_Vector,
    yp: ffi::N_Vector,
    r: ffi::N_Vector,
    ys: *mut ffi::N_Vector,
    yps: *mut ffi::N_Vector,
    rs: *mut ffi::N_Vector,
    ud: *mut c_void,
    _t1: ffi::N_Vector,
    _t2: ffi::N_Vector,
    _t3: ffi::N_Vector,
) -> c_int {
    // SAFETY: as ida_res; ys, yps and rs hold ns serial vectors of length
    // n, distinct from each other and from y, yp and r.
    let d = &mut *(ud as *mut IdaData);
    let (n, ns) = (d.n, ns as usize);
    let Some(f) = d.ida_sens.as_mut() else { return -1 };
    let views = &mut d.sens_views;
    guarded(&mut d.panic, t, || views.with(ys, yps, rs, (ns, n), |s, sp, out| f(t, slice(y, n), slice(yp, n), slice(r, n), s, sp, out)))
}

impl Ida {
    /// Creates IDA for `F(t, y, y') = 0` from `(t0, y0, yp0)`; tolerances
    /// rtol 1e-6, atol 1e-10 until changed.
    pub fn new(
        t0: f64,
        y0: &[f64],
        yp0: &[f64],
        res: impl FnMut(f64, &[f64], &[f64], &mut [f64]) -> CallbackResult + 'static,
    ) -> Result<Self> {
        Self::with_kernels(Kernels::Optimised, t0, y0, yp0, res)
    }

    /// [`Ida::new`] with the given kernels (`kernels.effective()`).
    pub fn with_kernels(
        kernels: Kernels,
        t0: f64,
        y0: &[f64],
        yp0: &[f64],
        res: impl FnMut(f64, &[f64], &[f64], &mut [f64]) -> CallbackResult + 'static,
    ) -> Result<Self> {
        if y0.len() != yp0.len() {
            return Err(Error::Invalid(format!("y0 has {} components, yp0 {}", y0.len(), yp0.len())));
        }
        let ctx = Context::new(kernels.effective())?;
        let y = NVector::from_slice(&ctx, y0)?;
        let yp = NVector::from_slice(&ctx, yp0)?;
        // SAFETY: ctx is live.
        let mem = IdaMem(non_null(unsafe { ffi::IDACreate(ctx.raw) }, "IDACreate")?);
        let mut data = IdaData::new(y0.len(), Box::new(res));
        let dp = &mut *data as *mut IdaData as *mut c_void;
        let mp = &mut data.message as *mut Option<String> as *mut c_void;
        // SAFETY: mem, y, yp are live; the box outlives mem.
        unsafe {
            check(Package::Ida, ffi::IDAInit(mem.0, Some(ida_res), t0, y.raw, yp.raw), "IDAInit")?;
            check(Package::Ida, ffi::IDASetUserData(mem.0, dp), "IDASetUserData")?;
            check(Package::Ida, ffi::IDASetErrHandlerFn(mem.0, Some(error_handler), mp), "IDASetErrHandlerFn")?;
            check(Package::Ida, ffi::IDASStolerances(mem.0, 1e-6, 1e-10), "IDASStolerances")?;
        }
        Ok(Ida { mem, ls: None, mat: None, y, yp, sens: None, data, n: y0.len(), t: t0, linear: None, ctx })
    }

    /// As [`crate::Cvode::set_threads`].
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        self.ctx.set_threads(threads)
    }

    /// How many threads the kernels may use (1 or 2).
    pub fn threads(&self) -> usize {
        self.ctx.threads()
    }

    /// The kernels its objects run, as read from its state vector's ops table.
    pub fn kernels(&self) -> Kernels {
        self.y.kernels()
    }

    pub fn len(&self) -> usize {
        self.n
    }
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    pub fn set_tolerances(&mut self, rtol: f64, atol: &Tolerance) -> Result<()> {
        let m = self.mem.0;
        // SAFETY (both): mem is live; IDA copies the vector.
        atol.apply(
            &self.ctx,
            self.n,
            rtol,
            |r, a| check(Package::Ida, unsafe { ffi::IDASStolerances(m, r, a) }, "IDASStolerances").map(drop),
            |r, v| check(Package::Ida, unsafe { ffi::IDASVtolerances(m, r, v.raw) }, "IDASVtolerances").map(drop),
        )
    }

    fn vector(&self, v: &[f64], what: &str) -> Result<NVector> {
        if v.len() != self.n {
            return Err(Error::Invalid(format!("{what} has {} components, the system {}", v.len(), self.n)));
        }
        NVector::from_slice(&self.ctx, v)
    }

    /// Marks each component differential (1.0) or algebraic (0.0).
    pub fn set_id(&mut self, id: &[f64]) -> Result<()> {
        let nv = self.vector(id, "id")?;
        // SAFETY: IDA copies the vector.
        check(Package::Ida, unsafe { ffi::IDASetId(self.mem.0, nv.raw) }, "IDASetId").map(drop)
    }

    /// Inequality constraints per component: 0 none, 1 `>= 0`, -1 `<= 0`,
    /// 2 `> 0`, -2 `< 0`.
    pub fn set_constraints(&mut self, c: &[f64]) -> Result<()> {
        let nv = self.vector(c, "constraints")?;
        // SAFETY: IDA copies the vector.
        check(Package::Ida, unsafe { ffi::IDASetConstraints(self.mem.0, nv.raw) }, "IDASetConstraints").map(drop)
    }

    /// Leaves algebraic components out of the local error test.
    pub fn set_suppress_alg(&mut self, on: bool) -> Result<()> {
        // SAFETY: mem is live.
        check(Package::Ida, unsafe { ffi::IDASetSuppressAlg(self.mem.0, on as c_int) }, "IDASetSuppressAlg").map(drop)
    }

    /// Attaches the linear solver (once), made for a system of `shape`.
    /// GMRES runs without preconditioner here (the band preconditioner is
    /// CVODE's).
    pub fn set_linear_solver(&mut self, kind: LinearSolverKind, shape: &Shape) -> Result<()> {
        let m = self.mem.0;
        // SAFETY: mem, the solver and the matrix are live (kept in self).
        let (mat, lsol) = linsol::attach(&self.ctx, &self.y, self.n, self.ls.is_some(), &mut self.data.pattern, (kind, PreconditionerKind::None), shape, |ls, a| {
            check(Package::IdaLs, unsafe { ffi::IDASetLinearSolver(m, ls, a) }, "IDASetLinearSolver").map(drop)
        })?;
        self.ls = Some(lsol);
        self.mat = mat;
        self.linear = Some(kind);
        Ok(())
    }

    /// Gives the iteration matrix `dF/dy + cj dF/dy'`.
    pub fn set_jacobian(
        &mut self,
        jac: impl FnMut(f64, f64, &[f64], &[f64], &[f64], &mut JacMatrix) -> CallbackResult + 'static,
    ) -> Result<()> {
        linsol::takes_jacobian(self.linear)?;
        self.data.jac = Some(Box::new(jac));
        // SAFETY: mem is live with a matrix-based linear solver.
        check(Package::IdaLs, unsafe { ffi::IDASetJacFn(self.mem.0, Some(ida_jac)) }, "IDASetJacFn").map(drop)
    }

    /// Gives an iterative linear solver (GMRES) the product
    /// `jv = (dF/dy + cj dF/dy') v` at `(t, y, y')` instead of IDA's
    /// difference quotients of the residual; `setup` is called at each
    /// linear-solver setup, so `times` may use data it prepared.
    pub fn set_jac_times(
        &mut self,
        setup: impl FnMut(f64, f64, &[f64], &[f64]) -> CallbackResult + 'static,
        times: impl FnMut(f64, f64, &[f64], &[f64], &[f64], &mut [f64]) -> CallbackResult + 'static,
    ) -> Result<()> {
        match self.linear {
            Some(LinearSolverKind::Gmres) => {}
            Some(l) => {
                return Err(Error::Invalid(format!(
                    "a Jacobian-times-vector function is for GMRES; linear solver {} has a matrix",
                    linsol::name(l)
                )))
            }
            None => {
                return Err(Error::Invalid(
                    "attach a linear solver before the Jacobian-times-vector function".into(),
                ))
            }
        }
        self.data.ida_jt_setup = Some(Box::new(setup));
        self.data.ida_jt_times = Some(Box::new(times));
        // SAFETY: mem is live with an iterative linear solver; the closures
        // live in the callback box, which outlives mem's use of them.
        check(
            Package::IdaLs,
            unsafe { ffi::IDASetJacTimes(self.mem.0, Some(ida_jt_setup), Some(ida_jt_times)) },
            "IDASetJacTimes",
        )
        .map(drop)
    }

    /// Restarts from `(t0, y0, yp0)` with the same options (order 1, a new
    /// first step); resets the counters.
    pub fn reinit(&mut self, t0: f64, y0: &[f64], yp0: &[f64]) -> Result<()> {
        if y0.len() != self.n || yp0.len() != self.n {
            return Err(Error::Invalid(format!(
                "y0 has {} and yp0 {} components, the system {}",
                y0.len(),
                yp0.len(),
                self.n
            )));
        }
        let sens = self.sensitivities_and_derivatives()?;
        self.y.as_mut_slice().copy_from_slice(y0);
        self.yp.as_mut_slice().copy_from_slice(yp0);
        // SAFETY: mem, y and yp are live.
        check(
            Package::Ida,
            unsafe { ffi::IDAReInit(self.mem.0, t0, self.y.raw, self.yp.raw) },
            "IDAReInit",
        )?;
        if let Some((s, sp)) = sens {
            // The sensitivities restart from those reached, as the state.
            let (a, b) = (VectorArray::new(&self.y, self.n, &s)?, VectorArray::new(&self.y, self.n, &sp)?);
            // SAFETY: mem, a and b are live; IDAS copies the vectors.
            check(Package::Ida, unsafe { ffi::IDASensReInit(self.mem.0, ffi::IDA_STAGGERED as c_int, a.raw, b.raw) }, "IDASensReInit")?;
        }
        self.t = t0;
        Ok(())
    }

    /// The weighted local error estimate of the last step, per component
    /// (`IDAGetEstLocalErrors` times `IDAGetErrWeights`).
    pub fn weighted_local_errors(&self) -> Result<Vec<f64>> {
        let mut e = NVector::from_slice(&self.ctx, &vec![0.0; self.n])?;
        let mut w = NVector::from_slice(&self.ctx, &vec![0.0; self.n])?;
        // SAFETY: mem, e and w are live vectors of length n.
        unsafe {
            check(
                Package::Ida,
                ffi::IDAGetEstLocalErrors(self.mem.0, e.raw),
                "IDAGetEstLocalErrors",
            )?;
            check(
                Package::Ida,
                ffi::IDAGetErrWeights(self.mem.0, w.raw),
                "IDAGetErrWeights",
            )?;
        }
        let w = w.as_mut_slice().to_vec();
        Ok(e.as_mut_slice().iter().zip(w).map(|(a, b)| a * b).collect())
    }

    /// Integrates the forward sensitivities `s_i = dy/dp_i` beside the
    /// state from `(s0, sp0)` (values and derivatives, one vector per
    /// parameter), with `res` the sensitivity residual `dF/dy s_i + dF/dy'
    /// s_i' + dF/dp_i` for all `i` at once; as [`crate::Cvode::set_sensitivities`]
    /// (staggered, estimated tolerances scaled by `settings.pbar`, error
    /// control unless off). With algebraic components, set them before
    /// [`Ida::calc_ic`], which then makes the sensitivities consistent too.
    pub fn set_sensitivities(
        &mut self,
        s0: &[Vec<f64>],
        sp0: &[Vec<f64>],
        settings: &SensSettings,
        res: impl FnMut(f64, &[f64], &[f64], &[f64], &[&[f64]], &[&[f64]], &mut [&mut [f64]]) -> CallbackResult + 'static,
    ) -> Result<()> {
        settings.check(s0.len())?;
        if sp0.len() != s0.len() {
            return Err(Error::Invalid(format!("{} sensitivities and {} derivatives", s0.len(), sp0.len())));
        }
        if self.sens.is_some() {
            return Err(Error::Invalid("the sensitivities are set once".into()));
        }
        let (a, b) = (VectorArray::new(&self.y, self.n, s0)?, VectorArray::new(&self.y, self.n, sp0)?);
        self.data.ida_sens = Some(Box::new(res));
        let mut pbar = settings.pbar.clone();
        // SAFETY: as Cvode::set_sensitivities; IDAS copies the vectors and
        // the scales.
        unsafe {
            let m = self.mem.0;
            check(Package::Ida, ffi::IDASensInit(m, s0.len() as c_int, ffi::IDA_STAGGERED as c_int, Some(ida_sens_res), a.raw, b.raw), "IDASensInit")?;
            check(Package::Ida, ffi::IDASensEEtolerances(m), "IDASensEEtolerances")?;
            check(Package::Ida, ffi::IDASetSensParams(m, std::ptr::null_mut(), pbar.as_mut_ptr(), std::ptr::null_mut()), "IDASetSensParams")?;
            check(Package::Ida, ffi::IDASetSensErrCon(m, settings.error_control as c_int), "IDASetSensErrCon")?;
        }
        self.sens = Some((a, b));
        Ok(())
    }

    /// The sensitivities and their time derivatives at the time last
    /// returned; `None` without [`Ida::set_sensitivities`].
    pub fn sensitivities_and_derivatives(&mut self) -> Result<Option<SensAndDerivatives>> {
        let Some((a, b)) = self.sens.as_ref() else { return Ok(None) };
        // Before the first step the arrays hold the initial (or, after
        // IDACalcIC, the consistent) sensitivities.
        if self.stats().steps > 0 {
            let mut t = self.t;
            // SAFETY: mem, a and b are live arrays of Ns vectors of length n.
            unsafe {
                check(Package::Ida, ffi::IDAGetSens(self.mem.0, &mut t, a.raw), "IDAGetSens")?;
                check(Package::Ida, ffi::IDAGetSensDky(self.mem.0, t, 1, b.raw), "IDAGetSensDky")?;
            }
        }
        Ok(Some((a.to_vecs(), b.to_vecs())))
    }

    /// The sensitivities at the time last returned.
    pub fn sensitivities(&mut self) -> Result<Option<Vec<Vec<f64>>>> {
        Ok(self.sensitivities_and_derivatives()?.map(|(s, _)| s))
    }

    setters! { Package::Ida;
        /// Maximum number of internal steps per call of `solve` (default 500).
        set_max_steps(n: i64) => IDASetMaxNumSteps as c_long;
        /// Maximum order (up to 5).
        set_max_order(q: i32) => IDASetMaxOrd;
        set_init_step(h: f64) => IDASetInitStep;
        set_min_step(h: f64) => IDASetMinStep;
        set_max_step(h: f64) => IDASetMaxStep;
        /// One-shot stop time, as for CVODE.
        set_stop_time(t: f64) => IDASetStopTime;
        /// Safety factor of the nonlinear convergence test (default 0.33).
        set_nonlin_conv_coef(c: f64) => IDASetNonlinConvCoef;
        /// Newton iterations allowed in one step (default 4).
        set_max_nonlin_iters(n: i32) => IDASetMaxNonlinIters as std::os::raw::c_int;
    }
    setters! { Package::IdaLs;
        /// Krylov solvers: the linear tolerance as a fraction of the
        /// nonlinear one (default 0.05; needs a linear solver attached).
        set_eps_lin(e: f64) => IDASetEpsLin;
    }

    fn precheck(&self) -> Result<()> {
        if self.ls.is_none() {
            return Err(Error::Invalid("IDA needs a linear solver (set_linear_solver)".into()));
        }
        if self.linear == Some(LinearSolverKind::Klu) && self.data.jac.is_none() {
            return Err(Error::Invalid("KLU needs a user Jacobian (set_jacobian)".into()));
        }
        Ok(())
    }

    fn finish(&mut self, func: &'static str, rc: c_int, t: f64) -> Result<()> {
        if let Some((tp, message)) = self.data.panic.take() {
            return Err(Error::CallbackPanic { func, t: tp, message });
        }
        if rc < 0 {
            return Err(Error::Sundials { func, flag: rc, name: flag_name(Package::Ida, rc), t: Some(t), message: self.data.message.take() });
        }
        Ok(())
    }

    /// Corrects the algebraic components of `y` and the derivatives of the
    /// differential ones (IDA_YA_YDP_INIT, needs [`Ida::set_id`]) so that
    /// `F(t0, y, y') = 0`; `tout1` is the first output time (sets the scale).
    pub fn calc_ic(&mut self, tout1: f64) -> Result<()> {
        self.precheck()?;
        self.data.message = None;
        let _scope = self.ctx.enter();
        // SAFETY: mem is live.
        let rc = unsafe { ffi::IDACalcIC(self.mem.0, ffi::IDA_YA_YDP_INIT as c_int, tout1) };
        self.finish("IDACalcIC", rc, self.t)?;
        // SAFETY: mem, y, yp are live.
        check(Package::Ida, unsafe { ffi::IDAGetConsistentIC(self.mem.0, self.y.raw, self.yp.raw) }, "IDAGetConsistentIC")?;
        if let Some((a, b)) = self.sens.as_ref() {
            // SAFETY: mem, a and b are live arrays of Ns vectors.
            check(Package::Ida, unsafe { ffi::IDAGetSensConsistentIC(self.mem.0, a.raw, b.raw) }, "IDAGetSensConsistentIC")?;
        }
        Ok(())
    }

    fn advance(&mut self, tout: f64, mode: c_int) -> Result<f64> {
        self.precheck()?;
        self.data.message = None;
        let mut t = self.t;
        let _scope = self.ctx.enter();
        // SAFETY: mem, y, yp are live; callbacks are guarded.
        let rc = unsafe { ffi::IDASolve(self.mem.0, tout, &mut t, self.y.raw, self.yp.raw, mode) };
        self.t = t;
        self.finish("IDASolve", rc, t)?;
        Ok(t)
    }

    /// Integrates to `tout` (IDA_NORMAL). Returns the time reached.
    pub fn solve(&mut self, tout: f64) -> Result<f64> {
        self.advance(tout, ffi::IDA_NORMAL as c_int)
    }
    /// One internal step towards `tout` (IDA_ONE_STEP).
    pub fn step(&mut self, tout: f64) -> Result<f64> {
        self.advance(tout, ffi::IDA_ONE_STEP as c_int)
    }

    pub fn y(&self) -> &[f64] {
        self.y.as_slice()
    }
    pub fn yp(&self) -> &[f64] {
        self.yp.as_slice()
    }
    pub fn t(&self) -> f64 {
        self.t
    }

    /// All of IDA's counters ("rhs" = residual evaluations).
    pub fn stats(&self) -> Stats {
        let m = self.mem.0;
        let mut s = Stats::default();
        // SAFETY: mem is live; the getters only read.
        unsafe {
            read_counters!(m, s;
                IDAGetNumSteps => steps,
                IDAGetNumResEvals => rhs_evals,
                IDAGetNumLinSolvSetups => lin_setups,
                IDAGetNumErrTestFails => err_test_fails,
                IDAGetNumNonlinSolvIters => nonlin_iters,
                IDAGetNumNonlinSolvConvFails => nonlin_conv_fails,
                IDAGetNumBacktrackOps => backtracks);
            if self.ls.is_some() {
                read_counters!(m, s;
                    IDAGetNumJacEvals => jac_evals,
                    IDAGetNumLinResEvals => rhs_evals_jac,
                    IDAGetNumLinIters => lin_iters,
                    IDAGetNumLinConvFails => lin_conv_fails,
                    IDAGetNumPrecEvals => prec_evals,
                    IDAGetNumPrecSolves => prec_solves);
            }
            read_step_info!(m, s; IDAGetLastOrder, IDAGetLastStep, IDAGetCurrentTime);
            if self.sens.is_some() {
                read_counters!(m, s;
                    IDAGetSensNumResEvals => sens_rhs_evals,
                    IDAGetSensNumErrTestFails => sens_err_test_fails,
                    IDAGetSensNumNonlinSolvIters => sens_nonlin_iters,
                    IDAGetSensNumNonlinSolvConvFails => sens_nonlin_conv_fails,
                    IDAGetSensNumLinSolvSetups => sens_lin_setups);
            }
        }
        s
    }
}
