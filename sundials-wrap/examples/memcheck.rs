//! Exercises every SUNDIALS object the wrapper owns (context, vectors,
//! dense/band/sparse matrices, dense/band (one and two chains)/KLU/SPGMR solvers with the band
//! preconditioner, the optimised Newton solver and SUNDIALS' in its place,
//! the fixed-point nonlinear solver, CVODE and IDA, every method that
//! `build` makes through the one interface, CVODES' and IDAS' forward
//! sensitivities (`build_sensitive`), and the error paths), for
//! `make memcheck` to run under valgrind.

use std::rc::Rc;

use sundials_wrap::testproblems::{Dae, Heat, ParamHeat};
use sundials_wrap::{
    build, build_sensitive, Cvode, Ida, Parametric, SensSettings, Sensitive, Integrator, LinearSolverKind as L, MethodChoice, NonlinearKind, PreconditionerKind as P, Shape, SolverOptions, SparsePattern, Start,
    System, Tolerance,
};

fn main() {
    let p = Heat { n: 20 };
    let solvers = [
        (L::Dense, P::None, Shape::dense(20)),
        (L::Band, P::None, Shape::band(20, 1, 1)),
        (L::Klu, P::None, Shape::sparse(SparsePattern::banded(20, 1, 1))),
        (L::Gmres, P::Band, Shape::band(20, 1, 1)),
    ];
    for (kind, prec, shape) in solvers {
        let user = kind != L::Gmres;
        let mut cv = Cvode::new(Integrator::Bdf, 0.0, &p.initial(), p.rhs()).unwrap();
        cv.set_tolerances(1e-6, &Tolerance::Vector(vec![1e-10; 20])).unwrap();
        cv.set_linear_solver(kind, prec, &shape).unwrap();
        if !user {
            // GMRES with a Jacobian-times-vector closure (owned by the callback box).
            let scale = vec![1.0; 20];
            cv.set_jac_times(|_t, _y, _fy| Ok(()), move |_t, _y, _fy, v, jv| {
                let c = 21.0 * 21.0;
                for i in 0..v.len() {
                    let l = if i > 0 { v[i - 1] } else { 0.0 };
                    let r = if i + 1 < v.len() { v[i + 1] } else { 0.0 };
                    jv[i] = scale[i] * c * (l - 2.0 * v[i] + r);
                }
                Ok(())
            })
            .unwrap();
        }
        if user {
            cv.set_jacobian(p.jac()).unwrap();
        }
        cv.solve(0.05).unwrap();
        println!("cvode ok, steps {}", cv.stats().steps);
    }
    // The band LU in two chains (the coupled model's widths 3/3, n >= 64;
    // csrc/band_lu.c) and its workspace.
    let wide = Heat { n: 80 };
    let mut cv = Cvode::new(Integrator::Bdf, 0.0, &wide.initial(), wide.rhs()).unwrap();
    cv.set_linear_solver(L::Band, P::None, &Shape::band(80, 3, 3)).unwrap();
    cv.set_jacobian(wide.jac()).unwrap();
    cv.solve(0.05).unwrap();
    println!("cvode band 3/3 ok, steps {} (the optimised Newton: {})", cv.stats().steps, cv.fast_newton());
    // Two threads for a system of par::PAR_MIN unknowns or more
    // (csrc/pool.c): the pool's thread starts at the first loop that
    // splits and is joined when the integrator is dropped.
    let big = Heat { n: sundials_wrap::par::PAR_MIN + 8 };
    let mut cv = Cvode::new(Integrator::Bdf, 0.0, &big.initial(), big.rhs()).unwrap();
    cv.set_threads(2).unwrap();
    cv.set_linear_solver(L::Band, P::None, &Shape::band(big.n, 3, 3)).unwrap();
    cv.set_jacobian(big.jac()).unwrap();
    cv.solve(1e-9).unwrap();
    println!("cvode on {} threads ok, steps {}", cv.threads(), cv.stats().steps);
    drop(cv);
    // SUNDIALS' Newton in place of the optimised one, which is then freed.
    let mut cv = Cvode::new(Integrator::Bdf, 0.0, &wide.initial(), wide.rhs()).unwrap();
    cv.set_linear_solver(L::Band, P::None, &Shape::band(80, 3, 3)).unwrap();
    cv.use_sundials_newton().unwrap();
    cv.set_jacobian(wide.jac()).unwrap();
    cv.solve(0.05).unwrap();
    println!("cvode band 3/3, SUNDIALS' Newton ok, steps {}", cv.stats().steps);
    let mut fp = Cvode::new(Integrator::Adams, 0.0, &p.initial(), p.rhs()).unwrap();
    fp.set_nonlinear(NonlinearKind::FixedPoint).unwrap();
    fp.set_max_steps(5).unwrap();
    let e = fp.solve(0.05).unwrap_err();
    println!("fixed point: {}", e.flag_name().unwrap_or("?"));
    let mut bad = Cvode::new(Integrator::Bdf, 0.0, &[1.0], |t, y, dy| {
        assert!(t < 0.1, "deliberate panic");
        dy[0] = -y[0];
        Ok(())
    })
    .unwrap();
    bad.set_linear_solver(L::Dense, P::None, &Shape::dense(1)).unwrap();
    println!("panic: {}", bad.solve(1.0).is_err());
    let mut ida = Ida::new(0.0, &[1.0, 5.0], &[0.0, 0.0], Dae::residual).unwrap();
    ida.set_linear_solver(L::Klu, &Shape::sparse(SparsePattern::from_entries(2, [(0, 1), (1, 0)]).unwrap())).unwrap();
    ida.set_jacobian(Dae::jacobian).unwrap();
    ida.set_id(&[1.0, 0.0]).unwrap();
    ida.calc_ic(0.1).unwrap();
    ida.solve(1.0).unwrap();
    let (y, yp) = (ida.y().to_vec(), ida.yp().to_vec());
    ida.reinit(1.0, &y, &yp).unwrap();
    ida.solve(1.5).unwrap();
    println!("ida ok, steps {} after a reinit", ida.stats().steps);
    // IDA's GMRES with a product closure (owned by the callback box).
    let mut f = p.rhs();
    let y0 = p.initial();
    let mut yp0 = vec![0.0; 20];
    f(0.0, &y0, &mut yp0).unwrap();
    let mut rhs = p.rhs();
    let mut ida = Ida::new(0.0, &y0, &yp0, move |t, y, yp, r| {
        rhs(t, y, r)?;
        for k in 0..r.len() {
            r[k] = yp[k] - r[k];
        }
        Ok(())
    })
    .unwrap();
    ida.set_linear_solver(L::Gmres, &Shape::band(20, 1, 1)).unwrap();
    let scale = vec![21.0 * 21.0; 20];
    ida.set_jac_times(
        |_t, _cj, _y, _yp| Ok(()),
        move |_t, cj, _y, _yp, v, jv| {
            for i in 0..v.len() {
                let l = if i > 0 { v[i - 1] } else { 0.0 };
                let r = if i + 1 < v.len() { v[i + 1] } else { 0.0 };
                jv[i] = cj * v[i] - scale[i] * (l - 2.0 * v[i] + r);
            }
            Ok(())
        },
    )
    .unwrap();
    ida.solve(0.05).unwrap();
    println!("ida gmres ok, steps {}", ida.stats().steps);
    // Every method through the one interface (the band array of the exact
    // J v, IDA's iteration matrix and residual from the system), with a
    // restart at the state reached.
    let heat: Rc<dyn System> = Rc::new(Heat { n: 20 });
    for name in [
        "bdf-band", "bdf-dense", "bdf-klu", "bdf-gmres-analytic", "bdf-gmres", "adams-band", "adams-fixedpoint", "ida-band", "ida-klu", "ida-gmres-analytic",
        "erk", "dirk-band", "dirk-dense", "dirk-klu", "dirk-gmres", "dirk-gmres-analytic", "dirk-band:ARKODE_TRBDF2_3_3_2", "imex-band", "imex-gmres-analytic",
        "mri-band", "mri-klu", "dirk-band-arkode:JKT_ESDIRK_4_4_3", "imex-band-arkode", "mri-band-arkode",
    ] {
        let options = SolverOptions::default().with_method(&MethodChoice::parse(name).unwrap());
        let y0 = Heat { n: 20 }.initial();
        let start = Start { t0: 0.0, y0: &y0, atol: Tolerance::Scalar(1e-10), threads: 1, first_output: 0.01 };
        let mut s = build(heat.clone(), &start, &options).unwrap();
        s.advance(0.01).unwrap();
        s.restart_here().unwrap();
        s.advance(0.02).unwrap();
        println!("{name} through build ok, steps {}", s.stats().steps);
    }
    // The filtered control's rejected steps (undone by ARKStepReset) and a
    // run it stops (one rejection allowed): the controller's vectors and
    // the stage record on both paths.
    for max_rejects in [20, 1] {
        let mut options = SolverOptions::default().with_method(&MethodChoice::parse("dirk-band:JKT_ESDIRK_4_4_3").unwrap());
        options.init_step = Some(0.01);
        options.step_max_rejects = Some(max_rejects);
        let y0 = Heat { n: 20 }.initial();
        let start = Start { t0: 0.0, y0: &y0, atol: Tolerance::Scalar(1e-10), threads: 1, first_output: 0.01 };
        let mut s = build(heat.clone(), &start, &options).unwrap();
        match s.advance(0.02) {
            Ok(_) => println!("filtered with rejections ok, {} rejected", s.stats().err_test_fails),
            Err(e) => println!("filtered, one rejection allowed, stopped: {e}"),
        }
    }
    let dae: Rc<dyn System> = Rc::new(Dae);
    let options = SolverOptions::default().with_method(&MethodChoice::parse("ida-dense").unwrap());
    let start = Start { t0: 0.0, y0: &[1.0, 5.0], atol: Tolerance::Scalar(1e-12), threads: 1, first_output: 0.1 };
    let mut s = build(dae, &start, &options).unwrap();
    s.advance(1.0).unwrap();
    println!("the DAE through build ok, y2 = {:.6}", s.y()[1]);
    // Forward sensitivities: the arrays of vectors, the staggered
    // corrector's solver, across a restart; and a refused build.
    let ph = ParamHeat { heat: Heat { n: 20 }, kappa: 0.7, a: 2.0 };
    let system: Rc<dyn Parametric> = Rc::new(ph);
    for name in ["bdf-band", "bdf-klu", "bdf-gmres", "adams-band", "ida-band", "ida-klu", "dirk-band"] {
        let options = SolverOptions::default().with_method(&MethodChoice::parse(name).unwrap());
        let y0 = ph.initial();
        let start = Start { t0: 0.0, y0: &y0, atol: Tolerance::Scalar(1e-10), threads: 1, first_output: 0.01 };
        let sens = Sensitive { s0: ph.initial_sensitivities(), settings: SensSettings::new(vec![0.7, 2.0]) };
        match build_sensitive(system.clone(), &start, &options, &sens) {
            Ok(mut s) => {
                s.advance(0.01).unwrap();
                s.restart_here().unwrap();
                s.advance(0.02).unwrap();
                println!("{name} with sensitivities ok, s[0][0] = {:.6}", s.sensitivities().unwrap().unwrap()[0][0]);
            }
            Err(e) => println!("{name} with sensitivities refused: {e}"),
        }
    }
}
