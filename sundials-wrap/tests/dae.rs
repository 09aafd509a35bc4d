//! IDA on an index-1 DAE with a known solution:
//!   y1' = -2 y1 + y2,   0 = y1 + y2 - exp(-t),   y1(0) = 1,
//! so y1 = (e^-t + e^-3t)/2 and y2 = (e^-t - e^-3t)/2. It starts from an
//! inconsistent y2(0) = 5, y'(0) = 0, which IDACalcIC must correct to
//! y2(0) = 0, y1'(0) = -2.

use sundials_wrap::testproblems::Dae;
use sundials_wrap::{Ida, LinearSolverKind, Shape, SparsePattern, Tolerance};

fn exact(t: f64) -> [f64; 2] {
    Dae::exact(t)
}

fn make(ls: (LinearSolverKind, Shape), user_jac: bool) -> Ida {
    let mut ida = Ida::new(0.0, &[1.0, 5.0], &[0.0, 0.0], Dae::residual).unwrap();
    ida.set_tolerances(1e-9, &Tolerance::Scalar(1e-12)).unwrap();
    ida.set_linear_solver(ls.0, &ls.1).unwrap();
    if user_jac {
        ida.set_jacobian(Dae::jacobian).unwrap();
    }
    ida.set_id(&[1.0, 0.0]).unwrap();
    ida.set_constraints(&[1.0, 1.0]).unwrap(); // both stay >= 0
    ida
}

fn check(mut ida: Ida, name: &str) {
    ida.calc_ic(0.1).unwrap();
    assert!(ida.y()[1].abs() < 1e-9, "{name}: y2(0) = {}", ida.y()[1]);
    assert!((ida.y()[0] - 1.0).abs() < 1e-14, "{name}: CalcIC must keep the differential y1");
    assert!((ida.yp()[0] + 2.0).abs() < 1e-8, "{name}: y1'(0) = {}", ida.yp()[0]);
    for &t in &[0.1, 0.5, 1.0, 2.0] {
        ida.solve(t).unwrap();
        let e = exact(t);
        for k in 0..2 {
            // rtol 1e-9: the error bound of 1e-7 leaves a factor 100 for
            // the global accumulation, as in the decay test.
            assert!((ida.y()[k] - e[k]).abs() < 1e-7, "{name}: y{} = {} at {t}, exact {}", k + 1, ida.y()[k], e[k]);
        }
    }
    let s = ida.stats();
    assert!(s.steps > 0 && s.rhs_evals > s.steps && s.jac_evals > 0, "{name}: {s:?}");
}

#[test]
fn ida_calc_ic_dense_dq() {
    check(make((LinearSolverKind::Dense, Shape::dense(2)), false), "dense dq");
}

#[test]
fn ida_calc_ic_band_user_jacobian() {
    check(make((LinearSolverKind::Band, Shape::band(2, 1, 1)), true), "band user");
}

#[test]
fn ida_calc_ic_klu() {
    check(make((LinearSolverKind::Klu, Shape::sparse(SparsePattern::from_entries(2, [(0, 1), (1, 0)]).unwrap())), true), "klu");
}
