//! SUNDIALS matrices (dense, band, sparse CSC) and [`JacMatrix`], the view a
//! Jacobian callback writes into, the same for every matrix kind, so a model
//! fills its stencil once and works with any direct linear solver.

use crate::context::Context;
use crate::error::{non_null, Error, Result};
use crate::ffi;

/// An owned SUNMatrix, freed with `SUNMatDestroy`.
pub(crate) struct Matrix {
    pub(crate) raw: ffi::SUNMatrix,
}

impl Matrix {
    pub(crate) fn dense(ctx: &Context, n: usize) -> Result<Self> {
        // SAFETY: plain constructor.
        let raw = unsafe { ffi::SUNDenseMatrix(n as _, n as _, ctx.raw) };
        Ok(Matrix { raw: non_null(raw, "SUNDenseMatrix")? })
    }

    pub(crate) fn band(ctx: &Context, n: usize, upper: usize, lower: usize) -> Result<Self> {
        // SAFETY: plain constructor; SUNDIALS 6 stores upper+lower extra
        // super-diagonals for the LU fill-in.
        Self::band_from(ctx, n, upper, lower, "SUNBandMatrix", || unsafe { ffi::SUNBandMatrix(n as _, upper as _, lower as _, ctx.raw) })
    }

    /// A band matrix with no fill-in room (stored upper bandwidth =
    /// `upper`): a saved Jacobian, which is never factored.
    pub(crate) fn band_without_fill(ctx: &Context, n: usize, upper: usize, lower: usize) -> Result<Self> {
        // SAFETY: plain constructor.
        Self::band_from(ctx, n, upper, lower, "SUNBandMatrixStorage", || unsafe {
            ffi::SUNBandMatrixStorage(n as _, upper as _, lower as _, upper as _, ctx.raw)
        })
    }

    /// Checks the widths, makes the matrix with `make` and, with the
    /// context's optimised kernels, installs the optimised zero, copy,
    /// scale-add-identity and clone (csrc/band_matrix.c).
    fn band_from(
        ctx: &Context,
        n: usize,
        upper: usize,
        lower: usize,
        name: &'static str,
        make: impl FnOnce() -> ffi::SUNMatrix,
    ) -> Result<Self> {
        if upper >= n.max(1) || lower >= n.max(1) {
            return Err(Error::Invalid(format!("band widths upper {upper}, lower {lower} must be < n = {n}")));
        }
        let raw = non_null(make(), name)?;
        if ctx.optimised() {
            // SAFETY: a live band matrix.
            unsafe { crate::fast::band_matrix(raw) };
        }
        Ok(Matrix { raw })
    }

    pub(crate) fn sparse(ctx: &Context, p: &SparsePattern) -> Result<Self> {
        // SAFETY: plain constructor.
        let raw = unsafe {
            ffi::SUNSparseMatrix(p.n as _, p.n as _, p.nnz() as _, ffi::CSC_MAT as _, ctx.raw)
        };
        let m = Matrix { raw: non_null(raw, "SUNSparseMatrix")? };
        // SAFETY: the matrix was just made with this pattern's n and nnz.
        unsafe { p.write_into(m.raw) };
        Ok(m)
    }
}

impl Drop for Matrix {
    fn drop(&mut self) {
        // SAFETY: made by one of the constructors above; freed once.
        unsafe { ffi::SUNMatDestroy(self.raw) }
    }
}

/// A square compressed-sparse-column pattern with every diagonal entry
/// stored: SUNDIALS 6.4 forms `I - gamma J` in place only when the whole
/// diagonal is in the pattern (otherwise it reallocates, in O(N^2)).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SparsePattern {
    n: usize,
    colptr: Vec<ffi::sunindextype>,
    rowval: Vec<ffi::sunindextype>,
}

impl SparsePattern {
    /// Builds the pattern from `(row, column)` entries (any order, repeats
    /// allowed); the diagonal is added.
    pub fn from_entries(n: usize, entries: impl IntoIterator<Item = (usize, usize)>) -> Result<Self> {
        let mut cols: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
        for (i, j) in entries {
            if i >= n || j >= n {
                return Err(Error::Invalid(format!("entry ({i}, {j}) outside a {n}x{n} pattern")));
            }
            cols[j].push(i);
        }
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::new();
        colptr.push(0);
        for mut c in cols {
            c.sort_unstable();
            c.dedup();
            rowval.extend(c.iter().map(|&i| i as ffi::sunindextype));
            colptr.push(rowval.len() as ffi::sunindextype);
        }
        Ok(SparsePattern { n, colptr, rowval })
    }

    /// The pattern of a banded matrix (rows `j - upper ..= j + lower` in column `j`).
    pub fn banded(n: usize, upper: usize, lower: usize) -> Self {
        let entries = (0..n).flat_map(move |j| {
            (j.saturating_sub(upper)..=(j + lower).min(n.saturating_sub(1))).map(move |i| (i, j))
        });
        Self::from_entries(n, entries).expect("banded entries are in range")
    }

    pub fn n(&self) -> usize {
        self.n
    }
    pub fn nnz(&self) -> usize {
        self.rowval.len()
    }
    /// The half-bandwidths `(upper, lower)` the pattern spans.
    pub fn bandwidths(&self) -> (usize, usize) {
        let (mut upper, mut lower) = (0, 0);
        for j in 0..self.n {
            for &i in &self.rowval[self.colptr[j] as usize..self.colptr[j + 1] as usize] {
                let i = i as usize;
                upper = upper.max(j.saturating_sub(i));
                lower = lower.max(i.saturating_sub(j));
            }
        }
        (upper, lower)
    }
    pub fn colptr(&self) -> &[ffi::sunindextype] {
        &self.colptr
    }
    pub fn rowval(&self) -> &[ffi::sunindextype] {
        &self.rowval
    }

    /// Position of entry `(i, j)` in the value array, if stored.
    pub fn index(&self, i: usize, j: usize) -> Option<usize> {
        let (a, b) = (self.colptr[j] as usize, self.colptr[j + 1] as usize);
        self.rowval[a..b]
            .binary_search(&(i as ffi::sunindextype))
            .ok()
            .map(|k| a + k)
    }

    /// Writes the pattern into a CSC SUNMatrix and zeroes its values.
    ///
    /// # Safety
    /// `m` must be a CSC sparse matrix of this `n` with room for `nnz` entries.
    pub(crate) unsafe fn write_into(&self, m: ffi::SUNMatrix) {
        let nnz = self.nnz();
        let ptrs = std::slice::from_raw_parts_mut(ffi::SUNSparseMatrix_IndexPointers(m), self.n + 1);
        ptrs.copy_from_slice(&self.colptr);
        let rows = std::slice::from_raw_parts_mut(ffi::SUNSparseMatrix_IndexValues(m), nnz);
        rows.copy_from_slice(&self.rowval);
        std::slice::from_raw_parts_mut(ffi::SUNSparseMatrix_Data(m), nnz).fill(0.0);
    }
}

/// Adds entries to a band [`JacMatrix`] (see [`JacMatrix::band_adder`]).
pub struct BandAdder<'b> {
    /// Columns `first .. first + data.len() / ldim` of the matrix.
    data: &'b mut [f64],
    first: usize,
    n: usize,
    ldim: usize,
    smu: usize,
    upper: usize,
    lower: usize,
}

impl BandAdder<'_> {
    /// Where `J[i][j]` is stored (panics outside the band).
    #[inline]
    fn at(&self, i: usize, j: usize) -> usize {
        assert!(j >= self.first, "column {j} before this part's first ({})", self.first);
        band_index(i, j, self.n, self.ldim, self.smu, self.upper, self.lower) - self.first * self.ldim
    }

    /// `J[i][j] += v`.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let k = self.at(i, j);
        self.data[k] += v;
    }

    /// The upper and lower bandwidths.
    pub fn bandwidths(&self) -> (usize, usize) {
        (self.upper, self.lower)
    }

    /// The stored entries of column `j`, rows `j - upper ..= j + lower` in
    /// order, to be written at once; near the matrix's first and last
    /// columns the window includes storage outside the matrix, which
    /// nothing reads (panics for `j >= n`).
    #[inline(always)]
    pub fn column(&mut self, j: usize) -> &mut [f64] {
        assert!(j < self.n && j >= self.first, "column {j} outside the matrix ({} columns) or this part", self.n);
        let at = (j - self.first) * self.ldim + self.smu - self.upper;
        &mut self.data[at..at + self.upper + self.lower + 1]
    }

    /// The columns before `j` and those from `j` on, as two adders that
    /// take the matrix's own indices (each panics outside its columns), so
    /// that two threads may fill one each.
    pub fn split_at(&mut self, j: usize) -> (BandAdder<'_>, BandAdder<'_>) {
        assert!(j >= self.first && j <= self.n, "split at column {j} outside the matrix or this part");
        let (lo, hi) = self.data.split_at_mut((j - self.first) * self.ldim);
        let part = |data, first| BandAdder { data, first, n: self.n, ldim: self.ldim, smu: self.smu, upper: self.upper, lower: self.lower };
        (part(lo, self.first), part(hi, j))
    }
}

/// The storage index of `J[i][j]` in SUNDIALS' band layout,
/// `SM_ELEMENT_B(A,i,j) = cols[j][i - j + s_mu]`, `cols[j] = data + j*ldim`,
/// unchecked: for entries known to be inside the band.
#[inline]
fn band_offset(i: usize, j: usize, ldim: usize, smu: usize) -> usize {
    j * ldim + smu + i - j
}

/// [`band_offset`], panicking outside the band.
#[inline]
fn band_index(i: usize, j: usize, n: usize, ldim: usize, smu: usize, upper: usize, lower: usize) -> usize {
    assert!(
        i < n && j < n && i + upper >= j && i <= j + lower,
        "entry ({i}, {j}) outside the band (upper {upper}, lower {lower})"
    );
    band_offset(i, j, ldim, smu)
}

/// The Jacobian matrix a callback fills: `J[i][j] = d f_i / d y_j`.
///
/// It arrives zeroed (a band matrix may not, where the callback declared
/// that it assigns every band entry: `Cvode::set_jacobian_fills_band`).
/// Entries outside the structure (the band, or the sparse
/// pattern) are a programming error and panic, which the wrapper catches and
/// reports as [`Error::CallbackPanic`].
pub enum JacMatrix<'a> {
    Dense { data: &'a mut [f64], n: usize },
    Band { data: &'a mut [f64], n: usize, ldim: usize, smu: usize, upper: usize, lower: usize },
    Sparse { values: &'a mut [f64], pattern: &'a SparsePattern },
}

impl<'a> JacMatrix<'a> {
    /// Number of rows (= columns).
    pub fn n(&self) -> usize {
        match self {
            JacMatrix::Dense { n, .. } | JacMatrix::Band { n, .. } => *n,
            JacMatrix::Sparse { pattern, .. } => pattern.n,
        }
    }

    #[inline]
    fn slot(&mut self, i: usize, j: usize) -> &mut f64 {
        match self {
            JacMatrix::Dense { data, n } => {
                assert!(i < *n && j < *n, "entry ({i}, {j}) outside {n}x{n}");
                &mut data[j * *n + i]
            }
            JacMatrix::Band { data, n, ldim, smu, upper, lower } => &mut data[band_index(i, j, *n, *ldim, *smu, *upper, *lower)],
            JacMatrix::Sparse { values, pattern } => match pattern.index(i, j) {
                Some(k) => &mut values[k],
                None => panic!("entry ({i}, {j}) is not in the sparse pattern"),
            },
        }
    }

    /// Sets `J[i][j] = v`.
    #[inline]
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        *self.slot(i, j) = v;
    }

    /// Adds `v` to `J[i][j]`.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        *self.slot(i, j) += v;
    }

    /// For a band matrix, a [`BandAdder`] that resolves the storage once,
    /// not at every entry as [`JacMatrix::add`] does (same checks, same
    /// panic outside the band); `None` for other kinds.
    pub fn band_adder(&mut self) -> Option<BandAdder<'_>> {
        match self {
            JacMatrix::Band { data, n, ldim, smu, upper, lower } => {
                Some(BandAdder { data, first: 0, n: *n, ldim: *ldim, smu: *smu, upper: *upper, lower: *lower })
            }
            _ => None,
        }
    }

    /// Multiplies every stored entry by `c`.
    pub fn scale(&mut self, c: f64) {
        match self {
            JacMatrix::Dense { data, .. } | JacMatrix::Band { data, .. } => data.iter_mut().for_each(|v| *v *= c),
            JacMatrix::Sparse { values, .. } => values.iter_mut().for_each(|v| *v *= c),
        }
    }

    /// Zeroes every stored entry of the rows where `keep` is false (the
    /// Jacobian of one part of a split by rows).
    pub fn keep_rows(&mut self, keep: &[bool]) {
        match self {
            JacMatrix::Dense { data, n } => {
                for col in data.chunks_mut(*n) {
                    col.iter_mut().zip(keep).filter(|(_, k)| !**k).for_each(|(v, _)| *v = 0.0);
                }
            }
            JacMatrix::Band { data, n, ldim, smu, upper, lower } => {
                for j in 0..*n {
                    for i in j.saturating_sub(*upper)..(j + *lower + 1).min(*n) {
                        if !keep[i] {
                            data[band_offset(i, j, *ldim, *smu)] = 0.0;
                        }
                    }
                }
            }
            JacMatrix::Sparse { values, pattern } => {
                for (k, &i) in pattern.rowval().iter().enumerate() {
                    if !keep[i as usize] {
                        values[k] = 0.0;
                    }
                }
            }
        }
    }

    /// Reads `J[i][j]` (zero outside the structure).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        match self {
            JacMatrix::Dense { data, n } => data[j * n + i],
            JacMatrix::Band { data, ldim, smu, upper, lower, .. } => {
                if i + upper >= j && i <= j + lower {
                    data[j * ldim + smu + i - j]
                } else {
                    0.0
                }
            }
            JacMatrix::Sparse { values, pattern } => pattern.index(i, j).map_or(0.0, |k| values[k]),
        }
    }

    /// Builds the view of a SUNDIALS matrix.
    ///
    /// # Safety
    /// `m` must be a live matrix of the kind `solver` makes, not aliased, and,
    /// for KLU, have been made from `pattern`.
    pub(crate) unsafe fn of(m: ffi::SUNMatrix, pattern: Option<&'a SparsePattern>) -> JacMatrix<'a> {
        match ffi::SUNMatGetID(m) {
            ffi::SUNMatrix_ID_SUNMATRIX_DENSE => {
                let n = ffi::SUNDenseMatrix_Columns(m) as usize;
                let data = std::slice::from_raw_parts_mut(ffi::SUNDenseMatrix_Data(m), n * n);
                JacMatrix::Dense { data, n }
            }
            ffi::SUNMatrix_ID_SUNMATRIX_BAND => {
                let n = ffi::SUNBandMatrix_Columns(m) as usize;
                let ldim = ffi::SUNBandMatrix_LDim(m) as usize;
                let data = std::slice::from_raw_parts_mut(ffi::SUNBandMatrix_Data(m), n * ldim);
                JacMatrix::Band {
                    data,
                    n,
                    ldim,
                    smu: ffi::SUNBandMatrix_StoredUpperBandwidth(m) as usize,
                    upper: ffi::SUNBandMatrix_UpperBandwidth(m) as usize,
                    lower: ffi::SUNBandMatrix_LowerBandwidth(m) as usize,
                }
            }
            _ => {
                let pattern = pattern.expect("sparse Jacobian without its pattern");
                // SUNMatZero (called by CVODE/IDA before the Jacobian) clears
                // the index arrays too: put the pattern back.
                pattern.write_into(m);
                let values = std::slice::from_raw_parts_mut(ffi::SUNSparseMatrix_Data(m), pattern.nnz());
                JacMatrix::Sparse { values, pattern }
            }
        }
    }
}

pub mod testing {
    //! Checks this module's index arithmetic against SUNDIALS' macros.
    use super::*;

    /// Fills a band (or, with `band = None`, a dense) matrix through
    /// [`JacMatrix`] and reads every entry back through csrc/macros.c's
    /// `SM_ELEMENT_B` / `SM_ELEMENT_D`. Returns the number of mismatches.
    pub fn index_mismatches(n: usize, band: Option<(usize, usize)>) -> usize {
        let ctx = Context::new(crate::Kernels::Optimised).expect("context");
        let m = match band {
            Some((u, l)) => Matrix::band(&ctx, n, u, l),
            None => Matrix::dense(&ctx, n),
        }
        .expect("matrix");
        let in_band = |i: usize, j: usize| band.map_or(true, |(u, l)| i + u >= j && i <= j + l);
        let value = |i: usize, j: usize| (1 + i * n + j) as f64;
        // SAFETY: m is live and owned here.
        let mut view = unsafe { JacMatrix::of(m.raw, None) };
        for j in 0..n {
            for i in 0..n {
                if in_band(i, j) {
                    view.set(i, j, value(i, j));
                }
            }
        }
        let mut bad = 0;
        for j in 0..n {
            for i in 0..n {
                if !in_band(i, j) {
                    continue;
                }
                // SAFETY: (i, j) is inside the stored structure.
                let c = unsafe {
                    match band {
                        Some(_) => *ffi::gs_band_element(m.raw, i as _, j as _),
                        None => *ffi::gs_dense_element(m.raw, i as _, j as _),
                    }
                };
                if c != value(i, j) || view.get(i, j) != value(i, j) {
                    bad += 1;
                }
            }
        }
        bad
    }
}
