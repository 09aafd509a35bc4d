//! A diagonally implicit Runge–Kutta table as numbers: ARKODE's named DIRK
//! tables (loaded by name from the linked library) and granstokes' user
//! tables ([`crate::tables`]), with what the filtered step control
//! ([`crate::step_control`]) needs of them and the stability functions
//! that explain why it is needed (docs/numerics.md, "The embedding's stiff
//! limit").
//!
//! On `y' = λ y` with `z = hλ`, a step multiplies `y_n` by the method's
//! stability function `R(z) = 1 + z bᵀ(I − zA)⁻¹𝟙` and the embedding's by
//! `R̂(z) = 1 + z dᵀ(I − zA)⁻¹𝟙`; the embedded error estimate is their
//! difference `E(z) = R(z) − R̂(z)`. An L-stable method has `R → 0` as
//! `z → −∞`, but its embedding need not: where `R̂` grows like `|z|`, the
//! raw estimate of a stiff, already-damped component grows without bound
//! and holds the step down. The filtered estimate `E / (1 − γz)` (the
//! solve with the Newton matrix `I − hγJ`) takes that growth away.

use std::ffi::CString;

use crate::error::{non_null, Error, Result};
use crate::ffi;

/// A table's coefficients: `a` row by row (`s × s`, lower triangular),
/// `b` the method's weights, `d` the embedding's, `c` the nodes, `q` the
/// method's order and `p` the embedding's.
#[derive(Clone, Debug, PartialEq)]
pub struct Tableau {
    pub name: String,
    pub s: usize,
    pub q: i32,
    pub p: i32,
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub d: Vec<f64>,
    pub c: Vec<f64>,
}

/// ARKODE's test for a stage without an implicit solve (`|a_ii|` at most this).
const TINY: f64 = 1e-10;

impl Tableau {
    /// The diagonally implicit table called `name`: a user table of
    /// [`crate::tables::USER_DIRK`], else one of ARKODE's (by
    /// `ARKodeButcherTable_LoadDIRKByName`).
    pub fn dirk(name: &str) -> Result<Tableau> {
        if let Some(u) = crate::tables::USER_DIRK.iter().find(|t| t.name == name) {
            return Ok(Tableau {
                name: name.to_string(),
                s: u.c.len(),
                q: u.q,
                p: u.p,
                a: u.a.iter().flat_map(|r| r.iter().copied()).collect(),
                b: u.b.to_vec(),
                d: u.e.to_vec(),
                c: u.c.to_vec(),
            });
        }
        let cname = CString::new(name).map_err(|_| Error::Invalid(format!("a table's name has no NUL: {name:?}")))?;
        // SAFETY: a plain constructor; the table is read, then freed once.
        unsafe {
            let t = non_null(ffi::ARKodeButcherTable_LoadDIRKByName(cname.as_ptr()), "ARKodeButcherTable_LoadDIRKByName")?;
            let out = Tableau::read(name, t);
            ffi::ARKodeButcherTable_Free(t);
            out
        }
    }

    /// A copy of an ARKODE table's coefficients.
    ///
    /// # Safety
    /// `t` is a live table.
    pub(crate) unsafe fn read(name: &str, t: ffi::ARKodeButcherTable) -> Result<Tableau> {
        let m = &*t;
        let s = m.stages as usize;
        if s == 0 || m.A.is_null() || m.b.is_null() || m.c.is_null() {
            return Err(Error::Invalid(format!("table {name} has no coefficients")));
        }
        let mut a = Vec::with_capacity(s * s);
        for i in 0..s {
            a.extend_from_slice(std::slice::from_raw_parts(*m.A.add(i), s));
        }
        let v = |p: *mut f64| if p.is_null() { vec![0.0; s] } else { std::slice::from_raw_parts(p, s).to_vec() };
        Ok(Tableau { name: name.to_string(), s, q: m.q, p: m.p, a, b: v(m.b), d: v(m.d), c: v(m.c) })
    }

    /// `a_ij`.
    pub fn a(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.s + j]
    }

    /// Whether stage `i` is solved implicitly (ARKODE's test `|a_ii| > 1e-10`).
    pub fn implicit_stage(&self, i: usize) -> bool {
        self.a(i, i).abs() > TINY
    }

    /// The diagonal entry of the filter's matrix `I − hγJ`: the last
    /// stage's, which ARKODE's Newton matrix holds at the end of a step
    /// (every stage's where the diagonal is constant; a QESDIRK's first
    /// implicit stage has another).
    pub fn gamma(&self) -> f64 {
        self.a(self.s - 1, self.s - 1)
    }

    /// Whether every implicit stage has the same diagonal entry.
    pub fn constant_diagonal(&self) -> bool {
        let g = self.gamma();
        (0..self.s).filter(|&i| self.implicit_stage(i)).all(|i| (self.a(i, i) - g).abs() <= 1e-14 * g.abs())
    }

    /// The power of `h` in the error estimate's leading term, `min(p, q) + 1`.
    pub fn error_order(&self) -> i32 {
        self.p.min(self.q) + 1
    }

    /// The stage values `Y_i / y_n` on `y' = λy` at `z = hλ`.
    fn stages(&self, z: f64) -> Vec<f64> {
        let mut y = vec![0.0; self.s];
        for i in 0..self.s {
            let explicit: f64 = (0..i).map(|j| self.a(i, j) * y[j]).sum();
            y[i] = (1.0 + z * explicit) / (1.0 - z * self.a(i, i));
        }
        y
    }

    /// `(R(z), R̂(z))`: the method's and the embedding's stability functions.
    pub fn stability(&self, z: f64) -> (f64, f64) {
        let y = self.stages(z);
        let dot = |w: &[f64]| w.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>();
        (1.0 + z * dot(&self.b), 1.0 + z * dot(&self.d))
    }

    /// The embedded error estimate per unit `y_n` at `z`, raw
    /// (`|R − R̂|`, formed as `z (b − d)ᵀ Y` without the cancellation)
    /// and filtered (`|R − R̂| / |1 − γz|`).
    pub fn estimate(&self, z: f64) -> (f64, f64) {
        let y = self.stages(z);
        let e = z * self.b.iter().zip(&self.d).zip(&y).map(|((b, d), y)| (b - d) * y).sum::<f64>();
        (e.abs(), (e / (1.0 - self.gamma() * z)).abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// TR-BDF2 (ARKODE's `ARKODE_TRBDF2_3_3_2`): with `d = 1 − √2/2`, its
    /// stability function is `(1 + (√2 − 1) z) / (1 − d z)²` and its
    /// embedding's error estimate tends to `(√2/3) |z|` (raw) and to
    /// `√2 / (3d)` filtered as `z → −∞`.
    #[test]
    fn trbdf2_stability_is_its_closed_form() {
        let t = Tableau::dirk("ARKODE_TRBDF2_3_3_2").unwrap();
        let d = 1.0 - std::f64::consts::SQRT_2 / 2.0;
        assert!((t.gamma() - d).abs() < 1e-12, "gamma {}", t.gamma());
        for z in [-1e-2, -1.0, -10.0, -1e2, -1e4, -1e6] {
            let closed = (1.0 + (std::f64::consts::SQRT_2 - 1.0) * z) / (1.0 - d * z).powi(2);
            let (r, rh) = t.stability(z);
            assert!((r - closed).abs() <= 1e-10 * closed.abs().max(1e-300) + 1e-15, "R({z}) = {r}, closed form {closed}");
            let (raw, filtered) = t.estimate(z);
            // R − R̂ cancels where both are near 1 (|z| small): compared from |z| = 1.
            if z <= -1.0 {
                assert!((raw - (r - rh).abs()).abs() <= 1e-9 * raw, "E({z}) = {raw}, R - R^ = {}", r - rh);
            }
            assert!((filtered - raw / (1.0 - d * z)).abs() <= 1e-12 * filtered);
        }
        // The limits, to the O(1/|z|) of z = −1e6.
        let (raw, filtered) = t.estimate(-1e6);
        assert!((raw / 1e6 / (std::f64::consts::SQRT_2 / 3.0) - 1.0).abs() < 1e-4, "raw {raw}");
        assert!((filtered / (std::f64::consts::SQRT_2 / (3.0 * d)) - 1.0).abs() < 1e-4, "filtered {filtered}");
    }

}
