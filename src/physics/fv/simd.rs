//! The instruction-set variants of the face loops. Each loop — the
//! right-hand side (`fv.rs`), the Jacobian as an entry stream and into a
//! band store (`fv/jacobian.rs`) — is written once, generic over
//! `const V: bool`: with `V` its interior faces go four at a time in AVX2
//! registers (`lanes::F4`), with the same IEEE operations per face as the
//! scalar path, so both give the same bits. Here each loop is compiled a
//! second time with AVX2 and FMA enabled, and a dispatcher picks that build
//! where the CPU has both (`lanes::avx2_fma`, checked once).
//! `scripts/vectorised.sh` checks that the AVX2 builds are four-wide.

#[cfg(target_arch = "x86_64")]
use crate::physics::lanes;

use super::{Discretisation, JacobianSink};

impl Discretisation {
    /// `out[j] = ∂f/∂p` at `y` for each `(j, p)` of `which`, the parameters
    /// whose derivative is in closed form (`fv/param_derivatives.rs`,
    /// docs/sensitivity.md): one pass over the faces for all of them; the
    /// other vectors of `out` are not touched.
    pub fn df_dp_closed(&self, y: &[f64], which: &[(usize, super::ClosedForm)], out: &mut [Vec<f64>]) {
        #[cfg(target_arch = "x86_64")]
        if lanes::avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { self.df_dp_closed_avx2(y, which, out, None) };
        }
        self.df_dp_closed_any::<false>(y, which, out, None)
    }

    /// [`Discretisation::df_dp_closed`] and, in the same pass over the
    /// faces, the linearisation `J` at `y` (`fv/linearised.rs`): the
    /// two-field models only ([`Discretisation::linearises`]).
    pub fn linearise(&self, y: &[f64], which: &[(usize, super::ClosedForm)], out: &mut [Vec<f64>], lin: &mut super::Linearisation) {
        assert!(self.linearises(), "linearise: the two-field models");
        lin.prepare(self.n);
        #[cfg(target_arch = "x86_64")]
        if lanes::avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            unsafe { self.df_dp_closed_avx2(y, which, out, Some(&mut lin.faces)) };
            return self.linearise_walls(y, lin);
        }
        self.df_dp_closed_any::<false>(y, which, out, Some(&mut lin.faces));
        self.linearise_walls(y, lin)
    }

    /// [`Discretisation::df_dp_closed`] compiled for AVX2 (as `rhs_avx2`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn df_dp_closed_avx2(&self, y: &[f64], which: &[(usize, super::ClosedForm)], out: &mut [Vec<f64>], faces: Option<&mut [Vec<f64>; 5]>) {
        self.df_dp_closed_any::<true>(y, which, out, faces)
    }

    /// The right-hand side `ydot = f(y)`.
    pub fn rhs(&self, y: &[f64], ydot: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if lanes::avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { self.rhs_avx2(y, ydot) };
        }
        self.rhs_any::<false>(y, ydot)
    }

    /// [`Discretisation::rhs`] compiled for AVX2, four interior faces at a
    /// time in its registers (`lanes::F4`): the same operations per face.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn rhs_avx2(&self, y: &[f64], ydot: &mut [f64]) {
        self.rhs_any::<true>(y, ydot)
    }

    /// The two-field models' rates of cells `cells` into `out` (two per
    /// cell): `rhs`'s values for those cells, the same bits, so that a
    /// caller may compute the cells in parts (on two threads, say).
    pub fn rhs_cells(&self, y: &[f64], out: &mut [f64], cells: std::ops::Range<usize>) {
        assert!(self.len() == 2 * self.n && cells.end <= self.n && out.len() == 2 * cells.len(), "rhs_cells: the two-field models' cells");
        #[cfg(target_arch = "x86_64")]
        if lanes::avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { self.rhs_cells_avx2(y, out, cells.start, cells.end) };
        }
        self.rhs_cells_any::<false>(y, out, cells.start, cells.end)
    }

    /// [`Discretisation::rhs_cells`] compiled for AVX2 (as `rhs_avx2`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn rhs_cells_avx2(&self, y: &[f64], out: &mut [f64], c0: usize, c1: usize) {
        self.rhs_cells_any::<true>(y, out, c0, c1)
    }

    /// [`Discretisation::entries`], compiled for AVX2 where the CPU has it.
    pub(super) fn entries_fast(&self, y: &[f64], sink: &mut impl JacobianSink) {
        #[cfg(target_arch = "x86_64")]
        if lanes::avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { self.entries_avx2(y, sink) };
        }
        self.entries::<false>(y, sink)
    }

    /// [`Discretisation::entries`] compiled for AVX2 (as `rhs_avx2`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn entries_avx2(&self, y: &[f64], sink: &mut impl JacobianSink) {
        self.entries::<true>(y, sink)
    }

    /// [`Discretisation::band_entries`], compiled for AVX2 where the CPU has it.
    pub(super) fn band_entries_fast(&self, y: &[f64], band: &mut impl JacobianSink) {
        #[cfg(target_arch = "x86_64")]
        if lanes::avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { self.band_entries_avx2(y, band) };
        }
        self.band_entries::<false>(y, band)
    }

    /// The band Jacobian's columns of cells `cells` (both columns of each)
    /// where [`Discretisation::jacobian_fills_band`], without the wall
    /// faces' terms ([`Discretisation::band_walls`], to be added after
    /// every column is written): a part of `jacobian`'s band, the same
    /// bits, so that a caller may fill the columns in parts.
    pub fn band_columns_of(&self, y: &[f64], band: &mut impl JacobianSink, cells: std::ops::Range<usize>) {
        assert!(self.jacobian_fills_band() && band.band_widths() == Some((3, 3)) && cells.end <= self.n, "band_columns_of: the two-field band");
        #[cfg(target_arch = "x86_64")]
        if lanes::avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            return unsafe { self.band_columns_avx2(y, band, cells.start, cells.end) };
        }
        self.band_columns_any::<false>(y, band, cells.start, cells.end)
    }

    /// [`Discretisation::band_columns_of`] compiled for AVX2 (as `rhs_avx2`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn band_columns_avx2(&self, y: &[f64], band: &mut impl JacobianSink, c0: usize, c1: usize) {
        self.band_columns_any::<true>(y, band, c0, c1)
    }

    /// [`Discretisation::band_entries`] compiled for AVX2 (as `rhs_avx2`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn band_entries_avx2(&self, y: &[f64], band: &mut impl JacobianSink) {
        self.band_entries::<true>(y, band)
    }
}
