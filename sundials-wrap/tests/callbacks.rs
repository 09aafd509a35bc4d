//! Callback errors: a panic in a right-hand side never crosses `extern "C"`,
//! the process survives and the error says where; a recoverable error makes
//! CVODE retry with a smaller step and still reach an accurate answer; a
//! fatal one stops it with CV_RHSFUNC_FAIL.

use std::cell::Cell;
use std::rc::Rc;

use sundials_wrap::{CallbackError, Cvode, Error, Integrator, LinearSolverKind, PreconditionerKind, Shape, Tolerance};

fn decay_with(
    f: impl FnMut(f64, &[f64], &mut [f64]) -> sundials_wrap::CallbackResult + 'static,
) -> Cvode {
    let mut cv = Cvode::new(Integrator::Bdf, 0.0, &[1.0], f).unwrap();
    cv.set_tolerances(1e-8, &Tolerance::Scalar(1e-12)).unwrap();
    cv.set_linear_solver(LinearSolverKind::Dense, PreconditionerKind::None, &Shape::dense(1)).unwrap();
    cv
}

#[test]
fn panicking_rhs_returns_an_error() {
    let mut cv = decay_with(|t, y, dy| {
        if t > 0.5 {
            panic!("model blew up at t = {t}");
        }
        dy[0] = -y[0];
        Ok(())
    });
    let e = cv.solve(1.0).unwrap_err();
    match &e {
        Error::CallbackPanic { func, t, message } => {
            assert_eq!(*func, "CVode");
            assert!(*t > 0.5 && *t < 1.5, "t = {t}");
            assert!(message.contains("model blew up"), "{message}");
        }
        other => panic!("expected CallbackPanic, got {other}"),
    }
    // The solution up to the failure is still there and sane.
    assert!(cv.y()[0] > 0.3 && cv.y()[0] <= 1.0);
}

#[test]
fn recoverable_error_is_retried() {
    let calls = Rc::new(Cell::new(0u32));
    let c = calls.clone();
    let mut cv = decay_with(move |_t, y, dy| {
        c.set(c.get() + 1);
        // Two calls in the middle of the run refuse their state.
        if c.get() == 20 || c.get() == 21 {
            return Err(CallbackError::Recoverable);
        }
        dy[0] = -y[0];
        Ok(())
    });
    cv.solve(2.0).unwrap();
    assert!(calls.get() > 21);
    assert!((cv.y()[0] - (-2.0f64).exp()).abs() < 1e-6);
}

#[test]
fn fatal_error_stops_with_named_flag() {
    let mut cv = decay_with(|t, y, dy| {
        if t > 0.25 {
            return Err(CallbackError::Fatal);
        }
        dy[0] = -y[0];
        Ok(())
    });
    let e = cv.solve(1.0).unwrap_err();
    assert_eq!(e.flag_name(), Some("CV_RHSFUNC_FAIL"), "{e}");
    assert!(e.t().unwrap() > 0.0);
    // The message from SUNDIALS' error handler is kept, not printed.
    assert!(e.to_string().contains("CVode"), "{e}");
}

#[test]
fn invalid_arguments_are_errors() {
    let mut cv = decay_with(|_t, y, dy| {
        dy[0] = -y[0];
        Ok(())
    });
    assert!(cv.set_tolerances(0.0, &Tolerance::Scalar(1e-8)).is_err());
    assert!(cv.set_tolerances(1e-6, &Tolerance::Vector(vec![1.0, 2.0])).is_err());
    assert!(cv.set_linear_solver(LinearSolverKind::Dense, PreconditionerKind::None, &Shape::dense(1)).is_err(), "second linear solver");
    let e = cv.set_max_order(0).unwrap_err();
    assert_eq!(e.flag_name(), Some("CV_ILL_INPUT"), "{e}");
}
