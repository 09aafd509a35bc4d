//! The analytic Jacobian of the finite volumes (`df/dy` of the rates in
//! `fv.rs`, docs/model.md §3): each face's stress and segregation flux
//! differentiated with respect to the unknowns of its two cells, with the
//! derivatives of mu(I) (`rheology.rs`) and of the segregation flux
//! (`Discretisation::seg_flux`). Written into any matrix kind entry by
//! entry, or, into a column-major band store, each cell's two columns at
//! once; also as an entry stream (for Jacobian-vector products and tests)
//! and as the sparsity pattern of the stencil. The matrix is any
//! [`JacobianSink`]: the discretisation knows no solver's storage (the
//! integration layer adapts SUNDIALS' matrices, `solve::fill_jacobian`).

use crate::physics::lanes::Real;

use super::{Discretisation, Face, FaceInputs, FACE_CHUNK};

/// Where Jacobian contributions go: `J[row][col] += v` entry by entry (an
/// interior face's 4x4 block column by column). A column-major band store
/// may also offer its columns, which the two-field models then write whole
/// ([`Discretisation::band_entries`]).
pub trait JacobianSink {
    /// `J[row][col] += v`.
    fn add(&mut self, row: usize, col: usize, v: f64);

    /// `J[r0 + r][c0 + c] += block[c][r]`.
    fn add_block(&mut self, r0: usize, c0: usize, block: &[[f64; 4]; 4]) {
        for (c, col) in block.iter().enumerate() {
            for (r, &v) in col.iter().enumerate() {
                self.add(r0 + r, c0 + c, v);
            }
        }
    }

    /// `Some((upper, lower))` when the sink is a band store whose columns
    /// [`JacobianSink::column`] gives.
    fn band_widths(&self) -> Option<(usize, usize)> {
        None
    }

    /// Rows `j - upper ..= j + lower` of column `j` of a band store, in
    /// order, to be assigned at once (near the first and last columns the
    /// window includes storage outside the matrix, which nothing reads).
    /// Called only where [`JacobianSink::band_widths`] is `Some`.
    fn column(&mut self, _j: usize) -> &mut [f64] {
        unreachable!("column() of a sink that is not a band store")
    }
}

/// A [`JacobianSink`] that passes each entry to a closure.
struct Each<F>(F);

impl<F: FnMut(usize, usize, f64)> JacobianSink for Each<F> {
    fn add(&mut self, row: usize, col: usize, v: f64) {
        (self.0)(row, col, v)
    }
}

impl Discretisation {
    /// The analytic Jacobian `df/dy`, added into `sink` (which arrives
    /// zeroed, except a band store where
    /// [`Discretisation::jacobian_fills_band`]: then every band entry is
    /// assigned).
    pub fn jacobian(&self, y: &[f64], sink: &mut impl JacobianSink) {
        if self.jacobian_fills_band() && sink.band_widths() == Some((3, 3)) {
            self.band_entries_fast(y, sink)
        } else {
            self.entries_fast(y, sink)
        }
    }

    /// Whether [`Discretisation::jacobian`] assigns every entry of a band
    /// matrix (of bandwidths 3) before it adds the wall faces' terms, so
    /// that the matrix need not arrive zeroed: the two-field models
    /// ([`Discretisation::band_entries`]).
    pub fn jacobian_fills_band(&self) -> bool {
        self.len() == 2 * self.n && self.bandwidths() == (3, 3)
    }

    /// The two-field model's face derivatives at interior faces, from their
    /// inputs (as [`Discretisation::interior_values`]), scaled as they
    /// enter the rates: `[P, Q, U, F_L, F_R]` with `P = c_u dsigma/dg g_s`,
    /// `Q = c_u dsigma/dphi / 2`, `U = c_phi dF/dgammadot sign(g) g_s`,
    /// `F_L,R = c_phi dF/dphi_L,R` (`g = g_s (u_R - u_L)`, `phi_f` the
    /// mean), one face or four. The face's 4x4 block follows from them
    /// ([`Discretisation::interior_block`]).
    #[inline(always)]
    pub(super) fn interior_derivatives<T: Real>(&self, x: FaceInputs<T>) -> [T; 5] {
        let (cu, cphi, gs) = (T::splat(self.cu), T::splat(self.cphi), T::splat(self.gs));
        let g = gs * (x.ur - x.ul);
        let (_, dsg, dsp) = self.stress::<T, true>(g, T::splat(0.5) * (x.pl + x.pr), x.p, x.isq);
        let (_, dfg, dfl, dfr) = self.seg_flux::<T, true>(g.abs(), x.pl, x.pr, x.c1);
        [cu * (dsg * gs), cu * (dsp * T::splat(0.5)), cphi * ((dfg * g.sign()) * gs), cphi * dfl, cphi * dfr]
    }

    /// The Jacobian contributions of an interior face from its
    /// [`Discretisation::interior_derivatives`]: rows and columns
    /// `2f-2 .. 2f+1` (`u_L, phi_L, u_R, phi_R`), column by column
    /// (`block[c][r]`). sigma and F enter cell f-1 (rows 2f-2, 2f-1) with
    /// +, cell f with -; d(sigma)/d(u_L, phi_L, u_R, phi_R) is
    /// `(-P, Q, P, Q) / c_u` and dF/d(...) is `(-U, F_L, U, F_R) / c_phi`.
    #[inline(always)]
    fn interior_block(&self, [p, q, u, fl, fr]: [f64; 5]) -> [[f64; 4]; 4] {
        [[-p, u, p, -u], [q, -fl, -q, fl], [p, -u, -p, u], [q, -fr, -q, fr]]
    }

    /// The analytic Jacobian as a stream of `(row, column, value)`
    /// contributions to be summed (an entry may come more than once, from
    /// the two faces of a cell); no SUNDIALS matrix needed.
    pub fn jacobian_entries(&self, y: &[f64], add: &mut impl FnMut(usize, usize, f64)) {
        self.entries_fast(y, &mut Each(add));
    }

    /// The interior faces' [`Discretisation::interior_derivatives`] of faces
    /// `f0 .. f0 + m` into `d[k][j + 1]` (`d[k][0]` is left for the face
    /// above), four faces at a time with `V` (x86-64 with AVX2 and FMA).
    #[inline(always)]
    fn chunk_derivatives<const V: bool>(&self, y: &[f64], f0: usize, m: usize, d: &mut [[f64; FACE_CHUNK + 1]; 5]) {
        let mut j = 0;
        #[cfg(target_arch = "x86_64")]
        while V && j + 4 <= m {
            let v = self.interior_derivatives(self.face_inputs4(y, f0 + j));
            for k in 0..5 {
                v[k].store(&mut d[k][j + 1..]);
            }
            j += 4;
        }
        for j in j..m {
            let v = self.interior_derivatives(self.face_inputs(y, f0 + j));
            for k in 0..5 {
                d[k][j + 1] = v[k];
            }
        }
    }

    /// Every face's contributions into `sink`: in the two-field models the
    /// interior faces as 4x4 blocks, the wall faces (and the one-field
    /// models' faces) entry by entry.
    #[inline(always)]
    pub(super) fn entries<const V: bool>(&self, y: &[f64], sink: &mut impl JacobianSink) {
        if self.len() == 2 * self.n {
            for f in [0, self.n] {
                self.add_face_entries(f, &self.face::<true>(y, f), &mut |r, c, v| sink.add(r, c, v));
            }
            // A chunk of faces at a time, as in rhs(): the face derivatives
            // (four faces at a time where the CPU has AVX2 and FMA, one
            // array per derivative), then the blocks and their sums into
            // the matrix.
            let mut d = [[0.0; FACE_CHUNK + 1]; 5];
            for f0 in (1..self.n).step_by(FACE_CHUNK) {
                let m = FACE_CHUNK.min(self.n - f0);
                self.chunk_derivatives::<V>(y, f0, m, &mut d);
                for j in 0..m {
                    let f = f0 + j;
                    sink.add_block(2 * f - 2, 2 * f - 2, &self.interior_block(std::array::from_fn(|k| d[k][j + 1])));
                }
            }
            return;
        }
        for f in 0..=self.n {
            self.add_face_entries(f, &self.face::<true>(y, f), &mut |r, c, v| sink.add(r, c, v));
        }
    }

    /// The two-field Jacobian into a band matrix of bandwidths 3 (whatever
    /// it held: every band entry is assigned before the walls' terms are
    /// added): the entries of [`Discretisation::entries`] with the same sums, but
    /// each cell's two columns written once, from the derivatives of the
    /// faces above (`A`, face i) and below (`B`, face i + 1) it (zeros for
    /// a wall face), instead of adding two 4x4 blocks into them; then the
    /// wall faces' entries added. An entry is a sum of at most two terms
    /// (one interior face's and a wall's, or two interior faces'), so the
    /// order does not change it.
    #[inline(always)]
    pub(super) fn band_entries<const V: bool>(&self, y: &[f64], band: &mut impl JacobianSink) {
        self.band_columns_any::<V>(y, band, 0, self.n);
        self.band_walls(y, band);
    }

    /// [`Discretisation::band_entries`]' columns of cells `c0 .. c1` (both
    /// columns of each), without the wall faces' terms: a face's
    /// derivatives do not depend on which chunk or lane computed them, so
    /// any split of the cells gives the same bits.
    #[inline(always)]
    pub(super) fn band_columns_any<const V: bool>(&self, y: &[f64], band: &mut impl JacobianSink, c0: usize, c1: usize) {
        let n = self.n;
        // Slot 0: the face above the chunk (face 0, a wall, to start with: zeros).
        let mut d = [[0.0; FACE_CHUNK + 1]; 5];
        if c0 > 0 {
            let v = self.interior_derivatives(self.face_inputs(y, c0));
            for k in 0..5 {
                d[k][0] = v[k];
            }
        }
        // The interior faces below cells c0 .. c1 - 1: c0 + 1 ..= min(c1, n - 1).
        let end = c1.min(n - 1) + 1;
        for f0 in (c0 + 1..end).step_by(FACE_CHUNK) {
            let m = FACE_CHUNK.min(end - f0);
            self.chunk_derivatives::<V>(y, f0, m, &mut d);
            // Cells f0 - 1 .. f0 + m - 2.
            Self::band_columns(band, f0 - 1, m, &d, false);
            for k in 0..5 {
                d[k][0] = d[k][m];
            }
        }
        if c1 == n {
            // The last cell, between face n - 1 (or the plate) and the bottom.
            Self::band_columns(band, n - 1, 1, &d, true);
        }
    }

    /// The wall faces' terms of the two-field band Jacobian, added once
    /// every column is written ([`Discretisation::band_columns_of`]).
    pub fn band_walls(&self, y: &[f64], band: &mut impl JacobianSink) {
        for f in [0, self.n] {
            self.add_face_entries(f, &self.face::<true>(y, f), &mut |r, c, v| band.add(r, c, v));
        }
    }

    /// [`Discretisation::band_entries`]' columns of cells `i0 .. i0 + m`,
    /// cell `i0 + j` between the faces in slots `j` and `j + 1` of `d` (the
    /// slot past the last face is the bottom wall when `last`). A method,
    /// not a closure, so that it is inlined into the AVX2 build.
    #[inline(always)]
    fn band_columns(band: &mut impl JacobianSink, i0: usize, m: usize, d: &[[f64; FACE_CHUNK + 1]; 5], last: bool) {
        for j in 0..m {
            let below = |k: usize| if last && j + 1 == m { 0.0 } else { d[k][j + 1] };
            let (pa, qa, ua, fra) = (d[0][j], d[1][j], d[2][j], d[4][j]);
            let (pb, qb, ub, flb) = (below(0), below(1), below(2), below(3));
            let i = i0 + j;
            // Column u_i, rows 2i-3 .. 2i+3; column phi_i, rows 2i-2 .. 2i+4.
            band.column(2 * i).copy_from_slice(&[0.0, pa, -ua, -pa + -pb, ua + ub, pb, -ub]);
            band.column(2 * i + 1).copy_from_slice(&[qa, -fra, -qa + qb, fra + -flb, -qb, flb, 0.0]);
        }
    }

    /// The Jacobian contributions of face `f` to the cells on both sides.
    #[inline(always)]
    pub(super) fn add_face_entries(&self, f: usize, fc: &Face, add: &mut impl FnMut(usize, usize, f64)) {
        let mut apply = |cell: usize, sign: f64| {
            if let Some(row) = self.iu(cell) {
                for &(col, v) in &fc.ds[..fc.ns] {
                    add(row, col, sign * self.cu * v);
                }
            }
            if let Some(row) = self.iphi(cell) {
                for &(col, v) in &fc.df[..fc.nf] {
                    add(row, col, -sign * self.cphi * v);
                }
            }
        };
        if let Some(i) = f.checked_sub(1) {
            apply(i, 1.0);
        }
        if f < self.n {
            apply(f, -1.0);
        }
    }

    /// The Jacobian–vector product `jv = (df/dy)(y) v`.
    pub fn jacobian_times(&self, y: &[f64], v: &[f64], jv: &mut [f64]) {
        jv.fill(0.0);
        self.jacobian_entries(y, &mut |row, col, val| jv[row] += val * v[col]);
    }

    /// The (row, column) entries the stencil can fill, for a sparse pattern.
    pub fn stencil(&self) -> Vec<(usize, usize)> {
        let vars = |i: usize| [self.iu(i), self.iphi(i)].into_iter().flatten();
        let mut e = Vec::new();
        for i in 0..self.n {
            for j in i.saturating_sub(1)..=(i + 1).min(self.n - 1) {
                for r in vars(i) {
                    for c in vars(j) {
                        e.push((r, c));
                    }
                }
            }
        }
        e
    }
}
