//! The guard every `extern "C"` trampoline runs its closure under: no panic
//! crosses into C, a model's recoverable error becomes a positive return so
//! SUNDIALS retries with a smaller step, and a caught panic is stored for the
//! integrator to report after the SUNDIALS call returns.

use std::any::Any;
use std::ffi::CStr;
use std::os::raw::{c_char, c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What a callback reports instead of success.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CallbackError {
    /// The state is out of the model's domain for now (SUNDIALS retries
    /// with a smaller step): returned to SUNDIALS as `1`.
    Recoverable,
    /// Unrecoverable: the integrator stops. Returned as `-1`.
    Fatal,
}

/// Result type of every user callback.
pub type CallbackResult = Result<(), CallbackError>;

/// CVODE's Jacobian-times-vector setup: fresh Jacobian data at `(t, y)`,
/// with `fy = f(t, y)`.
pub type JacTimesSetupFn = dyn FnMut(f64, &[f64], &[f64]) -> CallbackResult;
/// CVODE's Jacobian-times-vector product `jv = J v` at `(t, y, fy)`.
pub type JacTimesFn = dyn FnMut(f64, &[f64], &[f64], &[f64], &mut [f64]) -> CallbackResult;

/// IDA's Jacobian-times-vector setup at `(t, y, y')` with the iteration
/// coefficient `cj`: arguments `(t, cj, y, yp)`.
pub type IdaJacTimesSetupFn = dyn FnMut(f64, f64, &[f64], &[f64]) -> CallbackResult;
/// IDA's product `jv = (dF/dy + cj dF/dy') v`: arguments `(t, cj, y, yp, v, jv)`.
pub type IdaJacTimesFn = dyn FnMut(f64, f64, &[f64], &[f64], &[f64], &mut [f64]) -> CallbackResult;

/// A panic caught in a callback: the time and the message.
pub(crate) type CaughtPanic = Option<(f64, String)>;

/// What the trampolines of one integrator reach through `user_data`: the
/// problem's function `f` (CVODE's right-hand side or IDA's residual), its
/// Jacobian, the sparse pattern of a KLU matrix, a caught panic and the last
/// message of SUNDIALS' error handler. Boxed by the integrator, so its
/// address, which SUNDIALS keeps, never changes.
pub(crate) struct CallbackData<F: ?Sized, J: ?Sized> {
    pub(crate) n: usize,
    pub(crate) f: Box<F>,
    /// ARKODE's second function: ARKStep's explicit part `f_E` of an ImEx
    /// split, MRIStep's explicit slow part.
    pub(crate) f2: Option<Box<F>>,
    pub(crate) jac: Option<Box<J>>,
    pub(crate) pattern: Option<crate::matrix::SparsePattern>,
    pub(crate) panic: CaughtPanic,
    pub(crate) message: Option<String>,
    /// CVODE with a band matrix and the optimised kernels: the saved Jacobian
    /// that the linear-system callback fills and forms `I - gamma J` from
    /// (owned by the integrator, which outlives every callback; null
    /// otherwise).
    pub(crate) saved_jac: crate::ffi::SUNMatrix,
    /// CVODE with the optimised kernels: the tolerances that `cv_ewt` forms the
    /// error weights from (`rtol`, and `atol` per component).
    pub(crate) ewt_rtol: f64,
    pub(crate) ewt_atol: Vec<f64>,
    /// The Jacobian callback assigns every entry of the saved band matrix
    /// (`Cvode::set_jacobian_fills_band`), which is then not zeroed first.
    pub(crate) jac_fills_band: bool,
    /// CVODE with an iterative linear solver: the user's `J v` (and its setup).
    pub(crate) jt_setup: Option<Box<JacTimesSetupFn>>,
    pub(crate) jt_times: Option<Box<JacTimesFn>>,
    /// IDA with an iterative linear solver: the user's product and its setup.
    pub(crate) ida_jt_setup: Option<Box<IdaJacTimesSetupFn>>,
    pub(crate) ida_jt_times: Option<Box<IdaJacTimesFn>>,
    /// CVODES' and IDAS' sensitivity right-hand side and residual.
    pub(crate) cv_sens: Option<Box<crate::sens::CvSensFn>>,
    pub(crate) ida_sens: Option<Box<crate::sens::IdaSensFn>>,
    /// The sensitivity callbacks' views of SUNDIALS' vector arrays.
    pub(crate) sens_views: crate::sens::SensViews,
    /// ARKStep under the filtered step control: what each step's stages
    /// hand over for its error estimate.
    pub(crate) stages: Option<crate::ark::StageRecord>,
}

impl<F: ?Sized, J: ?Sized> CallbackData<F, J> {
    pub(crate) fn new(n: usize, f: Box<F>) -> Box<Self> {
        Box::new(CallbackData {
            n,
            f,
            f2: None,
            jac: None,
            pattern: None,
            panic: None,
            message: None,
            saved_jac: std::ptr::null_mut(),
            ewt_rtol: 0.0,
            ewt_atol: Vec::new(),
            jac_fills_band: false,
            jt_setup: None,
            jt_times: None,
            ida_jt_setup: None,
            ida_jt_times: None,
            cv_sens: None,
            ida_sens: None,
            sens_views: Default::default(),
            stages: None,
        })
    }
}

fn panic_message(p: Box<dyn Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
    }
}

/// Runs `f`, mapping its outcome to a SUNDIALS return code.
pub(crate) fn guarded(slot: &mut CaughtPanic, t: f64, f: impl FnOnce() -> CallbackResult) -> c_int {
    if slot.is_some() {
        // A panic is pending: stop SUNDIALS as quickly as possible.
        return -1;
    }
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => 0,
        Ok(Err(CallbackError::Recoverable)) => 1,
        Ok(Err(CallbackError::Fatal)) => -1,
        Err(p) => {
            *slot = Some((t, panic_message(p)));
            -1
        }
    }
}

/// SUNDIALS error handler (CVErrHandlerFn / IDAErrHandlerFn): keeps the last
/// message in the `Option<String>` that `data` points to instead of printing
/// it, so that it ends up in the returned [`crate::Error`].
pub(crate) unsafe extern "C" fn error_handler(
    _code: c_int,
    module: *const c_char,
    function: *const c_char,
    msg: *mut c_char,
    data: *mut c_void,
) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let s = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        };
        let slot = &mut *(data as *mut Option<String>);
        *slot = Some(format!("[{}] {}: {}", s(module), s(function), s(msg)));
    }));
}
