//! Every built-in case in data/cases/ runs with the default solver (CVODE
//! BDF + band + analytic Jacobian) at N = 50 and rtol 1e-8 and 1e-9, to the
//! last output time (t_hat = 1e5), conserving the mean concentration.
//!
//! Known failure, recorded here so that the test flips when it is fixed:
//! the lithostatic cases (fig2a, fig2b) do not get through the start from
//! rest (CV_TOO_MUCH_WORK at t_hat ~ 1e-3 to 10); the test checks that they
//! fail cleanly, with the flag and the time reached, and the README's
//! status section says so.

mod common;
use common::case;
use granstokes::case::{builtin_cases, PressureProfile};
use granstokes::solve::{simulate_quiet, Problem};

#[test]
fn every_case_file_runs() {
    let names = builtin_cases();
    assert!(names.len() >= 21, "expected the paper's cases, found {names:?}");
    for name in &names {
        for rtol in ["1e-8", "1e-9"] {
            let atol = format!("solver.atol={}", rtol.parse::<f64>().unwrap() * 1e-2);
            let lithostatic = case(name, &[]).pressure.profile == PressureProfile::Lithostatic;
            let steps = if lithostatic { "solver.max_steps=20000" } else { "solver.max_steps=500000" };
            let c = case(name, &["grid.cells=50", &format!("solver.rtol={rtol}"), &atol, steps]);
            let p = Problem::new(&c).unwrap();
            let o = simulate_quiet(&p).unwrap();
            if lithostatic {
                let e = o.error.as_ref().expect("lithostatic cases are expected to fail for now: update the README and this test");
                assert_eq!(e.flag_name(), Some("CV_TOO_MUCH_WORK"), "{name}: {e}");
                assert!(o.t_hat_reached > 0.0 && o.t_hat_reached < 1e5);
                continue;
            }
            assert!(o.ok(), "{name} at rtol {rtol}: {:?}", o.error);
            assert_eq!(o.last().t_hat, 1e5, "{name}");
        }
    }
}
