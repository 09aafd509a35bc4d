//! Butcher tables that ARKODE 5.4 does not name, given to it as user
//! tables (`ARKodeButcherTable_Create`, then `ARKStepSetTables` or
//! `ERKStepSetTable`, which copy them), for like-for-like comparisons with
//! peers that use them (diffsol's ESDIRK34 and Tsit45; docs/performance.md).
//! Names follow ARKODE's `NAME_stages_embedding_order`.

use crate::error::{non_null, Result};
use crate::ffi;

/// A Butcher table: `a` row by row, `b` the solution's weights, `e` the
/// embedding's, `q` and `p` their orders.
pub struct UserTable {
    pub name: &'static str,
    pub c: &'static [f64],
    pub a: &'static [&'static [f64]],
    pub b: &'static [f64],
    pub e: &'static [f64],
    pub q: i32,
    pub p: i32,
}

const G: f64 = 0.435_866_521_508_459;

/// Jørgensen, Kristensen & Thomsen's ESDIRK34 (arXiv:1803.01613): order 3
/// with an embedded method of order 4, four stages, the coefficients of
/// diffsol 0.19's `Tableau::esdirk34` (its error weights `d` give the
/// embedding `b - d`).
pub const JKT_ESDIRK_4_4_3: UserTable = UserTable {
    name: "JKT_ESDIRK_4_4_3",
    c: &[0.0, 0.871_733_043_016_918, 0.468_238_744_851_844_4, 1.0],
    a: &[
        &[0.0, 0.0, 0.0, 0.0],
        &[G, G, 0.0, 0.0],
        &[0.140_737_774_724_706_2, -0.108_365_551_381_320_8, G, 0.0],
        &[0.102_399_400_619_911, -0.376_878_452_255_556_1, 0.838_612_530_127_186_1, G],
    ],
    b: &[0.102_399_400_619_911, -0.376_878_452_255_556_1, 0.838_612_530_127_186_1, G],
    e: &[
        0.102_399_400_619_911 + 0.054_625_497_240_413_94,
        -0.376_878_452_255_556_1 + 0.494_208_893_625_994_96,
        0.838_612_530_127_186_1 - 0.221_934_499_735_064_66,
        G - 0.326_899_891_131_344_27,
    ],
    q: 3,
    p: 4,
};

/// Tsitouras' 5(4) pair (Comput. Math. Appl. 62, 2011), the coefficients
/// of diffsol 0.19's `Tableau::tsit45` (embedding `b - d`).
pub const TSITOURAS_7_4_5: UserTable = UserTable {
    name: "TSITOURAS_7_4_5",
    c: &[0.0, 0.161, 0.327, 0.9, 0.980_025_540_904_509_7, 1.0, 1.0],
    a: &[
        &[0.0; 7],
        &[0.161, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        &[0.327 - 0.335_480_655_492_357, 0.335_480_655_492_357, 0.0, 0.0, 0.0, 0.0, 0.0],
        &[0.9 - (-6.359_448_489_975_075 + 4.362_295_432_869_581), -6.359_448_489_975_075, 4.362_295_432_869_581, 0.0, 0.0, 0.0, 0.0],
        &[
            0.980_025_540_904_509_7 - (-11.748_883_564_062_83 + 7.495_539_342_889_836 - 0.092_495_066_361_755_25),
            -11.748_883_564_062_83,
            7.495_539_342_889_836,
            -0.092_495_066_361_755_25,
            0.0,
            0.0,
            0.0,
        ],
        &[
            1.0 - (-12.920_969_317_847_11 + 8.159_367_898_576_159 - 0.071_584_973_281_401 - 0.028_269_050_394_068_38),
            -12.920_969_317_847_11,
            8.159_367_898_576_159,
            -0.071_584_973_281_401,
            -0.028_269_050_394_068_38,
            0.0,
            0.0,
        ],
        &[0.096_460_766_818_065_23, 0.01, 0.479_889_650_414_499_6, 1.379_008_574_103_742, -3.290_069_515_436_081, 2.324_710_524_099_774, 0.0],
    ],
    b: &[0.096_460_766_818_065_23, 0.01, 0.479_889_650_414_499_6, 1.379_008_574_103_742, -3.290_069_515_436_081, 2.324_710_524_099_774, 0.0],
    e: &[
        0.096_460_766_818_065_23 + 0.001_780_011_052_225_777,
        0.01 + 0.000_816_434_459_656_746_9,
        0.479_889_650_414_499_6 - 0.007_880_878_010_261_995,
        1.379_008_574_103_742 + 0.144_711_007_173_262_9,
        -3.290_069_515_436_081 - 0.582_357_165_452_555_2,
        2.324_710_524_099_774 + 0.458_082_105_929_186_97,
        -0.015_151_515_151_515_152,
    ],
    q: 5,
    p: 4,
};

/// The implicit user tables, and the explicit ones.
pub const USER_DIRK: &[&UserTable] = &[&JKT_ESDIRK_4_4_3];
pub const USER_ERK: &[&UserTable] = &[&TSITOURAS_7_4_5];

/// The user table called `name`, if one is.
pub fn user_table(name: &str) -> Option<&'static UserTable> {
    USER_DIRK.iter().chain(USER_ERK).copied().find(|t| t.name == name)
}

/// A table ARKODE owns until [`Drop`] (it copies it when it is set).
pub(crate) struct Table(pub(crate) ffi::ARKodeButcherTable);

impl Drop for Table {
    fn drop(&mut self) {
        // SAFETY: made by ARKodeButcherTable_Create.
        unsafe { ffi::ARKodeButcherTable_Free(self.0) }
    }
}

impl UserTable {
    /// ARKODE's copy of this table.
    pub(crate) fn create(&self) -> Result<Table> {
        let s = self.c.len();
        let mut a: Vec<f64> = self.a.iter().flat_map(|r| r.iter().copied()).collect();
        let (mut c, mut b, mut e) = (self.c.to_vec(), self.b.to_vec(), self.e.to_vec());
        // SAFETY: the arrays hold s*s, s, s and s entries; ARKODE copies them.
        let t = unsafe { ffi::ARKodeButcherTable_Create(s as _, self.q, self.p, c.as_mut_ptr(), a.as_mut_ptr(), b.as_mut_ptr(), e.as_mut_ptr()) };
        Ok(Table(non_null(t, "ARKodeButcherTable_Create")?))
    }

    /// The order conditions up to `order` that its weights `w` meet: the
    /// largest `k <= order` with `sum w_i c_i^(j-1) = 1/j` for `j <= k` and,
    /// from 3 on, `sum w_i (A c)_i = 1/6` (a check of the coefficients).
    pub fn order_met(&self, w: &[f64], order: usize) -> usize {
        let ac: Vec<f64> = self.a.iter().map(|r| r.iter().zip(self.c).map(|(x, y)| x * y).sum()).collect();
        let mut k = 0;
        for j in 1..=order {
            let quad: f64 = w.iter().zip(self.c).map(|(wi, ci)| wi * ci.powi(j as i32 - 1)).sum();
            if (quad - 1.0 / j as f64).abs() > 1e-10 {
                break;
            }
            if j == 3 {
                let t: f64 = w.iter().zip(&ac).map(|(wi, x)| wi * x).sum();
                if (t - 1.0 / 6.0).abs() > 1e-10 {
                    break;
                }
            }
            k = j;
        }
        k
    }
}
