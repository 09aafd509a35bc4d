//! The optimised vector and band-LU kernels of sundials-wrap's C shim
//! (installed unless GRANSTOKES_PLAIN_SUNDIALS is set) give the same
//! solution and the same step sequence as Debian's SUNDIALS kernels, for
//! CVODE and IDA with the band solver on the coupled model (whose Jacobian
//! is not diagonally dominant, so the LU pivots).

mod common;

fn run(case: &granstokes::case::Case, plain: bool) -> (Vec<f64>, sundials_wrap::Stats) {
    // One test in this binary: no other thread reads the variable meanwhile.
    if plain {
        std::env::set_var("GRANSTOKES_PLAIN_SUNDIALS", "1");
    } else {
        std::env::remove_var("GRANSTOKES_PLAIN_SUNDIALS");
    }
    assert_eq!(sundials_wrap::fast_kernels_enabled(), !plain);
    let (_, o) = common::run(case);
    std::env::remove_var("GRANSTOKES_PLAIN_SUNDIALS");
    (o.last().y.clone(), o.stats)
}

#[test]
fn fast_kernels_reproduce_sundials() {
    for integrator in ["bdf", "ida"] {
        let c = common::case("fig3-rd2", &["grid.cells=50", "solver.rtol=1e-6", "solver.atol=1e-8", &format!("solver.integrator={integrator}")]);
        let (yp, sp) = run(&c, true);
        let (yf, sf) = run(&c, false);
        let d = yp.iter().zip(&yf).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        // The same arithmetic in the same order: equal to rounding (measured 0).
        assert!(d <= 1e-12, "{integrator}: states differ by {d}");
        assert_eq!((sp.steps, sp.rhs_evals, sp.jac_evals, sp.err_test_fails), (sf.steps, sf.rhs_evals, sf.jac_evals, sf.err_test_fails), "{integrator}");
    }
}
