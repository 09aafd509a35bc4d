//! Robertson's stiff chemical kinetics (SUNDIALS' cvRoberts_dns problem).
//! BDF with Newton reaches t = 40 in a few hundred steps and matches the
//! reference solution; Adams with fixed-point iteration, whose step is held
//! to the explicit stability limit (about 1e-4 here), cannot get there
//! within a bounded number of steps and fails with a named flag.

use sundials_wrap::{Cvode, Integrator, LinearSolverKind, NonlinearKind, PreconditionerKind, Shape, Tolerance};

fn robertson(_t: f64, y: &[f64], dy: &mut [f64]) -> sundials_wrap::CallbackResult {
    dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
    dy[2] = 3e7 * y[1] * y[1];
    dy[1] = -dy[0] - dy[2];
    Ok(())
}

/// Reference at t = 40 (Hairer & Wanner's high-accuracy values, as printed
/// in SUNDIALS' cvRoberts_dns output to its digits).
const Y40: [f64; 3] = [0.7158270687, 9.185534765e-6, 0.2841637457];
const MAX_STEPS: i64 = 5000;

#[test]
fn bdf_newton_solves_robertson() {
    let mut cv = Cvode::new(Integrator::Bdf, 0.0, &[1.0, 0.0, 0.0], robertson).unwrap();
    cv.set_tolerances(1e-8, &Tolerance::Vector(vec![1e-12, 1e-16, 1e-12])).unwrap();
    cv.set_linear_solver(LinearSolverKind::Dense, PreconditionerKind::None, &Shape::dense(3)).unwrap();
    cv.set_max_steps(MAX_STEPS).unwrap();
    assert_eq!(cv.solve(40.0).unwrap(), 40.0);
    for k in 0..3 {
        let rel = (cv.y()[k] - Y40[k]).abs() / Y40[k];
        // 1e-6: a hundred times the requested rtol, far below what a wrong
        // Jacobian or a lost species would give.
        assert!(rel < 1e-6, "y{} = {:e}, reference {:e}", k + 1, cv.y()[k], Y40[k]);
    }
    let s = cv.stats();
    assert!(s.steps < 2000, "BDF needed {} steps", s.steps);
}

#[test]
fn adams_fixed_point_cannot_solve_robertson() {
    let mut cv = Cvode::new(Integrator::Adams, 0.0, &[1.0, 0.0, 0.0], robertson).unwrap();
    cv.set_tolerances(1e-8, &Tolerance::Vector(vec![1e-12, 1e-16, 1e-12])).unwrap();
    cv.set_nonlinear(NonlinearKind::FixedPoint).unwrap();
    cv.set_max_steps(MAX_STEPS).unwrap();
    let err = cv.solve(40.0).unwrap_err();
    let name = err.flag_name().unwrap_or_default().to_string();
    assert!(
        name == "CV_TOO_MUCH_WORK" || name == "CV_CONV_FAILURE" || name == "CV_ERR_FAILURE",
        "unexpected failure {err}"
    );
    let t = err.t().expect("the failure reports the time reached");
    assert!(t < 40.0 && t > 0.0, "t = {t}");
    assert!(err.to_string().contains("CVode"), "{err}");
}

/// The optimised Newton solver (csrc/newton.c, installed for BDF with the
/// band solver under `Kernels::Optimised`) takes the steps of SUNDIALS' own
/// SUNNonlinSol_Newton, to the bit: the same states and counters; under
/// `Kernels::Sundials` it is not installed.
#[test]
fn optimised_newton_takes_sundials_newtons_steps() {
    use sundials_wrap::Kernels;
    let run = |kernels: Kernels, sundials_newton: bool| {
        let mut cv = Cvode::with_kernels(kernels, Integrator::Bdf, 0.0, &[1.0, 0.0, 0.0], robertson).unwrap();
        cv.set_tolerances(1e-8, &Tolerance::Vector(vec![1e-12, 1e-16, 1e-12])).unwrap();
        cv.set_linear_solver(LinearSolverKind::Band, PreconditionerKind::None, &Shape::band(3, 2, 2)).unwrap();
        assert_eq!(cv.fast_newton(), kernels == Kernels::Optimised && kernels.effective() == Kernels::Optimised);
        if sundials_newton {
            cv.use_sundials_newton().unwrap();
        }
        cv.set_max_steps(MAX_STEPS).unwrap();
        let states: Vec<Vec<u64>> = [0.4, 4.0, 40.0]
            .iter()
            .map(|&t| {
                cv.solve(t).unwrap();
                cv.y().iter().map(|v| v.to_bits()).collect()
            })
            .collect();
        let s = cv.stats();
        (states, (s.steps, s.rhs_evals, s.nonlin_iters, s.nonlin_conv_fails, s.lin_setups, s.err_test_fails))
    };
    let (fast, fast_stats) = run(Kernels::Optimised, false);
    let (theirs, their_stats) = run(Kernels::Optimised, true);
    assert_eq!(fast_stats, their_stats, "counters (steps, rhs, iterations, failures, setups, error tests)");
    assert_eq!(fast, theirs, "states at t = 0.4, 4, 40");
    assert!(fast_stats.2 > fast_stats.0, "Newton iterated: {fast_stats:?}");
    let (plain, _) = run(Kernels::Sundials, false);
    assert_eq!(plain.len(), 3);
}
