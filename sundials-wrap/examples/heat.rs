//! The wrapper's heat-equation example: CVODE BDF with a band linear solver
//! and the analytic tridiagonal Jacobian, against the exact solution of the
//! semi-discrete system. `cargo run -p sundials-wrap --example heat [N]`.

use sundials_wrap::testproblems::{max_diff, Heat};
use sundials_wrap::{Cvode, Integrator, LinearSolverKind, PreconditionerKind, Shape, Tolerance};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args().nth(1).map(|s| s.parse()).transpose()?.unwrap_or(100);
    let p = Heat { n };
    let rtol = 1e-8;
    let mut cv = Cvode::new(Integrator::Bdf, 0.0, &p.initial(), p.rhs())?;
    cv.set_tolerances(rtol, &Tolerance::Scalar(1e-12))?;
    cv.set_linear_solver(LinearSolverKind::Band, PreconditionerKind::None, &Shape::band(p.n, 1, 1))?;
    cv.set_jacobian(p.jac())?;
    println!("heat equation u_t = u_xx, N = {n}, CVODE BDF + band + analytic Jacobian, rtol = {rtol:e}");
    println!("SUNDIALS {} (headers {})", sundials_wrap::library_version(), sundials_wrap::HEADER_VERSION);
    println!("{:>8} {:>14} {:>12}", "t", "max|u|", "max error");
    for &t in &[0.01, 0.05, 0.1, 0.2, 0.5] {
        cv.solve(t)?;
        let exact = p.exact(t);
        let peak = exact.iter().cloned().fold(0.0, f64::max);
        println!("{t:>8} {peak:>14.6e} {:>12.3e}", max_diff(cv.y(), &exact));
    }
    let s = cv.stats();
    println!(
        "steps {}  rhs evals {}  jac evals {}  lin setups {}  newton iters {}  err-test fails {}",
        s.steps, s.total_rhs_evals(), s.jac_evals, s.lin_setups, s.nonlin_iters, s.err_test_fails
    );
    Ok(())
}
