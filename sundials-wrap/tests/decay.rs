//! Exponential decay `y' = -k y`, `y = exp(-k t)`: CVODE BDF and Adams, and
//! IDA on the residual `y' + k y = 0`, each within a bound set by its
//! tolerance; the error must also shrink when the tolerance does.

use sundials_wrap::{Cvode, Ida, Integrator, LinearSolverKind, NonlinearKind, PreconditionerKind, Shape, Tolerance};

const K: f64 = 2.0;
const TIMES: [f64; 4] = [0.1, 0.5, 1.0, 3.0];

fn cvode_error(method: Integrator, nl: NonlinearKind, rtol: f64) -> f64 {
    let mut cv = Cvode::new(method, 0.0, &[1.0], |_t, y, dy| {
        dy[0] = -K * y[0];
        Ok(())
    })
    .unwrap();
    cv.set_tolerances(rtol, &Tolerance::Scalar(rtol * 1e-4)).unwrap();
    cv.set_nonlinear(nl).unwrap();
    if nl == NonlinearKind::Newton {
        cv.set_linear_solver(LinearSolverKind::Dense, PreconditionerKind::None, &Shape::dense(1)).unwrap();
    }
    TIMES
        .iter()
        .map(|&t| {
            assert_eq!(cv.solve(t).unwrap(), t);
            (cv.y()[0] - (-K * t).exp()).abs()
        })
        .fold(0.0, f64::max)
}

fn ida_error(rtol: f64) -> f64 {
    let mut ida = Ida::new(0.0, &[1.0], &[-K], |_t, y, yp, r| {
        r[0] = yp[0] + K * y[0];
        Ok(())
    })
    .unwrap();
    ida.set_tolerances(rtol, &Tolerance::Scalar(rtol * 1e-4)).unwrap();
    ida.set_linear_solver(LinearSolverKind::Dense, &Shape::dense(1)).unwrap();
    TIMES
        .iter()
        .map(|&t| {
            ida.solve(t).unwrap();
            (ida.y()[0] - (-K * t).exp()).abs()
        })
        .fold(0.0, f64::max)
}

/// Global error of a variable-step method run at tolerance `rtol` on a
/// decaying scalar problem is a small multiple of `rtol` (local errors are
/// held to `rtol`, and the problem damps them). 20 leaves room for the few
/// steps of a start-up; the error must also fall by a factor 10 when `rtol`
/// falls by 1000, which it cannot do unless it is controlled by `rtol`.
fn assert_tolerance_proportional(name: &str, err: impl Fn(f64) -> f64) {
    let (e_loose, e_tight) = (err(1e-5), err(1e-8));
    assert!(e_loose < 20.0 * 1e-5, "{name}: error {e_loose:e} at rtol 1e-5");
    assert!(e_tight < 20.0 * 1e-8, "{name}: error {e_tight:e} at rtol 1e-8");
    assert!(e_tight < e_loose / 10.0, "{name}: error does not follow rtol ({e_loose:e} -> {e_tight:e})");
}

#[test]
fn cvode_bdf_newton() {
    assert_tolerance_proportional("BDF", |r| cvode_error(Integrator::Bdf, NonlinearKind::Newton, r));
}

#[test]
fn cvode_adams_newton() {
    assert_tolerance_proportional("Adams", |r| cvode_error(Integrator::Adams, NonlinearKind::Newton, r));
}

#[test]
fn cvode_adams_fixed_point() {
    assert_tolerance_proportional("Adams fixed-point", |r| {
        cvode_error(Integrator::Adams, NonlinearKind::FixedPoint, r)
    });
}

#[test]
fn ida() {
    assert_tolerance_proportional("IDA", ida_error);
}

#[test]
fn one_step_mode_and_stop_time() {
    let mut cv = Cvode::new(Integrator::Bdf, 0.0, &[1.0], |_t, y, dy| {
        dy[0] = -K * y[0];
        Ok(())
    })
    .unwrap();
    cv.set_linear_solver(LinearSolverKind::Dense, PreconditionerKind::None, &Shape::dense(1)).unwrap();
    cv.set_tolerances(1e-8, &Tolerance::Scalar(1e-12)).unwrap();
    cv.set_stop_time(1.0).unwrap();
    let mut steps = 0;
    let mut last = 0.0;
    while last < 1.0 {
        let t = cv.step(10.0).unwrap();
        assert!(t > last, "one-step mode must advance");
        last = t;
        steps += 1;
        assert!(steps < 10_000);
    }
    // The stop time is hit exactly, never passed.
    assert_eq!(last, 1.0);
    assert_eq!(cv.stats().steps, steps);
    assert!(((cv.y()[0] - (-K).exp()) / (-K).exp()).abs() < 2e-7);
}
