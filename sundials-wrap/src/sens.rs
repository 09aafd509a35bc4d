//! Forward sensitivities, `s_i = dy/dp_i`, as CVODES and IDAS integrate
//! them beside the state: what the two share. The caller gives the
//! sensitivity equations' right-hand side (CVODES: `s_i' = J s_i +
//! df/dp_i`) or residual (IDAS: `M s_i' - J s_i - df/dp_i`) for all
//! parameters at once, the initial sensitivities and each parameter's
//! scale `pbar_i`, which sets the sensitivities' error weights (SUNDIALS'
//! estimated tolerances: the state's, scaled by `1 / pbar_i`). Every
//! array of vectors handed to SUNDIALS is a [`VectorArray`], freed here.

use crate::callback::CallbackResult;
use crate::error::{non_null, Error, Result};
use crate::ffi;
use crate::nvector::{slice, slice_mut, NVector};

/// CVODES' sensitivity right-hand side: `(t, y, y', s, s')` with `s[i]`
/// the sensitivity to parameter `i` and `s'[i]` to be written.
pub type CvSensFn = dyn FnMut(f64, &[f64], &[f64], &[&[f64]], &mut [&mut [f64]]) -> CallbackResult;
/// IDAS' sensitivity residual: `(t, y, y', F, s, s', r)`, `r[i]` to be
/// written (`F` is the state's residual at `(t, y, y')`).
pub type IdaSensFn = dyn FnMut(f64, &[f64], &[f64], &[f64], &[&[f64]], &[&[f64]], &mut [&mut [f64]]) -> CallbackResult;

/// How the sensitivities are integrated.
#[derive(Clone, Debug, PartialEq)]
pub struct SensSettings {
    /// Each parameter's scale (its value, or a typical magnitude where it
    /// is zero): the sensitivities' error weights are the state's for
    /// `pbar_i s_i`.
    pub pbar: Vec<f64>,
    /// Whether the sensitivities take part in the local error test (on by
    /// default: their accuracy is then the state's, not only the state's).
    pub error_control: bool,
}

impl SensSettings {
    pub fn new(pbar: Vec<f64>) -> Self {
        SensSettings { pbar, error_control: true }
    }

    /// Checks the settings against `count` parameters.
    pub(crate) fn check(&self, count: usize) -> Result<()> {
        if count == 0 {
            return Err(Error::Invalid("a sensitivity run needs at least one parameter".into()));
        }
        if self.pbar.len() != count {
            return Err(Error::Invalid(format!("{} parameter scales for {count} sensitivities", self.pbar.len())));
        }
        if let Some(p) = self.pbar.iter().find(|p| !(p.is_finite() && **p != 0.0)) {
            return Err(Error::Invalid(format!("a parameter scale must be finite and nonzero, got {p}")));
        }
        Ok(())
    }
}

/// An owned array of serial vectors (`N_VCloneVectorArray` of a template),
/// freed with `N_VDestroyVectorArray`.
pub(crate) struct VectorArray {
    pub(crate) raw: *mut ffi::N_Vector,
    count: usize,
    len: usize,
}

impl VectorArray {
    /// `values.len()` vectors like `template` (its kernels), holding `values`.
    pub(crate) fn new(template: &NVector, len: usize, values: &[Vec<f64>]) -> Result<Self> {
        if let Some(v) = values.iter().find(|v| v.len() != len) {
            return Err(Error::Invalid(format!("a sensitivity vector has {} components, the system {len}", v.len())));
        }
        // SAFETY: template is a live vector.
        let raw = unsafe { ffi::N_VCloneVectorArray(values.len() as _, template.raw) };
        let mut a = VectorArray { raw: non_null(raw, "N_VCloneVectorArray")?, count: values.len(), len };
        for (k, v) in values.iter().enumerate() {
            a.slice_mut(k).copy_from_slice(v);
        }
        Ok(a)
    }

    /// Vector `k`'s values.
    pub(crate) fn slice(&self, k: usize) -> &[f64] {
        // SAFETY: raw holds `count` live vectors of `len` doubles.
        unsafe { slice(*self.raw.add(k), self.len) }
    }

    fn slice_mut(&mut self, k: usize) -> &mut [f64] {
        // SAFETY: as slice, with exclusive access through &mut self.
        unsafe { slice_mut(*self.raw.add(k), self.len) }
    }

    /// Every vector's values.
    pub(crate) fn to_vecs(&self) -> Vec<Vec<f64>> {
        (0..self.count).map(|k| self.slice(k).to_vec()).collect()
    }
}

impl Drop for VectorArray {
    fn drop(&mut self) {
        // SAFETY: made by N_VCloneVectorArray with `count` vectors.
        unsafe { ffi::N_VDestroyVectorArray(self.raw, self.count as _) }
    }
}

/// Slice views of an array of `count` serial vectors SUNDIALS passes to a
/// callback.
///
/// # Safety
/// `vs` holds `count` live serial vectors of length `len`, not aliased
/// mutably during the call.
pub(crate) unsafe fn views<'a>(vs: *mut ffi::N_Vector, count: usize, len: usize) -> Vec<&'a [f64]> {
    (0..count).map(|k| slice(*vs.add(k), len)).collect()
}

/// # Safety
/// As [`views`], and no other view of these vectors may be alive.
pub(crate) unsafe fn views_mut<'a>(vs: *mut ffi::N_Vector, count: usize, len: usize) -> Vec<&'a mut [f64]> {
    (0..count).map(|k| slice_mut(*vs.add(k), len)).collect()
}
