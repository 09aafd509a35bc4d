//! The scheme linearised at a state, for the sensitivity equations
//! `ds_i/dt_hat = J s_i + df/dp_i` (docs/sensitivity.md, "What is
//! computed"): the two-field models' Jacobian `J`
//! kept as each interior face's five derivatives `[P, Q, U, F_L, F_R]`
//! (`fv/jacobian.rs`, the analytic Jacobian of docs/model.md §3) and the
//! two wall faces' entries, computed in the same pass over the faces as the
//! closed-form `df/dp` (`fv/param_derivatives.rs`). `J v` then follows from
//! the faces without a matrix: per interior face the change of its stress
//! `P (v_uR - v_uL) + Q (v_phiL + v_phiR)` and of its flux `U (v_uR -
//! v_uL) + F_L v_phiL + F_R v_phiR`, entering the cells on both sides as
//! the right-hand side's stress and flux do.

use crate::physics::lanes;
#[cfg(target_arch = "x86_64")]
use crate::physics::lanes::F4;

use super::{Discretisation, FACE_CHUNK};

/// `J` at a state, by faces ([`Discretisation::linearise`]); made once per
/// run ([`Linearisation::for_cells`]), refilled at each state without
/// allocating.
#[derive(Clone, Debug, Default)]
pub struct Linearisation {
    /// `[P, Q, U, F_L, F_R]` of interior face `f` at index `f` (1 ..= n - 1).
    pub(super) faces: [Vec<f64>; 5],
    /// The wall faces' entries `(row, column, value)`.
    walls: Vec<(usize, usize, f64)>,
}

impl Linearisation {
    /// Room for a discretisation of `n` cells: `n + 1` faces, and the wall
    /// faces' entries (at most 16: four columns of each field per face).
    pub fn for_cells(n: usize) -> Self {
        Linearisation { faces: std::array::from_fn(|_| vec![0.0; n + 1]), walls: Vec::with_capacity(16) }
    }

    /// Sized for `n` cells (already, where made by `for_cells(n)`), the
    /// wall entries emptied.
    pub(super) fn prepare(&mut self, n: usize) {
        for d in self.faces.iter_mut() {
            d.resize(n + 1, 0.0);
        }
        self.walls.clear();
    }

    /// Whether every kept derivative is finite.
    pub fn is_finite(&self) -> bool {
        self.faces.iter().all(|d| lanes::all_finite(d)) && self.walls.iter().all(|w| w.2.is_finite())
    }
}

impl Discretisation {
    /// Whether [`Discretisation::linearise`] applies: the two-field models
    /// (the one-field models' tridiagonal band is as cheap).
    pub fn linearises(&self) -> bool {
        self.len() == 2 * self.n
    }

    /// The wall faces' Jacobian entries into `lin`.
    pub(super) fn linearise_walls(&self, y: &[f64], lin: &mut Linearisation) {
        for f in [0, self.n] {
            self.add_face_entries(f, &self.face::<true>(y, f), &mut |r, c, v| lin.walls.push((r, c, v)));
        }
    }

    /// `out = base + J v` with the `J` of `lin`: the same entries as
    /// [`Discretisation::jacobian`], summed face by face (four faces at a
    /// time where the CPU has AVX2 and FMA).
    pub fn linearised_times_plus(&self, lin: &Linearisation, v: &[f64], base: &[f64], out: &mut [f64]) {
        let len = 2 * self.n;
        assert!(v.len() == len && base.len() == len && out.len() == len && lin.faces[0].len() == self.n + 1, "linearised_times_plus: the two-field models' vectors");
        #[cfg(target_arch = "x86_64")]
        if lanes::avx2_fma() {
            // SAFETY: the CPU has AVX2 and FMA (checked just above).
            unsafe { self.linearised_times_plus_avx2(lin, v, base, out) };
        } else {
            self.linearised_times_plus_any::<false>(lin, v, base, out);
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.linearised_times_plus_any::<false>(lin, v, base, out);
        for &(r, c, x) in &lin.walls {
            out[r] += x * v[c];
        }
    }

    /// [`Discretisation::linearised_times_plus`] one face at a time.
    #[cfg(test)]
    pub(super) fn linearised_times_plus_scalar(&self, lin: &Linearisation, v: &[f64], base: &[f64], out: &mut [f64]) {
        self.linearised_times_plus_any::<false>(lin, v, base, out);
        for &(r, c, x) in &lin.walls {
            out[r] += x * v[c];
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn linearised_times_plus_avx2(&self, lin: &Linearisation, v: &[f64], base: &[f64], out: &mut [f64]) {
        self.linearised_times_plus_any::<true>(lin, v, base, out)
    }

    /// The interior faces' part of [`Discretisation::linearised_times_plus`]
    /// by chunks of faces, as the right-hand side (slot 0 of a chunk's
    /// arrays the face above it, a wall's zero to start with): every
    /// cell's two rows written once.
    #[inline(always)]
    fn linearised_times_plus_any<const V: bool>(&self, lin: &Linearisation, v: &[f64], base: &[f64], out: &mut [f64]) {
        let n = self.n;
        let [p, q, u, fl, fr] = &lin.faces;
        let (mut ds, mut dflux) = ([0.0; FACE_CHUNK + 1], [0.0; FACE_CHUNK + 1]);
        let face = |f: usize| {
            let (a, b, c, e) = (v[2 * f - 2], v[2 * f - 1], v[2 * f], v[2 * f + 1]);
            let du = c - a;
            (p[f] * du + q[f] * (b + e), u[f] * du + fl[f] * b + fr[f] * e)
        };
        for f0 in (1..n).step_by(FACE_CHUNK) {
            let m = FACE_CHUNK.min(n - f0);
            let mut j = 0;
            #[cfg(target_arch = "x86_64")]
            while V && j + 4 <= m {
                let f = f0 + j;
                let (a, b) = F4::deinterleave(&v[2 * f - 2..2 * f + 6]);
                let (c, e) = F4::deinterleave(&v[2 * f..2 * f + 8]);
                let du = c - a;
                // (No closure around the loads: it would be compiled without AVX2.)
                (F4::load(&p[f..]) * du + F4::load(&q[f..]) * (b + e)).store(&mut ds[j + 1..]);
                (F4::load(&u[f..]) * du + F4::load(&fl[f..]) * b + F4::load(&fr[f..]) * e).store(&mut dflux[j + 1..]);
                j += 4;
            }
            for j in j..m {
                (ds[j + 1], dflux[j + 1]) = face(f0 + j);
            }
            // Cells f0 - 1 .. f0 + m - 2, each between slots j and j + 1.
            let mut j = 0;
            #[cfg(target_arch = "x86_64")]
            while V && j + 4 <= m {
                let (s0, s1) = (F4::load(&ds[j..]), F4::load(&ds[j + 1..]));
                let (g0, g1) = (F4::load(&dflux[j..]), F4::load(&dflux[j + 1..]));
                let k = 2 * (f0 - 1 + j);
                F4::interleave_add(s1 - s0, g0 - g1, &base[k..], &mut out[k..]);
                j += 4;
            }
            for j in j..m {
                let k = 2 * (f0 - 1 + j);
                out[k] = base[k] + (ds[j + 1] - ds[j]);
                out[k + 1] = base[k + 1] + (dflux[j] - dflux[j + 1]);
            }
            (ds[0], dflux[0]) = (ds[m], dflux[m]);
        }
        // The last cell, above the bottom wall (whose terms are in `walls`).
        out[2 * n - 2] = base[2 * n - 2] - ds[0];
        out[2 * n - 1] = base[2 * n - 1] + dflux[0];
    }
}
