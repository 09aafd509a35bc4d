//! Every integrator × linear solver × Jacobian on the same problem
//! (fig3-rd2, N = 100): each reaches t_hat = 1e5 and its profiles, at every
//! output time, agree with CVODE BDF + band + analytic Jacobian at
//! rtol 1e-10 within a bound proportional to the tolerance it was given.

mod common;
use common::case;
use granstokes::integration::{simulate_quiet, Outcome, Problem};

const RTOL: f64 = 1e-6;
/// Global error over the run, through the start from rest, relative to
/// rtol: measured 1 to 11 rtol across the 20 combinations (printed by the
/// test); 50 rtol leaves room for machine noise in the step sequence and
/// fails any method that does not control its error.
const C: f64 = 50.0;
/// GMRES without a preconditioner: its Krylov solves mostly fail to
/// converge (for BDF at N = 100, 6 207 linear convergence failures in 5 067
/// steps), so the error is not held to the tolerance: measured from 1 to 243
/// rtol for the same run (Adams) under rounding-level changes of the kernels, and
/// not mended by a tighter `solver.eps_lin`. Bounded at 300 rtol
/// (docs/numerics.md, "Stability maps").
const C_NO_PRECONDITIONER: f64 = 300.0;

fn run(sets: &[&str]) -> (Problem, Outcome) {
    let mut all = vec!["grid.cells=100"];
    all.extend_from_slice(sets);
    let c = case("fig3-rd2", &all);
    let p = Problem::new(&c.scene().unwrap());
    let o = simulate_quiet(&p).unwrap();
    (p, o)
}

fn reference() -> (Problem, Outcome) {
    run(&["solver.rtol=1e-10", "solver.atol=1e-12"])
}

fn max_error(p: &Problem, o: &Outcome, r: &Outcome) -> f64 {
    let d = &p.disc;
    o.snapshots
        .iter()
        .zip(&r.snapshots)
        .skip(1)
        .map(|(a, b)| {
            (0..d.n).map(|i| (d.u(&a.y, i) - d.u(&b.y, i)).abs().max((d.phi(&a.y, i) - d.phi(&b.y, i)).abs())).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

fn check(combos: &[&[&str]]) {
    let (_, r) = reference();
    assert!(r.ok());
    for combo in combos {
        let mut sets: Vec<&str> = combo.to_vec();
        let rtol = format!("solver.rtol={RTOL:e}");
        let atol = format!("solver.atol={:e}", RTOL * 1e-2);
        sets.push(&rtol);
        sets.push(&atol);
        let (p, o) = run(&sets);
        assert!(o.ok(), "{combo:?}: {:?}", o.error);
        assert_eq!(o.last().t_hat, 1e5);
        let e = max_error(&p, &o, &r);
        let s = &o.stats;
        eprintln!(
            "{combo:?}: error {e:.2e} ({:.0} rtol), steps {}, rhs {} (+{}), jac {}, {:.2} s",
            e / RTOL, s.steps, s.rhs_evals, s.rhs_evals_jac + s.rhs_evals_precond, s.jac_evals, o.integrate_seconds
        );
        let bound = if combo.contains(&"solver.preconditioner=none") {
            assert!(s.lin_conv_fails > 0, "{combo:?}: {s:?}");
            C_NO_PRECONDITIONER
        } else {
            C
        };
        assert!(e < bound * RTOL, "{combo:?}: error {e:e} > {bound} rtol");
    }
}

const MATRIX: [&[&str]; 7] = [
    &["solver.linear_solver=band", "solver.jacobian=analytic"],
    &["solver.linear_solver=band", "solver.jacobian=dq"],
    &["solver.linear_solver=dense", "solver.jacobian=analytic"],
    &["solver.linear_solver=dense", "solver.jacobian=dq"],
    &["solver.linear_solver=klu", "solver.jacobian=analytic"],
    &["solver.linear_solver=gmres", "solver.jacobian=dq", "solver.preconditioner=band"],
    &["solver.linear_solver=gmres", "solver.jacobian=dq", "solver.preconditioner=none"],
];

fn with(prefix: &'static str, m: &[&'static [&'static str]]) -> Vec<Vec<&'static str>> {
    m.iter().map(|c| std::iter::once(prefix).chain(c.iter().copied()).collect()).collect()
}

#[test]
fn cvode_bdf_every_linear_solver() {
    let v = with("solver.integrator=bdf", &MATRIX);
    check(&v.iter().map(|c| c.as_slice()).collect::<Vec<_>>());
}

#[test]
fn cvode_adams_newton_every_linear_solver() {
    let v = with("solver.integrator=adams", &MATRIX);
    check(&v.iter().map(|c| c.as_slice()).collect::<Vec<_>>());
}

#[test]
fn ida_every_linear_solver() {
    let v = with("solver.integrator=ida", &MATRIX[..5]);
    let mut v: Vec<Vec<&str>> = v;
    v.push(vec!["solver.integrator=ida", "solver.linear_solver=gmres", "solver.jacobian=dq", "solver.preconditioner=none"]);
    v.push(vec!["solver.integrator=ida", "solver.linear_solver=gmres", "solver.jacobian=analytic", "solver.preconditioner=none"]);
    check(&v.iter().map(|c| c.as_slice()).collect::<Vec<_>>());
}

/// The analytic and difference-quotient band Jacobians give the same
/// solution; the analytic one costs no RHS evaluations for Jacobians, the
/// difference quotient costs one per band group (upper + lower + 1 = 7) per
/// Jacobian.
#[test]
fn analytic_and_difference_quotient_band_jacobians_agree() {
    let (pa, a) = run(&["solver.jacobian=analytic", "solver.rtol=1e-8", "solver.atol=1e-10"]);
    let (_, q) = run(&["solver.jacobian=dq", "solver.rtol=1e-8", "solver.atol=1e-10"]);
    assert!(a.ok() && q.ok());
    let e = max_error(&pa, &q, &a);
    assert!(e < C * 1e-8, "analytic vs dq: {e:e}");
    assert_eq!(a.stats.rhs_evals_jac, 0, "{:?}", a.stats);
    assert!(a.stats.jac_evals > 0);
    assert_eq!(q.stats.rhs_evals_jac, 7 * q.stats.jac_evals, "{:?}", q.stats);
}

/// GMRES with the analytic Jacobian's product (`solver.jacobian =
/// "analytic"`, CVODE's and IDA's Jacobian-times-vector functions) reaches
/// the reference as the other methods do, and spends no right-hand side on
/// products, where the difference-quotient products cost one each.
#[test]
fn gmres_with_the_analytic_jacobian_times_vector() {
    for integrator in ["solver.integrator=bdf", "solver.integrator=ida"] {
        gmres_analytic(integrator);
    }
}

fn gmres_analytic(integrator: &str) {
    let (_, r) = reference();
    let rtol = format!("solver.rtol={RTOL:e}");
    let atol = format!("solver.atol={:e}", RTOL * 1e-2);
    let pre = if integrator.ends_with("ida") { "solver.preconditioner=none" } else { "solver.preconditioner=band" };
    let (p, a) = run(&[integrator, pre, "solver.linear_solver=gmres", "solver.jacobian=analytic", &rtol, &atol]);
    let (_, q) = run(&[integrator, pre, "solver.linear_solver=gmres", "solver.jacobian=dq", &rtol, &atol]);
    assert!(a.ok() && q.ok(), "{:?} {:?}", a.error, q.error);
    let e = max_error(&p, &a, &r);
    assert!(e < C * RTOL, "{integrator}, gmres with J v: error {e:e}");
    assert_eq!(a.stats.rhs_evals_jac, 0, "{:?}", a.stats);
    assert!(a.stats.lin_iters > 0);
    assert!(q.stats.rhs_evals_jac >= q.stats.lin_iters, "{:?}", q.stats);
}
