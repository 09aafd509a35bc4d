//! Forward sensitivities, `s_i = dy/dp_i`, as CVODES and IDAS integrate
//! them beside the state: what the two share. The caller gives the
//! sensitivity equations' right-hand side (CVODES: `s_i' = J s_i +
//! df/dp_i`) or residual (IDAS: `M s_i' - J s_i - df/dp_i`) for all
//! parameters at once, the initial sensitivities and each parameter's
//! scale `pbar_i`, which sets the sensitivities' error weights (SUNDIALS'
//! estimated tolerances: the state's, scaled by `1 / pbar_i`). Every
//! array of vectors handed to SUNDIALS is a [`VectorArray`], freed here.
//! [`SensRhs`] forms that right-hand side from a [`Parametric`] system:
//! its analytic Jacobian (kept by the system in a form of its own where it
//! can, [`Parametric::linearise`], else in a band array applied by
//! diagonals) and its `df/dp`. With BDF and the band solver, the staggered
//! corrector's Newton iterations are sundials-wrap's (`gs_fast_newton_sens`,
//! attached by `Cvode::set_sensitivities`).

use crate::callback::CallbackResult;
use crate::error::{non_null, Error, Result};
use crate::ffi;
use crate::nvector::{slice, slice_mut, NVector};
use crate::stepper::{BandJacobian, Parametric};
use std::rc::Rc;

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

    /// The number of vectors.
    pub(crate) fn count(&self) -> usize {
        self.count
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

/// Slice views of the arrays of serial vectors SUNDIALS passes to a
/// sensitivity callback, in buffers kept between calls so that a call
/// allocates nothing: filled for the call, emptied after it (also when it
/// unwinds), so that no view outlives the vectors it shows.
#[derive(Default)]
pub(crate) struct SensViews {
    first: Vec<&'static [f64]>,
    second: Vec<&'static [f64]>,
    out: Vec<&'static mut [f64]>,
}

impl SensViews {
    /// Runs `call` with views of `first` and `second` (`count` vectors of
    /// length `len` each; `second` may be null, then its views are empty)
    /// and mutable views of `out`.
    ///
    /// # Safety
    /// Each non-null array holds `count` live serial vectors of length
    /// `len`, alive for the call; those of `out` are distinct from the
    /// others and not otherwise accessed during it.
    pub(crate) unsafe fn with<R>(
        &mut self,
        first: *mut ffi::N_Vector,
        second: *mut ffi::N_Vector,
        out: *mut ffi::N_Vector,
        (count, len): (usize, usize),
        call: impl FnOnce(&[&[f64]], &[&[f64]], &mut [&mut [f64]]) -> R,
    ) -> R {
        /// Empties the buffers when the call returns or unwinds.
        struct Emptied<'a>(&'a mut SensViews);
        impl Drop for Emptied<'_> {
            fn drop(&mut self) {
                self.0.first.clear();
                self.0.second.clear();
                self.0.out.clear();
            }
        }
        let v = Emptied(self);
        v.0.first.extend((0..count).map(|k| slice(*first.add(k), len)));
        if !second.is_null() {
            v.0.second.extend((0..count).map(|k| slice(*second.add(k), len)));
        }
        v.0.out.extend((0..count).map(|k| slice_mut(*out.add(k), len)));
        let SensViews { first, second, out } = &mut *v.0;
        call(first, second, out)
    }
}

/// The sensitivity equations' right-hand side `J s_i + df/dp_i` for all
/// parameters: `J` (the system's analytic one, kept by the system where it
/// can [`Parametric::linearise`], else in a band array) and every
/// `df/dp_i` are formed once per `(t, y)` and kept, since the staggered
/// corrector evaluates it at the accepted state for each of its iterations.
pub(crate) struct SensRhs {
    system: Rc<dyn Parametric>,
    band: BandJacobian,
    /// `J` by diagonals, for the products (contiguous, vectorised loops).
    diagonals: Diagonals,
    dfdp: Vec<Vec<f64>>,
    /// The `(t, y)` that `J` and `df/dp` were formed at (`valid` false
    /// before the first and after a failed one).
    at: (f64, Vec<f64>, bool),
    /// Whether the system keeps `J` itself ([`Parametric::linearise`]);
    /// else `J` is in `diagonals`.
    linearised: bool,
}

impl SensRhs {
    pub(crate) fn new(system: Rc<dyn Parametric>) -> Self {
        let (n, p) = (system.len(), system.parameters());
        let band = BandJacobian::new(&*system);
        SensRhs { diagonals: Diagonals::new(&band), band, dfdp: vec![vec![0.0; n]; p], at: (0.0, vec![0.0; n], false), linearised: false, system }
    }

    /// `J` and `df/dp` at `(t, y)`, unless they are kept from the last call.
    fn prepare(&mut self, t: f64, y: &[f64]) -> CallbackResult {
        if self.at.2 && self.at.0 == t && self.at.1.as_slice() == y {
            return Ok(());
        }
        self.at.2 = false;
        self.linearised = self.system.linearise(t, y, &mut self.dfdp)?;
        if !self.linearised {
            self.band.fill(&*self.system, t, y)?;
            self.diagonals.load(&self.band);
            self.system.df_dp(t, y, &mut self.dfdp)?;
        }
        self.at.0 = t;
        self.at.1.copy_from_slice(y);
        self.at.2 = true;
        Ok(())
    }

    /// `out[i] = J s[i] + df/dp_i`.
    pub(crate) fn rhs(&mut self, t: f64, y: &[f64], s: &[&[f64]], out: &mut [&mut [f64]]) -> CallbackResult {
        self.prepare(t, y)?;
        for ((si, oi), di) in s.iter().zip(out.iter_mut()).zip(&self.dfdp) {
            if self.linearised {
                self.system.linearised_times_plus(si, di, oi);
            } else {
                oi.copy_from_slice(di);
                self.diagonals.times_add(si, oi);
            }
        }
        Ok(())
    }
}


/// A band array by diagonals, padded so that filling it has no branches:
/// row `k` (of `w = upper + lower + 1`, length `n + w`) holds `J[i][i +
/// upper - k]` at `i + upper` (the entries of column `j` at `j + k`).
struct Diagonals {
    n: usize,
    upper: usize,
    w: usize,
    data: Vec<f64>,
}

impl Diagonals {
    fn new(band: &BandJacobian) -> Self {
        let w = band.upper + band.lower + 1;
        Diagonals { n: band.n, upper: band.upper, w, data: vec![0.0; w * (band.n + w)] }
    }

    /// The diagonals of `band`: diagonal `k` is entry `k` of every column
    /// (a transpose, one contiguous row written at a time).
    fn load(&mut self, band: &BandJacobian) {
        let (n, w, stride) = (self.n, self.w, self.n + self.w);
        for (k, row) in self.data.chunks_exact_mut(stride).enumerate() {
            for (d, col) in row[k..k + n].iter_mut().zip(band.data.chunks_exact(w)) {
                *d = col[k];
            }
        }
    }

    /// `out += J v`, a contiguous loop per diagonal; with fused
    /// multiply-adds, four rows at a time, where the CPU has AVX2 and FMA.
    fn times_add(&self, v: &[f64], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { self.times_add_fma(v, out) };
        }
        self.times_add_any::<false>(v, out)
    }

    /// [`Diagonals::times_add`] compiled for AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn times_add_fma(&self, v: &[f64], out: &mut [f64]) {
        self.times_add_any::<true>(v, out)
    }

    #[inline(always)]
    fn times_add_any<const FMA: bool>(&self, v: &[f64], out: &mut [f64]) {
        let (n, upper, stride) = (self.n, self.upper, self.n + self.w);
        for (k, row) in self.data.chunks_exact(stride).enumerate() {
            // Row i meets column i + upper - k: both within 0 .. n.
            let lo = k.saturating_sub(upper);
            let hi = (n + k).saturating_sub(upper).min(n);
            if lo >= hi {
                continue;
            }
            let vs = &v[lo + upper - k..hi + upper - k];
            for ((o, a), x) in out[lo..hi].iter_mut().zip(&row[lo + upper..hi + upper]).zip(vs) {
                *o = if FMA { a.mul_add(*x, *o) } else { *o + a * x };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matrix::JacMatrix;
    use crate::stepper::System;

    /// `f = A y` with an unsymmetric band of `upper` diagonals above and
    /// `lower` below, `A[i][j] = 1 + 0.1 i + 0.37 j`.
    struct Banded {
        n: usize,
        upper: usize,
        lower: usize,
    }

    impl Banded {
        fn inside(&self, i: usize, j: usize) -> bool {
            j + self.lower >= i && j <= i + self.upper
        }
    }

    impl System for Banded {
        fn len(&self) -> usize {
            self.n
        }
        fn rhs(&self, _t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
            for i in 0..self.n {
                ydot[i] = (0..self.n).filter(|&j| self.inside(i, j)).map(|j| (1.0 + 0.1 * i as f64 + 0.37 * j as f64) * y[j]).sum();
            }
            Ok(())
        }
        fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut JacMatrix) -> CallbackResult {
            for i in 0..self.n {
                for j in (0..self.n).filter(|&j| self.inside(i, j)) {
                    jac.set(i, j, 1.0 + 0.1 * i as f64 + 0.37 * j as f64);
                }
            }
            Ok(())
        }
        fn bandwidths(&self) -> (usize, usize) {
            (self.upper, self.lower)
        }
        fn stencil(&self) -> Vec<(usize, usize)> {
            (0..self.n).flat_map(|i| (0..self.n).filter(move |&j| self.inside(i, j)).map(move |j| (i, j))).collect()
        }
    }

    /// The sensitivities' diagonals add `A v` for unsymmetric bands, also
    /// where the band is wider than the matrix.
    #[test]
    fn the_diagonals_product_is_the_jacobians() {
        for (n, upper, lower) in [(11, 2, 1), (9, 3, 3), (3, 3, 3), (5, 0, 2)] {
            let p = Banded { n, upper, lower };
            let mut band = BandJacobian::new(&p);
            band.fill(&p, 0.0, &vec![0.0; n]).unwrap();
            let mut d = Diagonals::new(&band);
            d.load(&band);
            let v: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 0.1).collect();
            let mut got: Vec<f64> = (0..n).map(|i| i as f64).collect();
            d.times_add(&v, &mut got);
            let mut want = vec![0.0; n];
            p.rhs(0.0, &v, &mut want).unwrap();
            for i in 0..n {
                let w = want[i] + i as f64;
                assert!((got[i] - w).abs() <= 1e-13 * w.abs().max(1.0), "n {n} ({upper}, {lower}), row {i}: {} against {w}", got[i]);
            }
        }
    }
}
