//! Forward sensitivities through `build_sensitive` (CVODES, IDAS) on the
//! heat equation with two parameters (`testproblems::ParamHeat`: the
//! diffusivity, which enters `f`, and the initial amplitude, which enters
//! only `y0`), whose sensitivities are exact: every linear solver reaches
//! them within the bound of `stepper.rs` (twenty times rtol, relative to
//! the largest), also across a restart at the state reached; the
//! sensitivity counters move; integrators without sensitivities and
//! mismatched inputs are refused.

use std::rc::Rc;

use sundials_wrap::testproblems::{max_diff, Heat, ParamHeat};
use sundials_wrap::{build_sensitive, MethodChoice, Parametric, SensSettings, Sensitive, SolverOptions, Start, Tolerance};

const RTOL: f64 = 1e-7;
const BOUND: f64 = 20.0 * RTOL;

fn setup(name: &str) -> (ParamHeat, SolverOptions, Sensitive) {
    let p = ParamHeat { heat: Heat { n: 30 }, kappa: 0.7, a: 2.0 };
    let mut o = SolverOptions::default().with_method(&MethodChoice::parse(name).unwrap());
    o.rtol = RTOL;
    o.max_steps = 100_000;
    let sens = Sensitive { s0: p.initial_sensitivities(), settings: SensSettings::new(vec![p.kappa, p.a]) };
    (p, o, sens)
}

#[test]
fn sensitivities_reach_the_exact_ones() {
    for name in ["bdf-band", "bdf-dense", "bdf-klu", "bdf-gmres", "adams-band", "ida-band", "ida-dense", "ida-klu", "ida-gmres"] {
        let (p, o, sens) = setup(name);
        let y0 = p.initial();
        let start = Start { t0: 0.0, y0: &y0, atol: Tolerance::Scalar(1e-12), threads: 1, first_output: 0.01 };
        let system: Rc<dyn Parametric> = Rc::new(p);
        let mut s = build_sensitive(system, &start, &o, &sens).unwrap();
        assert_eq!(s.sensitivities().unwrap().unwrap(), sens.s0, "{name}: the sensitivities before the first step");
        let mut worst = [0.0f64; 2];
        for (k, t) in [0.01, 0.05, 0.1, 0.2].into_iter().enumerate() {
            s.advance(t).unwrap();
            if k == 1 {
                s.restart_here().unwrap();
            }
            let got = s.sensitivities().unwrap().unwrap();
            for (i, exact) in p.exact_sensitivities(t).iter().enumerate() {
                let scale = exact.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                worst[i] = worst[i].max(max_diff(&got[i], exact) / scale);
            }
        }
        let st = s.stats();
        eprintln!("{name}: relative errors {:.2e} (kappa), {:.2e} (a); {} steps, {} sensitivity evaluations", worst[0], worst[1], st.steps, st.sens_rhs_evals);
        assert!(worst[0] < BOUND && worst[1] < BOUND, "{name}: {worst:?}");
        assert!(st.sens_rhs_evals > 0, "{name}: {st:?}");
    }
}

#[test]
fn what_cannot_integrate_sensitivities_is_refused() {
    let (p, o, sens) = setup("dirk-band");
    let y0 = p.initial();
    let start = Start { t0: 0.0, y0: &y0, atol: Tolerance::Scalar(1e-12), threads: 1, first_output: 0.01 };
    let system: Rc<dyn Parametric> = Rc::new(p);
    let e = build_sensitive(system.clone(), &start, &o, &sens).err().unwrap().to_string();
    assert!(e.contains("integrates no sensitivities"), "{e}");
    let (_, o, mut sens) = setup("bdf-band");
    sens.s0.pop();
    let e = build_sensitive(system.clone(), &start, &o, &sens).err().unwrap().to_string();
    assert!(e.contains("1 initial sensitivities for 2 parameters"), "{e}");
    let (_, o, mut sens) = setup("bdf-band");
    sens.settings.pbar = vec![1.0, 0.0];
    let e = build_sensitive(system, &start, &o, &sens).err().unwrap().to_string();
    assert!(e.contains("scale must be finite and nonzero"), "{e}");
}
