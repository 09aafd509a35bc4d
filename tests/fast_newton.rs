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

/// The staggered sensitivities' optimised Newton (`gs_fast_newton_sens`,
/// attached by `Cvode::set_sensitivities` beside the state's) takes the
/// iterates of CVODES' own (SUNNonlinSol_NewtonSens through cvLsSolve) to
/// the bit, and with it the state's: both Newton solvers scale their
/// solves by gamma over gamma at the last setup, which either of them may
/// ask for (a sensitivity convergence failure sets the iteration matrix up
/// again), so they keep it in one place. fig3-rd2 with `d/d chi_mu`,
/// with and without the sensitivities in the error test; SUNDIALS'
/// solvers put back before the sensitivities are set, or after.
#[test]
fn fast_sensitivity_newton_takes_cvodes_steps() {
    let c = common::case("fig3-rd2", &["grid.cells=200"]);
    let sp = std::rc::Rc::new(granstokes::commands::sensitivity::problem(&c, &["mixture.chi_mu".to_string()]).unwrap());
    let p = &sp.problem;
    let d = &p.disc;
    for error_control in [false, true] {
        let run = |sundials: Option<bool>| {
            let system = granstokes::integration::ModelSystem::new(d, std::sync::Arc::new(granstokes::integration::Unwatched));
            let mut cv = sundials_wrap::build_cvode(system, &granstokes::integration::start_of(p), &p.scene.solver).unwrap();
            if sundials == Some(true) {
                cv.use_sundials_newton().unwrap();
            }
            let mut settings = sundials_wrap::SensSettings::new(sp.params.iter().map(|q| q.scale).collect());
            settings.error_control = error_control;
            let (model, mut scratch) = (sp.clone(), vec![0.0; d.len()]);
            let mut dfdp = vec![vec![0.0; d.len()]; 1];
            cv.set_sensitivities(&sp.s0(), &settings, move |_t, y, _yd, s, out| {
                model.df_dp(y, &mut dfdp, &mut scratch)?;
                model.problem.disc.jacobian_times(y, s[0], out[0]);
                for (o, f) in out[0].iter_mut().zip(&dfdp[0]) {
                    *o += f;
                }
                Ok(())
            })
            .unwrap();
            if sundials == Some(false) {
                cv.use_sundials_newton().unwrap();
            }
            let mut states = Vec::new();
            for &t in &[1e-3, 1e-1, 1.0, 10.0] {
                cv.solve(t).unwrap();
                states.push((cv.y().to_vec(), cv.sensitivities().unwrap().unwrap()));
            }
            (states, cv.stats())
        };
        let (fast, before, after) = (run(None), run(Some(true)), run(Some(false)));
        let s = &fast.1;
        eprintln!("error control {error_control}: {} steps, {} sensitivity iterations, {} sensitivity convergence failures, {} setups", s.steps, s.sens_nonlin_iters, s.sens_nonlin_conv_fails, s.lin_setups);
        assert!(s.sens_nonlin_conv_fails > 0 || error_control, "the run exercises the sensitivities' setups: {s:?}");
        for (what, other) in [("SUNDIALS' solvers from the start", &before), ("SUNDIALS' solvers put back after", &after)] {
            let o = &other.1;
            assert_eq!(
                (s.steps, s.rhs_evals, s.nonlin_iters, s.lin_setups, s.jac_evals, s.err_test_fails, s.sens_rhs_evals, s.sens_nonlin_iters, s.sens_nonlin_conv_fails, s.sens_err_test_fails),
                (o.steps, o.rhs_evals, o.nonlin_iters, o.lin_setups, o.jac_evals, o.err_test_fails, o.sens_rhs_evals, o.sens_nonlin_iters, o.sens_nonlin_conv_fails, o.sens_err_test_fails),
                "error control {error_control}, {what}"
            );
            for ((ya, sa), (yb, sb)) in fast.0.iter().zip(&other.0) {
                assert!(ya.iter().zip(yb).all(|(x, y)| x.to_bits() == y.to_bits()), "error control {error_control}, {what}: the states differ");
                assert!(sa[0].iter().zip(&sb[0]).all(|(x, y)| x.to_bits() == y.to_bits()), "error control {error_control}, {what}: the sensitivities differ");
            }
        }
    }
}
