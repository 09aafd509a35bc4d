//! The 1D heat equation through every linear solver and Jacobian: each must
//! agree with the exact solution of the semi-discrete system (so the error is
//! the time integration's alone) within a bound from the tolerance, and the
//! counters must be consistent with the Jacobian used.

use sundials_wrap::testproblems::{max_diff, Heat};
use sundials_wrap::{Cvode, Integrator, LinearSolverKind as L, PreconditionerKind as P, Shape, SparsePattern, Stats, Tolerance};

/// A linear solver, its preconditioner and the shape it is made for.
type Ls = (L, P, Shape);

fn dense() -> Ls {
    (L::Dense, P::None, Shape::dense(N))
}
fn band() -> Ls {
    (L::Band, P::None, Shape::band(N, 1, 1))
}
fn klu(n: usize) -> Ls {
    (L::Klu, P::None, Shape::sparse(SparsePattern::banded(n, 1, 1)))
}
fn gmres(p: P) -> Ls {
    (L::Gmres, p, Shape::band(N, 1, 1))
}

const N: usize = 60;
const RTOL: f64 = 1e-7;
const TIMES: [f64; 3] = [0.01, 0.05, 0.1];

#[derive(Clone, Copy, Debug)]
enum Jac {
    User,
    Dq,
}

/// Runs the heat problem; returns the max error over the output times
/// relative to the peak of the solution, and the statistics.
fn run(ls: Ls, jac: Jac) -> (f64, Stats) {
    let p = Heat { n: N };
    let ls_is_gmres = ls.0 == L::Gmres;
    let mut cv = Cvode::new(Integrator::Bdf, 0.0, &p.initial(), p.rhs()).unwrap();
    cv.set_tolerances(RTOL, &Tolerance::Scalar(1e-12)).unwrap();
    cv.set_linear_solver(ls.0, ls.1, &ls.2).unwrap();
    match (jac, ls_is_gmres) {
        (Jac::User, false) => cv.set_jacobian(p.jac()).unwrap(),
        (Jac::User, true) => {
            // J v of the discrete Laplacian, the product GMRES needs.
            let c = 1.0 / (p.h() * p.h());
            cv.set_jac_times(
                |_t, _y, _fy| Ok(()),
                move |_t, _y, _fy, v, jv| {
                    for i in 0..N {
                        let l = if i > 0 { v[i - 1] } else { 0.0 };
                        let r = if i + 1 < N { v[i + 1] } else { 0.0 };
                        jv[i] = c * (l - 2.0 * v[i] + r);
                    }
                    Ok(())
                },
            )
            .unwrap()
        }
        (Jac::Dq, _) => {}
    }
    let mut err: f64 = 0.0;
    for &t in &TIMES {
        cv.solve(t).unwrap();
        let exact = p.exact(t);
        let peak = exact.iter().cloned().fold(0.0, f64::max);
        err = err.max(max_diff(cv.y(), &exact) / peak);
    }
    (err, cv.stats())
}

/// BDF's global error on this damped linear problem stays within a small
/// multiple of rtol (measured: about 4 rtol); 20 rtol fails for any solver
/// that gets the Jacobian or the solve wrong beyond what Newton absorbs.
const BOUND: f64 = 20.0 * RTOL;

fn check(name: &str, ls: Ls, jac: Jac) -> Stats {
    let has_matrix = ls.0 != L::Gmres;
    let (err, s) = run(ls, jac);
    assert!(err < BOUND, "{name}: relative error {err:e} exceeds {BOUND:e}");
    assert!(s.steps > 0 && s.rhs_evals >= s.steps, "{name}: {s:?}");
    assert!(s.nonlin_iters >= s.steps && s.lin_setups <= s.steps, "{name}: {s:?}");
    // Matrix solvers factor; matrix-free GMRES has setups only with a preconditioner.
    assert_eq!(s.lin_setups > 0, has_matrix || s.prec_evals > 0, "{name}: {s:?}");
    assert!(s.last_order >= 1 && s.last_order <= 5 && s.last_step > 0.0, "{name}: {s:?}");
    assert!((s.current_time - TIMES[2]).abs() < 0.1, "{name}: {s:?}");
    s
}

#[test]
fn dense_user_jacobian() {
    let s = check("dense user", dense(), Jac::User);
    assert!(s.jac_evals > 0);
    assert_eq!(s.rhs_evals_jac, 0, "a user Jacobian costs no RHS evaluations");
}

#[test]
fn dense_difference_quotient() {
    let s = check("dense dq", dense(), Jac::Dq);
    // One RHS evaluation per column per Jacobian.
    assert_eq!(s.rhs_evals_jac, s.jac_evals * N as i64);
}

#[test]
fn band_user_jacobian() {
    let s = check("band user", band(), Jac::User);
    assert_eq!(s.rhs_evals_jac, 0);
}

#[test]
fn band_difference_quotient() {
    let s = check("band dq", band(), Jac::Dq);
    // Curtis-Powell-Reid grouping: upper + lower + 1 RHS evaluations per Jacobian.
    assert_eq!(s.rhs_evals_jac, s.jac_evals * 3);
}

#[test]
fn klu_user_jacobian() {
    let s = check("klu", klu(N), Jac::User);
    assert!(s.jac_evals > 0);
    assert_eq!(s.rhs_evals_jac, 0);
}

#[test]
fn gmres_unpreconditioned_and_band_preconditioned() {
    let none = check(
        "gmres none",
        gmres(P::None),
        Jac::Dq,
    );
    let band = check(
        "gmres band",
        gmres(P::Band),
        Jac::Dq,
    );
    assert!(none.lin_iters > 0 && band.lin_iters > 0);
    assert!(band.prec_evals > 0 && band.rhs_evals_precond == band.prec_evals * 3);
    // An exact (tridiagonal) preconditioner leaves about one Krylov
    // iteration per Newton iteration.
    assert!(band.lin_iters < none.lin_iters, "{} vs {}", band.lin_iters, none.lin_iters);
    // Difference-quotient products cost a right-hand side each; the user's J v none.
    assert!(none.rhs_evals_jac > 0, "{none:?}");
    let user = check(
        "gmres none, user J v",
        gmres(P::None),
        Jac::User,
    );
    assert_eq!(user.rhs_evals_jac, 0, "{user:?}");
    assert!(user.lin_iters > 0);
    let user_band = check(
        "gmres band, user J v",
        gmres(P::Band),
        Jac::User,
    );
    assert_eq!(user_band.rhs_evals_jac, 0, "{user_band:?}");
}

#[test]
fn every_solver_agrees() {
    let p = Heat { n: N };
    let solvers = [
        (dense(), Jac::User),
        (band(), Jac::Dq),
        (klu(N), Jac::User),
    ];
    let finals: Vec<Vec<f64>> = solvers
        .into_iter()
        .map(|(ls, jac)| {
            let mut cv = Cvode::new(Integrator::Bdf, 0.0, &p.initial(), p.rhs()).unwrap();
            cv.set_tolerances(RTOL, &Tolerance::Scalar(1e-12)).unwrap();
            cv.set_linear_solver(ls.0, ls.1, &ls.2).unwrap();
            if let Jac::User = jac {
                cv.set_jacobian(p.jac()).unwrap();
            }
            cv.solve(0.1).unwrap();
            cv.y().to_vec()
        })
        .collect();
    let peak = finals[0].iter().cloned().fold(0.0, f64::max);
    for f in &finals[1..] {
        assert!(max_diff(f, &finals[0]) / peak < 2.0 * BOUND);
    }
}

#[test]
fn klu_without_jacobian_is_refused() {
    let p = Heat { n: 5 };
    let mut cv = Cvode::new(Integrator::Bdf, 0.0, &p.initial(), p.rhs()).unwrap();
    let (k, pr, s) = klu(5);
    cv.set_linear_solver(k, pr, &s).unwrap();
    let e = cv.solve(0.1).unwrap_err();
    assert!(e.to_string().contains("KLU needs a user Jacobian"), "{e}");
}

#[test]
fn jacobian_entry_outside_the_band_is_reported_not_crashing() {
    let p = Heat { n: 6 };
    let mut cv = Cvode::new(Integrator::Bdf, 0.0, &p.initial(), p.rhs()).unwrap();
    cv.set_linear_solver(L::Band, P::None, &Shape::band(6, 1, 1)).unwrap();
    cv.set_jacobian(|_t, _y, _f, j| {
        j.set(0, 5, 1.0);
        Ok(())
    })
    .unwrap();
    let e = cv.solve(0.1).unwrap_err();
    assert!(matches!(e, sundials_wrap::Error::CallbackPanic { .. }), "{e}");
    assert!(e.to_string().contains("outside the band"), "{e}");
}

/// The Laplacian's product `c (v[i-1] - 2 v[i] + v[i+1])`.
fn laplacian_times(c: f64, v: &[f64], jv: &mut [f64]) {
    let n = v.len();
    for i in 0..n {
        let l = if i > 0 { v[i - 1] } else { 0.0 };
        let r = if i + 1 < n { v[i + 1] } else { 0.0 };
        jv[i] = c * (l - 2.0 * v[i] + r);
    }
}

/// IDA on the residual `y' - f(y)` with GMRES and the user's product
/// `(cj I - J) v`: the exact solution to the same bound as CVODE, and no
/// residual evaluations spent on products.
#[test]
fn ida_gmres_with_the_users_product() {
    let p = Heat { n: N };
    let mut f = p.rhs();
    let y0 = p.initial();
    let mut yp0 = vec![0.0; N];
    f(0.0, &y0, &mut yp0).unwrap();
    let mut rhs = p.rhs();
    let mut ida = sundials_wrap::Ida::new(0.0, &y0, &yp0, move |t, y, yp, r| {
        rhs(t, y, r)?;
        for k in 0..r.len() {
            r[k] = yp[k] - r[k];
        }
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(RTOL, &Tolerance::Scalar(1e-12)).unwrap();
    ida.set_linear_solver(L::Gmres, &Shape::band(N, 1, 1)).unwrap();
    let c = 1.0 / (p.h() * p.h());
    ida.set_jac_times(
        |_t, _cj, _y, _yp| Ok(()),
        move |_t, cj, _y, _yp, v, jv| {
            laplacian_times(c, v, jv);
            for k in 0..v.len() {
                jv[k] = cj * v[k] - jv[k];
            }
            Ok(())
        },
    )
    .unwrap();
    let mut err: f64 = 0.0;
    for &t in &TIMES {
        ida.solve(t).unwrap();
        let exact = p.exact(t);
        err = err.max(max_diff(ida.y(), &exact) / exact.iter().cloned().fold(0.0, f64::max));
    }
    let s = ida.stats();
    assert!(
        err < BOUND,
        "IDA + GMRES with the user's product: error {err:e}"
    );
    assert_eq!(s.rhs_evals_jac, 0, "{s:?}");
    assert!(s.lin_iters > 0);
}

/// A restart from a state reached (`reinit`) goes on to the exact solution,
/// with the counters starting again; [`Stats::accumulate`] adds the two
/// segments.
#[test]
fn reinit_goes_on_from_the_state_reached() {
    let p = Heat { n: N };
    let mut cv = Cvode::new(Integrator::Bdf, 0.0, &p.initial(), p.rhs()).unwrap();
    cv.set_tolerances(RTOL, &Tolerance::Scalar(1e-12)).unwrap();
    cv.set_linear_solver(L::Band, P::None, &Shape::band(N, 1, 1)).unwrap();
    cv.set_jacobian(p.jac()).unwrap();
    cv.solve(TIMES[0]).unwrap();
    let mut total = cv.stats();
    let y = cv.y().to_vec();
    cv.reinit(TIMES[0], &y).unwrap();
    assert_eq!(cv.stats().steps, 0, "reinit resets the counters");
    cv.solve(TIMES[2]).unwrap();
    let exact = p.exact(TIMES[2]);
    let err = max_diff(cv.y(), &exact) / exact.iter().cloned().fold(0.0, f64::max);
    assert!(err < BOUND, "after reinit: {err:e}");
    let later = cv.stats();
    total.accumulate(&later);
    assert!(total.steps > later.steps && total.rhs_evals > later.rhs_evals);
}
