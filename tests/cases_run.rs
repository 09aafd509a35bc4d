//! Every built-in case in data/cases/ starts from rest and reaches the last
//! output time (t_hat = 1e5) with the default solver (CVODE BDF + band +
//! analytic Jacobian) at rtol 1e-4, 1e-6 and 1e-9 (atol = rtol / 100;
//! the velocity's atol is capped by the creep scale, see
//! `solve::effective_atol`), on a 50-cell grid, conserving the mean
//! concentration.

mod common;
use common::case;
use granstokes::io::builtin_cases;
use granstokes::io::Summary;
use granstokes::integration::{simulate_quiet, Problem};

#[test]
fn every_case_file_runs_at_every_tolerance() {
    let names = builtin_cases();
    assert!(names.len() >= 21, "expected the paper's cases, found {names:?}");
    for name in &names {
        for rtol in [1e-4, 1e-6, 1e-9] {
            let c = case(name, &["grid.cells=50", &format!("solver.rtol={rtol:e}"), &format!("solver.atol={:e}", rtol * 1e-2)]);
            let p = Problem::new(&c.scene().unwrap());
            let o = simulate_quiet(&p).unwrap();
            assert!(o.ok(), "{name} at rtol {rtol:e}: {:?}", o.error);
            assert_eq!(o.last().t_hat, 1e5, "{name}");
            let m0 = Summary::of(&p.disc, &o.snapshots[0]).phi_mean;
            let m1 = Summary::of(&p.disc, o.last()).phi_mean;
            assert!((m1 - m0).abs() < 1e-10, "{name}: mean phi {m0} -> {m1}");
        }
    }
}

/// The default case at the default settings (BDF + band + analytic
/// Jacobian, rtol 1e-8, atol 1e-10, 200 cells) takes the steps `make run`
/// prints, 3 916, and ends at the exact steady state's wall friction:
/// a change of integrator plumbing that moves a step shows here.
#[test]
fn the_default_case_takes_the_steps_make_run_prints() {
    let c = case("fig3-rd2", &["output.per_decade=10"]);
    let p = Problem::new(&c.scene().unwrap());
    let o = simulate_quiet(&p).unwrap();
    assert!(o.ok(), "{:?}", o.error);
    assert_eq!(o.stats.steps, 3916);
    let wall = Summary::of(&p.disc, o.last()).wall_friction.unwrap();
    assert!((wall - 0.411897).abs() < 5e-6, "wall friction {wall}");
}
