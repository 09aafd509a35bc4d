//! [`StepControl::Filtered`](crate::step_control::StepControl) for ARKStep:
//! the program's own step control on ARKODE's public API
//! (docs/numerics.md, "Step control of the one-step methods").
//!
//! Each step is one `ARKStepEvolve(…, ARK_ONE_STEP)` in fixed-step mode
//! (`ARKStepSetFixedStep` before it), with ARKODE deducing the implicit
//! stages' derivatives from their values (`ARKStepSetDeduceImplicitRhs`).
//! The stage values come from `ARKStepSetPostprocessStageFn`, the
//! derivatives ARKODE evaluates (the explicit stages', and an additive
//! pair's explicit part) from the right-hand sides' trampolines, which copy
//! the evaluation that follows a stage. From them the embedded error
//! `E = Σ (b_j − d_j) h k_j` ([`EstimateWeights`]; in fixed-step mode ARKODE
//! forms none), filtered by the Newton matrix, `E_f = (I − hγJ)⁻¹ E`, and
//! its weighted RMS norm with ARKODE's weights (`ARKStepGetErrWeights`,
//! those of the step's start) decide: at most 1, the step stands;
//! otherwise `ARKStepReset` puts back the step's start (bit for bit: the
//! state is copied back) and a shorter step is tried. A Newton failure
//! (`ARK_CONV_FAILURE`, which a recoverable error of a callback also gives)
//! is retried with a quarter of the step; a panic or a fatal error of a
//! callback ends the run with its own error.
//!
//! The filter's matrix: with a dense, band or KLU solver, ARKODE's own
//! factored Newton matrix (one more solve with the factors it holds), which
//! a setup refreshes whenever `γ` has moved by more than
//! [`FILTER_DELTA_GAMMA`] (ARKStep's `dgmax`); with GMRES, a band matrix
//! `I − hγJ` of the filter's own from the system's Jacobian, formed and
//! factored again when ARKODE sets up its preconditioner or `γ` has moved
//! as far.

use std::os::raw::{c_int, c_void};

use super::Dirk;
use crate::callback::guarded;
use crate::context::Context;
use crate::cvode::CvData;
use crate::error::{check, flag_name, Error, Package, Result};
use crate::ffi;
use crate::linsol::LinSol;
use crate::matrix::{JacMatrix, Matrix};
use crate::nvector::{slice, NVector};
use crate::options::Tolerance;
use crate::solver_options::LinearSolverKind;
use crate::step_control::{ControlSettings, PiController};
use crate::tableau::Tableau;

/// The relative change of `hγ` beyond which ARKODE sets up its Newton
/// matrix again in filtered mode (so that the filter's matrix is never
/// further than this from this step's `I − hγJ`; docs/numerics.md).
pub const FILTER_DELTA_GAMMA: f64 = 0.2;

/// Newton failures allowed in one step, each cutting it by 4 (as ARKODE's
/// own control does with `ARKStepSetMaxConvFails`).
const MAX_CONV_FAILS: u32 = 20;

/// What a step's callbacks hand over, turned at once into the stages'
/// derivatives `h k_j` from which the estimate is formed: each stage's
/// value (`ark_stage`) gives an implicit stage's `h k_i = (z_i − y_n −
/// Σ_{j<i} (a_ij h k_j + aE_ij h kE_j)) / a_ii`, as ARKODE deduces it; the
/// evaluations ARKODE makes (the implicit table's explicit stages, every
/// stage's explicit part of an additive pair) are copied by the
/// right-hand sides' trampolines from the call that follows the stage.
/// Kept in the callback box, sized once.
pub(crate) struct StageRecord {
    n: usize,
    s: usize,
    /// The implicit table's `a` (row by row) and `b − d`.
    a: Vec<f64>,
    w: Vec<f64>,
    /// An additive pair's explicit `a` and `b − d` (else empty).
    ae: Vec<f64>,
    we: Vec<f64>,
    /// Whether ARKODE solves stage `i` (else evaluates `f_I` there).
    implicit: Vec<bool>,
    /// This step's size and start.
    h: f64,
    yn: Vec<f64>,
    /// `h k_i` and `h kE_i` at `[i n ..]`.
    hk: Vec<f64>,
    hke: Vec<f64>,
    /// A stage's known part, while its `h k_i` is formed.
    scratch: Vec<f64>,
    /// This step's stages seen and derivatives filled.
    seen: usize,
    filled: usize,
    filled_e: usize,
    pending_i: Option<usize>,
    pending_e: Option<usize>,
    /// A right-hand side failed fatally in this step.
    pub(crate) fatal: bool,
}

impl StageRecord {
    fn new(n: usize, implicit: &Tableau, explicit: Option<&Tableau>) -> Result<Self> {
        let s = implicit.s;
        if let Some(e) = explicit {
            if e.s != s {
                return Err(Error::Invalid(format!("an additive pair's tables have {} and {} stages", s, e.s)));
            }
        }
        let diff = |t: &Tableau| t.b.iter().zip(&t.d).map(|(b, d)| b - d).collect::<Vec<f64>>();
        Ok(StageRecord {
            n,
            s,
            a: implicit.a.clone(),
            w: diff(implicit),
            ae: explicit.map(|e| e.a.clone()).unwrap_or_default(),
            we: explicit.map(diff).unwrap_or_default(),
            implicit: (0..s).map(|i| implicit.implicit_stage(i)).collect(),
            h: 0.0,
            yn: vec![0.0; n],
            hk: vec![0.0; s * n],
            hke: if explicit.is_some() { vec![0.0; s * n] } else { Vec::new() },
            scratch: vec![0.0; n],
            seen: 0,
            filled: 0,
            filled_e: 0,
            pending_i: None,
            pending_e: None,
            fatal: false,
        })
    }

    /// A step of `h` from `yn` begins.
    fn start(&mut self, h: f64, yn: &[f64]) {
        self.h = h;
        self.yn.copy_from_slice(yn);
        (self.seen, self.filled, self.filled_e) = (0, 0, 0);
        (self.pending_i, self.pending_e, self.fatal) = (None, None, false);
    }

    fn additive(&self) -> bool {
        !self.we.is_empty()
    }

    /// `out = y_n + Σ_{j<i} (a_ij h k_j + aE_ij h kE_j)`: stage `i`'s known part.
    fn explicit_part(&self, i: usize, out: &mut [f64]) {
        let n = self.n;
        out.copy_from_slice(&self.yn);
        for j in 0..i {
            let a = self.a[i * self.s + j];
            if a != 0.0 {
                for (o, k) in out.iter_mut().zip(&self.hk[j * n..(j + 1) * n]) {
                    *o += a * k;
                }
            }
            if self.additive() {
                let a = self.ae[i * self.s + j];
                if a != 0.0 {
                    for (o, k) in out.iter_mut().zip(&self.hke[j * n..(j + 1) * n]) {
                        *o += a * k;
                    }
                }
            }
        }
    }

    /// A stage's value (from ARKODE's stage post-processing): an implicit
    /// stage's `h k_i` from it. False when the step has more stages than the
    /// table, or a stage comes before the one it depends on (never, with
    /// ARKODE's order of calls).
    fn stage(&mut self, z: &[f64]) -> bool {
        let (i, n) = (self.seen, self.n);
        if i >= self.s || self.filled != i || (self.additive() && self.filled_e != i) {
            return false;
        }
        self.seen += 1;
        if self.implicit[i] {
            let mut known = std::mem::take(&mut self.scratch);
            self.explicit_part(i, &mut known);
            let d = 1.0 / self.a[i * self.s + i];
            for ((k, zk), x) in self.hk[i * n..(i + 1) * n].iter_mut().zip(z).zip(&known) {
                *k = (zk - x) * d;
            }
            self.scratch = known;
            self.filled += 1;
        } else {
            self.pending_i = Some(i);
        }
        self.pending_e = self.additive().then_some(i);
        true
    }

    /// The implicit function's evaluation `ydot` (return code `rc`): kept
    /// (times `h`) when it is the one that follows an explicit stage.
    pub(crate) fn implicit_rhs(&mut self, rc: c_int, ydot: &[f64]) {
        self.fatal |= rc < 0;
        if keep(self.pending_i.take(), rc, self.h, ydot, &mut self.hk) {
            self.filled += 1;
        }
    }

    /// The explicit function's evaluation, as [`StageRecord::implicit_rhs`].
    pub(crate) fn explicit_rhs(&mut self, rc: c_int, ydot: &[f64]) {
        self.fatal |= rc < 0;
        if keep(self.pending_e.take(), rc, self.h, ydot, &mut self.hke) {
            self.filled_e += 1;
        }
    }

    /// Every stage of the step and its derivatives are here.
    fn complete(&self) -> bool {
        self.seen == self.s && self.filled == self.s && self.filled_e == if self.additive() { self.s } else { 0 }
    }

    /// `E = Σ (b_j − d_j) h k_j (+ Σ (bE_j − dE_j) h kE_j)` into `e`.
    fn estimate(&self, e: &mut [f64]) {
        let n = self.n;
        e.fill(0.0);
        for (j, &w) in self.w.iter().enumerate() {
            for (x, k) in e.iter_mut().zip(&self.hk[j * n..(j + 1) * n]) {
                *x += w * k;
            }
        }
        for (j, &w) in self.we.iter().enumerate() {
            for (x, k) in e.iter_mut().zip(&self.hke[j * n..(j + 1) * n]) {
                *x += w * k;
            }
        }
    }
}

/// `h ydot` into stage `pending`'s slot of `slots` when an evaluation was
/// pending and succeeded (`rc` 0); whether it was kept.
fn keep(pending: Option<usize>, rc: c_int, h: f64, ydot: &[f64], slots: &mut [f64]) -> bool {
    let (Some(i), 0) = (pending, rc) else { return false };
    let n = ydot.len();
    for (k, f) in slots[i * n..(i + 1) * n].iter_mut().zip(ydot) {
        *k = h * f;
    }
    true
}

/// ARKODE's stage post-processing (`ARKPostProcessFn`): records the stage.
pub(crate) unsafe extern "C" fn ark_stage(t: f64, y: ffi::N_Vector, ud: *mut c_void) -> c_int {
    // SAFETY: ud is the callback box set at creation; y is a serial vector
    // of length n for the duration of the call.
    let d = &mut *(ud as *mut CvData);
    let n = d.n;
    let Some(rec) = d.stages.as_mut() else { return 0 };
    guarded(&mut d.panic, t, || if rec.stage(slice(y, n)) { Ok(()) } else { Err(crate::CallbackError::Fatal) })
}

/// The filter's own matrix (GMRES, which has none): `I − hγJ` in band
/// storage from the system's Jacobian, with its band LU.
pub(crate) struct OwnFilter {
    pub(crate) ls: LinSol,
    pub(crate) mat: Matrix,
    pub(crate) jac: Box<dyn FnMut(f64, &[f64], &mut JacMatrix) -> crate::CallbackResult>,
    /// `hγ` of the matrix held, 0 before the first.
    hgamma: f64,
    /// ARKODE's linear-solver setups when it was formed.
    setups: i64,
}

impl OwnFilter {
    pub(crate) fn new(ctx: &Context, y: &NVector, n: usize, (upper, lower): (usize, usize), jac: Box<dyn FnMut(f64, &[f64], &mut JacMatrix) -> crate::CallbackResult>) -> Result<Self> {
        let shape = crate::options::Shape::band(n, upper, lower);
        let (mat, ls) = crate::linsol::make(ctx, y, LinearSolverKind::Band, crate::PreconditionerKind::None, &shape)?;
        Ok(OwnFilter { ls, mat: mat.expect("a band solver has a matrix"), jac, hgamma: 0.0, setups: -1 })
    }
}

/// A step's counters, kept by the controller (reported as CVODE's are).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Counts {
    pub(crate) steps: i64,
    pub(crate) rejects: i64,
    pub(crate) conv_fails: i64,
    pub(crate) last_step: f64,
}

/// The controller's state, with the vectors it needs (made once).
pub(crate) struct Filtered {
    pub(crate) settings: ControlSettings,
    /// The table's `γ` ([`Tableau::gamma`]).
    gamma: f64,
    pi: PiController,
    /// The next step; 0 until the first is chosen.
    pub(crate) h: f64,
    /// The first step, if given (`set_init_step`).
    pub(crate) init: Option<f64>,
    /// The tolerances, for the first step's estimate.
    pub(crate) tolerances: (f64, Tolerance),
    e: NVector,
    ef: NVector,
    ewt: NVector,
    pub(crate) own: Option<OwnFilter>,
    pub(crate) counts: Counts,
}

impl Filtered {
    /// The controller for `implicit` (and its explicit partner, for an
    /// additive pair), with its stage record to put in the callback box.
    pub(crate) fn new(ctx: &Context, n: usize, settings: ControlSettings, implicit: &Tableau, explicit: Option<&Tableau>) -> Result<(Filtered, StageRecord)> {
        settings.check().map_err(|(k, why)| Error::Invalid(format!("{k}: {why}")))?;
        let record = StageRecord::new(n, implicit, explicit)?;
        let order = match explicit {
            Some(e) => implicit.error_order().min(e.error_order()),
            None => implicit.error_order(),
        };
        let zero = vec![0.0; n];
        let f = Filtered {
            settings,
            gamma: implicit.gamma(),
            pi: PiController::new(settings, order),
            h: 0.0,
            init: None,
            tolerances: (1e-6, Tolerance::Scalar(1e-10)),
            e: NVector::from_slice(ctx, &zero)?,
            ef: NVector::from_slice(ctx, &zero)?,
            ewt: NVector::from_slice(ctx, &zero)?,
            own: None,
            counts: Counts::default(),
        };
        Ok((f, record))
    }

    /// Starts again (a restart: counters and step from scratch).
    pub(crate) fn restart(&mut self) {
        self.h = 0.0;
        self.pi.forget();
        self.counts = Counts::default();
        if let Some(o) = self.own.as_mut() {
            o.hgamma = 0.0;
        }
    }

    /// After a move of the state (a reset keeps the step, not the history).
    pub(crate) fn moved(&mut self) {
        self.pi.forget();
    }
}

/// `‖v‖` in the weighted RMS norm with weights `w`.
fn wrms(v: &[f64], w: &[f64]) -> f64 {
    (v.iter().zip(w).map(|(a, b)| (a * b) * (a * b)).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// How a step attempt ended.
enum Attempt {
    /// Taken, with the filtered estimate's norm.
    Done(f64),
    /// A Newton failure (or a recoverable callback error): retry shorter.
    Newton,
}

impl Dirk {
    /// [`Dirk::solve`] under the filtered control: steps to `tout`,
    /// landing on it.
    pub(super) fn solve_filtered(&mut self, tout: f64) -> Result<f64> {
        self.data.message = None;
        let _scope = self.ctx.enter();
        let close = |t: f64| (tout - t).abs() <= 1e-14 * tout.abs().max(1e-300);
        let mut taken = 0i64;
        while !close(self.t) && self.t < tout {
            if taken >= self.max_steps {
                return Err(self.failure(ffi::ARK_TOO_MUCH_WORK, format!("mxstep ({}) steps taken before reaching tout", self.max_steps)));
            }
            taken += 1;
            self.one_step(tout)?;
        }
        if close(self.t) {
            self.t = tout;
        }
        Ok(self.t)
    }

    /// One accepted step towards `tout` (with its rejected attempts).
    fn one_step(&mut self, tout: f64) -> Result<()> {
        let t_n = self.t;
        if self.control.as_ref().expect("filtered").h == 0.0 {
            let h0 = self.first_step(tout)?;
            self.control.as_mut().expect("filtered").h = h0;
        }
        let remaining = tout - t_n;
        let proposed = self.control.as_ref().expect("filtered").h;
        // A step within 10 % of the remaining interval lands on tout.
        let landing = proposed * 1.1 >= remaining;
        let mut h = if landing { remaining } else { proposed };
        let (mut rejects, mut fails) = (0u32, 0u32);
        loop {
            if !(h > 8.0 * f64::EPSILON * t_n.abs().max(h.abs().max(1e-300))) || !h.is_finite() {
                return Err(self.failure(ffi::ARK_ERR_FAILURE, format!("the step fell to {h:e} at t = {t_n:e}, below the time's resolution")));
            }
            match self.attempt(t_n, h)? {
                Attempt::Done(e) if e <= 1.0 => {
                    let c = self.control.as_mut().expect("filtered");
                    let f = c.pi.accepted(e);
                    c.counts.steps += 1;
                    c.counts.last_step = h;
                    // After landing the proposal stands unless the step asks to shrink.
                    c.h = if landing && f >= 1.0 { proposed.max(h) } else { h * f };
                    return Ok(());
                }
                Attempt::Done(e) => {
                    rejects += 1;
                    let c = self.control.as_mut().expect("filtered");
                    c.counts.rejects += 1;
                    if rejects >= c.settings.max_rejects {
                        let m = c.settings.max_rejects;
                        self.undo(t_n)?;
                        return Err(self.failure(ffi::ARK_ERR_FAILURE, format!("{m} error-test failures in one step at t = {t_n:e} (filtered estimate {e:.3e}, step {h:e})")));
                    }
                    h *= c.pi.rejected(e, rejects);
                }
                Attempt::Newton => {
                    fails += 1;
                    let c = self.control.as_mut().expect("filtered");
                    c.counts.conv_fails += 1;
                    c.pi.forget();
                    if fails >= MAX_CONV_FAILS {
                        self.undo(t_n)?;
                        return Err(self.failure(ffi::ARK_CONV_FAILURE, format!("{MAX_CONV_FAILS} Newton failures in one step at t = {t_n:e} (step {h:e})")));
                    }
                    h *= 0.25;
                }
            }
            self.undo(t_n)?;
        }
    }

    /// Puts the step's start back (the state bit for bit; ARKODE sets up
    /// its Newton matrix and evaluates the right-hand side there again).
    fn undo(&mut self, t_n: f64) -> Result<()> {
        let rec = self.data.stages.as_ref().expect("filtered records stages");
        self.y.as_mut_slice().copy_from_slice(&rec.yn);
        // SAFETY: mem and y are live.
        check(Package::Ark, unsafe { ffi::ARKStepReset(self.mem.0, t_n, self.y.raw) }, "ARKStepReset")?;
        self.t = t_n;
        Ok(())
    }

    /// One fixed step of `h` from `(t_n, yn)` and its filtered estimate.
    fn attempt(&mut self, t_n: f64, h: f64) -> Result<Attempt> {
        let m = self.mem.0;
        // SAFETY: mem is live.
        check(Package::Ark, unsafe { ffi::ARKStepSetFixedStep(m, h) }, "ARKStepSetFixedStep")?;
        self.data.stages.as_mut().expect("filtered records stages").start(h, self.y.as_slice());
        let mut t = t_n;
        // SAFETY: mem and y are live; the callbacks are guarded.
        let rc = unsafe { ffi::ARKStepEvolve(m, t_n + h, self.y.raw, &mut t, ffi::ARK_ONE_STEP as c_int) };
        if let Some((tp, message)) = self.data.panic.take() {
            return Err(Error::CallbackPanic { func: "ARKStepEvolve", t: tp, message });
        }
        let fatal = self.data.stages.as_ref().is_some_and(|r| r.fatal);
        if rc == ffi::ARK_CONV_FAILURE && !fatal {
            return Ok(Attempt::Newton);
        }
        if rc < 0 {
            return Err(Error::Sundials { func: "ARKStepEvolve", flag: rc, name: flag_name(Package::Ark, rc), t: Some(t), message: self.data.message.take() });
        }
        if !self.data.stages.as_ref().is_some_and(StageRecord::complete) {
            return Err(Error::Invalid(format!("the step from t = {t_n:e} handed over an incomplete set of stages")));
        }
        self.t = t;
        let e = self.filtered_norm(h)?;
        Ok(Attempt::Done(e))
    }

    /// `‖(I − hγJ)⁻¹ E‖` of the step just taken.
    fn filtered_norm(&mut self, h: f64) -> Result<f64> {
        // SAFETY of the calls below: mem, ewt, e and ef are live, of n components.
        let m = self.mem.0;
        let c = self.control.as_mut().expect("filtered");
        let rec = self.data.stages.as_ref().expect("filtered records stages");
        rec.estimate(c.e.as_mut_slice());
        // SAFETY: mem and ewt are live; ewt has n components.
        check(Package::Ark, unsafe { ffi::ARKStepGetErrWeights(m, c.ewt.raw) }, "ARKStepGetErrWeights")?;
        let hgamma = h * c.gamma;
        if let Some(own) = c.own.as_mut() {
            let mut setups: std::os::raw::c_long = 0;
            // SAFETY: mem is live.
            unsafe { ffi::ARKStepGetNumLinSolvSetups(m, &mut setups) };
            if own.hgamma == 0.0 || setups as i64 != own.setups || ((hgamma / own.hgamma) - 1.0).abs() > FILTER_DELTA_GAMMA {
                form_own(own, self.t, self.y.as_slice(), hgamma, &mut self.data.panic)?;
                own.setups = setups as i64;
            }
            // SAFETY: the band solver and matrix are live and factored; e and ef have n components.
            let rc = unsafe { ffi::SUNLinSolSolve(own.ls.0, own.mat.raw, c.ef.raw, c.e.raw, 0.0) };
            if rc != 0 {
                return Err(Error::Sundials { func: "SUNLinSolSolve (filter)", flag: rc, name: flag_name(Package::Generic, rc), t: Some(self.t), message: None });
            }
        } else {
            let (ls, mat) = (self.ls.as_ref().expect("a linear solver").0, self.mat.as_ref().expect("a matrix").raw);
            // SAFETY: ARKODE's solver holds the factors of its Newton matrix `mat`.
            let rc = unsafe { ffi::SUNLinSolSolve(ls, mat, c.ef.raw, c.e.raw, 0.0) };
            if rc != 0 {
                return Err(Error::Sundials { func: "SUNLinSolSolve (filter)", flag: rc, name: flag_name(Package::Generic, rc), t: Some(self.t), message: None });
            }
        }
        Ok(wrms(c.ef.as_slice(), c.ewt.as_slice()))
    }

    /// The first step (unless given): Hairer, Nørsett & Wanner's estimate
    /// (Solving ODEs I, II.4) from `f` at the start and after an explicit
    /// Euler step, in the weighted norm of the tolerances, at most the
    /// interval to `tout`.
    fn first_step(&mut self, tout: f64) -> Result<f64> {
        let c = self.control.as_ref().expect("filtered");
        let span = tout - self.t;
        if let Some(h) = c.init {
            return Ok(h.min(span));
        }
        let (rtol, atol) = c.tolerances.clone();
        let n = self.n;
        let y0 = self.y.as_slice().to_vec();
        let w: Vec<f64> = (0..n)
            .map(|k| {
                let a = match &atol {
                    Tolerance::Scalar(a) => *a,
                    Tolerance::Vector(v) => v[k],
                };
                1.0 / (rtol * y0[k].abs() + a)
            })
            .collect();
        let (mut f0, mut f1) = (vec![0.0; n], vec![0.0; n]);
        let t0 = self.t;
        self.rhs(t0, &y0, &mut f0)?;
        let (d0, d1) = (wrms(&y0, &w), wrms(&f0, &w));
        let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 * span.min(1.0) } else { 0.01 * d0 / d1 };
        let h0 = h0.min(span);
        let y1: Vec<f64> = y0.iter().zip(&f0).map(|(y, f)| y + h0 * f).collect();
        self.rhs(t0 + h0, &y1, &mut f1)?;
        let diff: Vec<f64> = f1.iter().zip(&f0).map(|(a, b)| a - b).collect();
        let d2 = wrms(&diff, &w) / h0;
        let k = self.control.as_ref().expect("filtered").pi.order();
        let h1 = if d1.max(d2) <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / d1.max(d2)).powf(1.0 / k) };
        Ok((100.0 * h0).min(h1).min(span))
    }

    /// The implicit (plus explicit) right-hand side at `(t, y)`, guarded.
    fn rhs(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> Result<()> {
        let d = &mut *self.data;
        let (f, f2) = (&mut d.f, &mut d.f2);
        let rc = guarded(&mut d.panic, t, || {
            f(t, y, out)?;
            if let Some(g) = f2.as_mut() {
                let mut e = vec![0.0; out.len()];
                g(t, y, &mut e)?;
                for (o, x) in out.iter_mut().zip(e) {
                    *o += x;
                }
            }
            Ok(())
        });
        if let Some((tp, message)) = d.panic.take() {
            return Err(Error::CallbackPanic { func: "the first step's estimate", t: tp, message });
        }
        if rc != 0 {
            // A state outside the model's domain at the start: a tiny first step.
            out.fill(f64::INFINITY);
        }
        Ok(())
    }

    /// The run's failure with ARKODE's flag `flag` and the controller's reason.
    fn failure(&mut self, flag: c_int, why: String) -> Error {
        Error::Sundials { func: "ARKStepEvolve (filtered control)", flag, name: flag_name(Package::Ark, flag), t: Some(self.t), message: Some(why) }
    }
}

/// Forms and factors the filter's own `I − hγJ` at `(t, y)`.
fn form_own(own: &mut OwnFilter, t: f64, y: &[f64], hgamma: f64, panic: &mut crate::callback::CaughtPanic) -> Result<()> {
    // SAFETY: the matrix is live.
    unsafe { ffi::SUNMatZero(own.mat.raw) };
    let jac = &mut own.jac;
    let raw = own.mat.raw;
    let rc = guarded(panic, t, || {
        // SAFETY: raw is a live band matrix.
        let mut view = unsafe { JacMatrix::of(raw, None) };
        jac(t, y, &mut view)
    });
    if let Some((tp, message)) = panic.take() {
        return Err(Error::CallbackPanic { func: "the filter's Jacobian", t: tp, message });
    }
    if rc != 0 {
        return Err(Error::Sundials { func: "the filter's Jacobian", flag: rc, name: "callback failure".into(), t: Some(t), message: None });
    }
    // SAFETY: the matrix and solver are live; SUNMatScaleAddI forms I − hγJ in place.
    unsafe {
        let rc = ffi::SUNMatScaleAddI(-hgamma, raw);
        if rc != 0 {
            return Err(Error::Sundials { func: "SUNMatScaleAddI (filter)", flag: rc, name: flag_name(Package::Generic, rc), t: Some(t), message: None });
        }
        let rc = ffi::SUNLinSolSetup(own.ls.0, raw);
        if rc != 0 {
            return Err(Error::Sundials { func: "SUNLinSolSetup (filter)", flag: rc, name: flag_name(Package::Generic, rc), t: Some(t), message: None });
        }
    }
    own.hgamma = hgamma;
    Ok(())
}
