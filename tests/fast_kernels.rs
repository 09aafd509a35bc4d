//! The optimised vector and band-LU kernels of sundials-wrap
//! (`solver.kernels = "optimised"`, the default) solve the same
//! problem as Debian's SUNDIALS kernels, for CVODE and IDA with the band
//! solver on the coupled model (whose Jacobian is not diagonally dominant,
//! so the LU pivots).
//!
//! They are not the same arithmetic: the LU solve multiplies by the pivots'
//! reciprocals, with U stored divided by them (unit diagonal), and may fuse
//! multiply-adds, and the weighted norms sum in four partial sums. So the
//! two runs agree to rounding only at first; the integrators then take
//! slightly different steps, and the runs must agree to the integration
//! error (rtol 1e-8: within ten times rtol at every output time; measured
//! 6.6e-9 for BDF and 4.6e-8 for IDA) with about the same work: step counts
//! at one tolerance scatter under rounding-level changes (measured 1 % apart
//! for BDF, 15 % for IDA; 5 % and 11 % for IDA with earlier kernels), so
//! within 25 %. A wrong factorisation or solve would stall Newton's
//! iteration or move the solution by far more.

mod common;

/// Each setting installs what it says: the optimised kernels into the
/// integrator's objects (read from its state vector's ops table, as
/// sundials-wrap's kernel tests read every object's), SUNDIALS' own with
/// `solver.kernels = "sundials"`, for CVODE and IDA; and `Ran` records them.
#[test]
fn the_kernels_asked_for_are_installed() {
    use std::sync::Arc;
    use sundials_wrap::Kernels;
    for integrator in ["bdf", "ida", "adams"] {
        for kernels in [Kernels::Optimised, Kernels::Sundials] {
            let c = common::case("fig3-rd2", &["grid.cells=20", &format!("solver.integrator={integrator}")]);
            let mut scene = c.scene().unwrap();
            scene.solver.kernels = kernels;
            let p = granstokes::integration::Problem::new(&scene);
            let s = granstokes::integration::integrator(&p, Arc::new(granstokes::integration::Unwatched)).unwrap();
            assert!(sundials_wrap::fast::BUILT, "the test suite runs with the kernels built (the default feature)");
            assert_eq!(s.kernels(), kernels, "{integrator}: asked for {kernels:?}");
            assert_eq!(granstokes::integration::Ran::of(&p).options.kernels, kernels);
        }
    }
}

fn run(case: &granstokes::io::Case, plain: bool) -> granstokes::integration::Outcome {
    let mut scene = case.scene().unwrap();
    scene.solver.kernels = if plain { sundials_wrap::Kernels::Sundials } else { sundials_wrap::Kernels::Optimised };
    let p = granstokes::integration::Problem::new(&scene);
    let o = granstokes::integration::simulate_quiet(&p).unwrap();
    assert!(o.ok(), "{:?}", o.error);
    o
}

#[test]
fn fast_kernels_solve_what_sundials_solves() {
    for integrator in ["bdf", "ida"] {
        let c = common::case("fig3-rd2", &["grid.cells=50", "solver.rtol=1e-8", "solver.atol=1e-10", &format!("solver.integrator={integrator}")]);
        let (op, of) = (run(&c, true), run(&c, false));
        assert!(op.ok() && of.ok(), "{integrator}: both runs finish");
        assert_eq!(op.snapshots.len(), of.snapshots.len());
        let mut worst = 0.0f64;
        for (a, b) in op.snapshots.iter().zip(&of.snapshots) {
            let d = a.y.iter().zip(&b.y).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(d <= 1e-7, "{integrator}: at t_hat {} the states differ by {d:e}", a.t_hat);
            worst = worst.max(d);
        }
        let (sp, sf) = (&op.stats, &of.stats);
        eprintln!("{integrator}: states differ by {worst:.2e} at most; steps {} (Debian's) against {}", sp.steps, sf.steps);
        let near = |a: i64, b: i64| (a - b).abs() as f64 <= 0.25 * a as f64;
        assert!(near(sp.steps, sf.steps) && near(sp.rhs_evals, sf.rhs_evals), "{integrator}: {sp:?} against {sf:?}");
    }
}
