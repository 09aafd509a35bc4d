//! CVODES' forward sensitivities of a [`Cvode`] (docs of `crate::sens`):
//! their right-hand side's trampoline, their setting-up (the staggered
//! corrector, with the optimised Newton where the state has it) and their
//! values at the time last returned.

use std::os::raw::{c_int, c_void};

use super::{Cvode, CvData};
use crate::callback::{guarded, CallbackResult};
use crate::error::{check, non_null, Error, Package, Result};
use crate::ffi;
use crate::linsol::NonlinSol;
use crate::nvector::slice;
use crate::sens::{SensSettings, VectorArray};

pub(crate) unsafe extern "C" fn cv_sens_rhs(
    ns: c_int,
    t: f64,
    y: ffi::N_Vector,
    ydot: ffi::N_Vector,
    ys: *mut ffi::N_Vector,
    ysdot: *mut ffi::N_Vector,
    ud: *mut c_void,
    _t1: ffi::N_Vector,
    _t2: ffi::N_Vector,
) -> c_int {
    // SAFETY: as cv_rhs; ys and ysdot hold ns serial vectors of length n,
    // distinct from each other and from y and ydot.
    let d = &mut *(ud as *mut CvData);
    let (n, ns) = (d.n, ns as usize);
    let Some(f) = d.cv_sens.as_mut() else { return -1 };
    let views = &mut d.sens_views;
    guarded(&mut d.panic, t, || views.with(ys, std::ptr::null_mut(), ysdot, (ns, n), |s, _, sdot| f(t, slice(y, n), slice(ydot, n), s, sdot)))
}

impl Cvode {
    /// Integrates the forward sensitivities `s_i = dy/dp_i` beside the
    /// state from `s0` (one vector per parameter), with `rhs` their
    /// equations' right-hand side `s_i' = J s_i + df/dp_i` for all `i` at
    /// once; the staggered corrector (the state's step is accepted first,
    /// then the sensitivities' linear systems are solved with the same
    /// iteration matrix), SUNDIALS' estimated tolerances scaled by
    /// `settings.pbar`, and the sensitivities in the error test unless
    /// `settings.error_control` is off. Once per integrator.
    pub fn set_sensitivities(
        &mut self,
        s0: &[Vec<f64>],
        settings: &SensSettings,
        rhs: impl FnMut(f64, &[f64], &[f64], &[&[f64]], &mut [&mut [f64]]) -> CallbackResult + 'static,
    ) -> Result<()> {
        settings.check(s0.len())?;
        if self.sens.is_some() {
            return Err(Error::Invalid("the sensitivities are set once".into()));
        }
        let start = VectorArray::new(&self.y, self.n, s0)?;
        self.data.cv_sens = Some(Box::new(rhs));
        let mut pbar = settings.pbar.clone();
        // SAFETY: mem and start are live; CVODES copies the initial
        // sensitivities and the scales (pbar); p and plist are null (no
        // difference quotients of its own); the closure lives in the
        // callback box as long as mem.
        unsafe {
            let m = self.mem.0;
            check(Package::Cvode, ffi::CVodeSensInit(m, s0.len() as c_int, ffi::CV_STAGGERED as c_int, Some(cv_sens_rhs), start.raw), "CVodeSensInit")?;
            check(Package::Cvode, ffi::CVodeSensEEtolerances(m), "CVodeSensEEtolerances")?;
            check(Package::Cvode, ffi::CVodeSetSensParams(m, std::ptr::null_mut(), pbar.as_mut_ptr(), std::ptr::null_mut()), "CVodeSetSensParams")?;
            check(Package::Cvode, ffi::CVodeSetSensErrCon(m, settings.error_control as c_int), "CVodeSetSensErrCon")?;
        }
        self.sens = Some(start);
        if self.fast_newton {
            self.sens_nls = self.attach_fast_newton(Some(s0.len()))?;
        }
        Ok(())
    }

    /// The sensitivities at the time last returned, one vector per
    /// parameter; `None` without [`Cvode::set_sensitivities`].
    pub fn sensitivities(&mut self) -> Result<Option<Vec<Vec<f64>>>> {
        let Some(arr) = self.sens.as_ref() else { return Ok(None) };
        if self.data.cv_sens.is_none() {
            return Ok(None);
        }
        // Before the first step CVODES has no interpolant (its values at t0
        // are NaN): the array still holds the initial sensitivities.
        if self.stats().steps > 0 {
            let mut t = self.t;
            // SAFETY: mem and arr are live, arr holds Ns vectors of length n.
            check(Package::Cvode, unsafe { ffi::CVodeGetSens(self.mem.0, &mut t, arr.raw) }, "CVodeGetSens")?;
        }
        Ok(Some(arr.to_vecs()))
    }

    /// Puts CVODES' own staggered Newton solver back in place of the
    /// optimised one, with the state's ([`Cvode::use_sundials_newton`]):
    /// the optimised one shares the gamma of the last setup with the
    /// state's optimised Newton, which SUNDIALS' does not keep.
    pub(super) fn use_sundials_sens_newton(&mut self) -> Result<()> {
        if self.sens_nls.is_none() {
            return Ok(());
        }
        let count = self.sens.as_ref().map_or(0, VectorArray::count);
        // SAFETY: y and ctx are live.
        let raw = unsafe { ffi::SUNNonlinSol_NewtonSens(count as c_int, self.y.raw, self.ctx.raw) };
        let nls = NonlinSol(non_null(raw, "SUNNonlinSol_NewtonSens")?);
        // SAFETY: mem and nls are live; the optimised solver is dropped
        // only after CVODES has let go of it.
        check(Package::Cvode, unsafe { ffi::CVodeSetNonlinearSolverSensStg(self.mem.0, nls.0) }, "CVodeSetNonlinearSolverSensStg")?;
        self.sens_nls = Some(nls);
        Ok(())
    }
}
