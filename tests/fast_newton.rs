//! The optimised Newton solver for CVODE's BDF with the band solver
//! (`gs_fast_newton`, installed by `Cvode::set_linear_solver`) takes the
//! iterates of SUNDIALS' own SUNNonlinSol_Newton to the bit: it solves
//! `A x = r` in place and subtracts `x` where SUNDIALS' solves `A x = -r`
//! and adds, scales the correction after a change of gamma as CVODE's
//! linear-solver interface does, and retries with a fresh Jacobian on the
//! same conditions. So the coupled model's start from rest (the Jacobian
//! changes within steps, Newton fails and retries, the step and gamma
//! change all the time) must give the same steps, counters and states.


mod common;

#[test]
fn fast_newton_takes_sundials_newtons_steps() {
    // 200 cells: the two-chain band LU; 40: the one-chain LU (n < 64). With
    // SUNDIALS' default ages of the Jacobian and the iteration matrix:
    // convergence failures, so the retries with a fresh Jacobian run too.
    for (cells, stale) in [("grid.cells=200", false), ("grid.cells=40", false), ("grid.cells=200", true), ("grid.cells=40", true)] {
        let mut sets = vec![cells, "solver.rtol=1e-6", "solver.atol=1e-8", "solver.atol_phi=1e-9"];
        if stale {
            sets.extend(["solver.lsetup_frequency=20", "solver.jac_eval_frequency=51", "solver.delta_gamma_max=0.3"]);
        }
        let c = common::case("fig3-rd2", &sets);
        let p = granstokes::integration::Problem::new(&c.scene().unwrap());
        let run = |sundials: bool| {
            let system = granstokes::integration::ModelSystem::new(&p.disc, std::sync::Arc::new(granstokes::integration::Unwatched));
            let mut cv = sundials_wrap::build_cvode(system, &granstokes::integration::start_of(&p), &p.scene.solver).unwrap();
            assert!(cv.fast_newton(), "{cells}: the optimised Newton is installed for BDF + band");
            if sundials {
                cv.use_sundials_newton().unwrap();
                assert!(!cv.fast_newton());
            }
            let mut states = Vec::new();
            for &t in &[1e-3, 1e-1, 1.0, 10.0] {
                cv.solve(t).unwrap();
                states.push(cv.y().to_vec());
            }
            (states, cv.stats())
        };
        let ((ys, ss), (yf, sf)) = (run(true), run(false));
        let cells = format!("{cells}{}", if stale { ", SUNDIALS' setup ages" } else { "" });
        eprintln!("{cells}: SUNDIALS' Newton {} steps, {} iterations, {} convergence failures, {} setups; the optimised {}, {}, {}, {}", ss.steps, ss.nonlin_iters, ss.nonlin_conv_fails, ss.lin_setups, sf.steps, sf.nonlin_iters, sf.nonlin_conv_fails, sf.lin_setups);
        assert!(ss.err_test_fails > 0 && (!stale || ss.nonlin_conv_fails > 0), "{cells}: the run exercises the failures: {ss:?}");
        assert_eq!(
            (ss.steps, ss.rhs_evals, ss.nonlin_iters, ss.nonlin_conv_fails, ss.lin_setups, ss.jac_evals, ss.err_test_fails),
            (sf.steps, sf.rhs_evals, sf.nonlin_iters, sf.nonlin_conv_fails, sf.lin_setups, sf.jac_evals, sf.err_test_fails),
            "{cells}"
        );
        for (a, b) in ys.iter().zip(&yf) {
            assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()), "{cells}: the states differ");
        }
    }
}
