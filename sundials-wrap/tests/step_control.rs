//! The program's step control of ARKODE's DIRK methods
//! (`StepControl::Filtered`) against ARKODE's own (`Arkode`, which tests
//! the raw embedded estimate):
//!
//! - on Prothero and Robinson's problem `y' = λ (y − g(t)) + g'(t)` with
//!   `λ = −1e6` (exact solution `g`), where TR-BDF2's raw estimate of the
//!   stiff component grows like `(√2/3) |hλ|` and the filtered one stays
//!   bounded, the filtered control takes at least ten times fewer steps,
//!   and both reach `g` within their tolerance;
//! - a rejected step is undone exactly: a step rejected and retried gives,
//!   bit for bit, the state of a run that took the retried step first;
//! - settings out of range are refused, naming the setting.

use std::rc::Rc;

use sundials_wrap::{build, CallbackResult, ControlSettings, JacMatrix, MethodChoice, SolverOptions, Start, StepControl, System, TimeStepper, Tolerance};

const N: usize = 4;

/// `N` uncoupled copies of the problem, each with its own phase.
struct ProtheroRobinson(f64);

fn g(t: f64, i: usize) -> f64 {
    2.0 + (t + i as f64).sin()
}
fn dg(t: f64, i: usize) -> f64 {
    (t + i as f64).cos()
}

impl System for ProtheroRobinson {
    fn len(&self) -> usize {
        N
    }
    fn rhs(&self, t: f64, y: &[f64], ydot: &mut [f64]) -> CallbackResult {
        for i in 0..N {
            ydot[i] = self.0 * (y[i] - g(t, i)) + dg(t, i);
        }
        Ok(())
    }
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut JacMatrix) -> CallbackResult {
        for i in 0..N {
            jac.add(i, i, self.0);
        }
        Ok(())
    }
    fn bandwidths(&self) -> (usize, usize) {
        (0, 0)
    }
    fn stencil(&self) -> Vec<(usize, usize)> {
        (0..N).map(|i| (i, i)).collect()
    }
}

const RTOL: f64 = 1e-6;
const ATOL: f64 = 1e-10;

fn options(name: &str) -> SolverOptions {
    let mut o = SolverOptions::default().with_method(&MethodChoice::parse(name).unwrap());
    o.rtol = RTOL;
    o.atol = ATOL;
    o.max_steps = 2_000_000;
    o
}

fn stepper(lambda: f64, o: &SolverOptions) -> Box<dyn TimeStepper> {
    let y0: Vec<f64> = (0..N).map(|i| g(0.0, i)).collect();
    let start = Start { t0: 0.0, y0: &y0, atol: Tolerance::Scalar(ATOL), threads: 1, first_output: 1.0 };
    build(Rc::new(ProtheroRobinson(lambda)), &start, o).unwrap()
}

/// Steps to t = 10 and the largest error against `g` at t = 1, 2, …, 10,
/// with `λ = −1e6`.
fn run(name: &str) -> (i64, f64) {
    let mut s = stepper(-1e6, &options(name));
    let mut worst: f64 = 0.0;
    for k in 1..=10 {
        let t = k as f64;
        assert_eq!(s.advance(t).unwrap(), t, "{name}");
        for i in 0..N {
            worst = worst.max((s.y()[i] - g(t, i)).abs() / (RTOL * g(t, i).abs() + ATOL));
        }
    }
    (s.stats().steps, worst)
}

#[test]
fn the_filtered_estimate_lets_trbdf2_take_far_fewer_steps_on_prothero_robinson() {
    let (filtered, e_f) = run("dirk-dense:ARKODE_TRBDF2_3_3_2");
    let (raw, e_r) = run("dirk-dense-arkode:ARKODE_TRBDF2_3_3_2");
    eprintln!("TR-BDF2 on Prothero-Robinson (lambda = -1e6): filtered {filtered} steps, error {e_f:.2} tolerances; ARKODE's raw estimate {raw} steps, error {e_r:.2}");
    assert!(raw >= 10 * filtered, "filtered {filtered} steps, raw {raw}");
    // The exact solution within the tolerance (the error in units of rtol |g| + atol).
    assert!(e_f <= 1.0 && e_r <= 1.0, "errors {e_f} and {e_r} tolerances");
    // And every named L-stable table, filtered, reaches it too.
    for t in ["ARKODE_ESDIRK324L2SA_4_2_3", "ARKODE_ESDIRK436L2SA_6_3_4", "ARKODE_QESDIRK436L2SA_6_3_4", "JKT_ESDIRK_4_4_3"] {
        let (steps, e) = run(&format!("dirk-dense:{t}"));
        assert!(e <= 1.0, "{t}: {steps} steps, error {e} tolerances");
    }
}

#[test]
fn a_rejected_step_is_undone_exactly() {
    // On a mild λ = −1, a first step of 0.5 is rejected (its estimate is far
    // above 1) and retried at the controller's cut h1. One step per call:
    // the run stops after its first accepted step, at h1.
    let mut first = options("dirk-dense:ARKODE_ESDIRK324L2SA_4_2_3");
    first.init_step = Some(0.5);
    first.max_steps = 1;
    let mut a = stepper(-1.0, &first);
    assert_eq!(a.advance(10.0).unwrap_err().flag_name(), Some("ARK_TOO_MUCH_WORK"));
    let sa = a.stats();
    assert!(sa.err_test_fails >= 1 && sa.steps == 1, "the first step was not rejected: {sa:?}");
    let h1 = a.t();
    assert!(h1 > 0.0 && h1 < 0.5 && sa.last_step == h1);
    // A run that starts with h1 takes the same step from the same state:
    // the undone attempt left nothing behind, to the bit.
    let mut fresh = first.clone();
    fresh.init_step = Some(h1);
    let mut b = stepper(-1.0, &fresh);
    assert_eq!(b.advance(10.0).unwrap_err().flag_name(), Some("ARK_TOO_MUCH_WORK"));
    assert_eq!((b.t(), b.stats().err_test_fails), (h1, 0));
    assert!(a.y().iter().zip(b.y()).all(|(x, y)| x.to_bits() == y.to_bits()), "{:?} against {:?}", a.y(), b.y());
    // With one rejection allowed per step, the same start stops at once, at
    // the start and in the start's state, bit for bit.
    let mut strict = first.clone();
    strict.step_max_rejects = Some(1);
    let mut c = stepper(-1.0, &strict);
    assert_eq!(c.advance(10.0).unwrap_err().flag_name(), Some("ARK_ERR_FAILURE"));
    let y0: Vec<f64> = (0..N).map(|i| g(0.0, i)).collect();
    assert_eq!(c.t(), 0.0);
    assert!(c.y().iter().zip(&y0).all(|(x, y)| x.to_bits() == y.to_bits()), "{:?} against {y0:?}", c.y());
}

#[test]
fn settings_out_of_range_are_refused_by_name() {
    let settings: [(fn(&mut SolverOptions), &str); 4] = [
        (|o: &mut SolverOptions| o.step_safety = Some(1.5), "step_safety"),
        (|o: &mut SolverOptions| o.step_growth = Some(1.0), "step_growth"),
        (|o: &mut SolverOptions| o.step_hold = Some(50.0), "step_hold"),
        (|o: &mut SolverOptions| o.step_max_rejects = Some(0), "step_max_rejects"),
    ];
    for (set, key) in settings {
        let mut o = options("dirk-band");
        set(&mut o);
        assert_eq!(o.validate(false).unwrap_err().key, key);
    }
    assert!(MethodChoice::parse("bdf-band-arkode").unwrap_err().contains("for dirk, imex and mri"));
    let m = MethodChoice::parse("imex-klu-arkode:ARKODE_ARK324L2SA_DIRK_4_2_3").unwrap();
    assert_eq!(m.control, StepControl::Arkode);
    assert_eq!(m.name(), "imex-klu-arkode:ARKODE_ARK324L2SA_DIRK_4_2_3");
    assert_eq!(MethodChoice::parse("dirk-band-filtered").unwrap().name(), "dirk-band");
    ControlSettings::FILTERED.check().unwrap();
}

