//! diffsol peer of granstokes for `make bench-peers` (docs/performance.md).
//!
//! The same semi-discrete system as granstokes (src/fv.rs, called through the
//! library: the same right-hand side and analytic Jacobian), integrated by
//! diffsol's BDF with faer's sparse LU in two forms: the analytic
//! Jacobian–vector product (from which diffsol colours and assembles its
//! sparse Jacobian), and a finite-difference product of the right-hand side
//! (what a user without a Jacobian writes); and by its one-step methods with
//! the analytic product: the SDIRKs TR-BDF2 and ESDIRK34 (faer sparse LU)
//! and the explicit Tsit45. The tolerance ladder is walked
//! from loose to tight until the error against the reference of
//! problem.json reaches the target; that tolerance is timed REPEATS times
//! (median), and problem.json's `extra_rungs` tighter rungs are run once
//! each (for the fit of time against error in table.py). Writes diffsol.json.
//!
//!     diffsol-peer OUT_DIR

use std::cell::{Cell, RefCell};
use std::rc::Rc;
use std::time::Instant;

use diffsol::{FaerSparseLU, FaerSparseMat, OdeBuilder, OdeSolverMethod, Vector};
use granstokes::io::Case;
use granstokes::integration::Problem;
use serde_json::{json, Value};

type M = FaerSparseMat<f64>;
type LS = FaerSparseLU<f64>;

/// Steps allowed per solve (diffsol counts them over the whole solve).
const MAX_STEPS: usize = 100_000;

struct RunResult {
    ok: bool,
    flag: Option<String>,
    t_reached: f64,
    states: Vec<Vec<f64>>,
    wall: f64,
    rhs: usize,
    steps: usize,
}

/// diffsol's methods.
#[derive(Clone, Copy)]
enum Method {
    Bdf,
    TrBdf2,
    Esdirk34,
    Tsit45,
}

/// Steps `s` to each output time and interpolates there: the flag of a
/// failure, the states, the time reached and the steps.
fn drive<'a, Eqn, S>(mut s: S, times: &[f64], states: &mut Vec<Vec<f64>>) -> (Option<String>, f64, usize)
where
    Eqn: diffsol::OdeEquations<T = f64, V = diffsol::FaerVec<f64>> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    let mut flag = None;
    'outer: for &t in times {
        while s.state().t < t {
            if let Err(e) = s.step() {
                flag = Some(format!("step: {e}"));
                break 'outer;
            }
        }
        match s.interpolate(t) {
            Ok(y) => states.push(y.clone_as_vec()),
            Err(e) => {
                flag = Some(format!("interpolate: {e}"));
                break;
            }
        }
    }
    (flag, s.state().t, s.get_statistics().number_of_steps)
}

fn solve(p: &Problem, times: &[f64], rtol: f64, atol: &[f64], fd: bool, method: Method) -> RunResult {
    let d = Rc::new(p.disc.clone());
    let n = d.len();
    let count = Rc::new(Cell::new(0usize));
    let (d1, d2, c1, c2) = (d.clone(), d.clone(), count.clone(), count.clone());
    let scratch = RefCell::new((vec![0.0; n], vec![0.0; n], vec![0.0; n]));
    let y0 = p.y0.clone();
    let t0 = Instant::now();
    let built = OdeBuilder::<M>::new()
        .rtol(rtol)
        .atol(atol.to_vec())
        .rhs_implicit(
            move |x: &[f64], _p: &[f64], _t: f64, y: &mut [f64]| {
                c1.set(c1.get() + 1);
                d1.rhs(x, y);
            },
            move |x: &[f64], _p: &[f64], _t: f64, v: &[f64], y: &mut [f64]| {
                if !fd {
                    d2.jacobian_times(x, v, y);
                    return;
                }
                // Forward difference along v: (f(x + e v) - f(x)) / e.
                let mut s = scratch.borrow_mut();
                let (xp, f0, f1) = &mut *s;
                let vn = v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                if vn == 0.0 || !vn.is_finite() {
                    // NaN probes (sparsity detection) must propagate.
                    for k in 0..x.len() {
                        xp[k] = x[k] + v[k];
                    }
                    d2.rhs(xp, y);
                    return;
                }
                let xn = x.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                let e = f64::EPSILON.sqrt() * (1.0 + xn) / vn;
                for k in 0..x.len() {
                    xp[k] = x[k] + e * v[k];
                }
                d2.rhs(x, f0);
                d2.rhs(xp, f1);
                c2.set(c2.get() + 2);
                for k in 0..x.len() {
                    y[k] = (f1[k] - f0[k]) / e;
                }
            },
        )
        .init(move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&y0), n)
        .build();
    let mut problem = match built {
        Ok(pr) => pr,
        Err(e) => {
            return RunResult { ok: false, flag: Some(format!("build: {e}")), t_reached: 0.0, states: vec![], wall: 0.0, rhs: 0, steps: 0 }
        }
    };
    // A run that needs more steps than this counts as failed (the FD form at the start from rest).
    problem.ode_options.max_number_timesteps = MAX_STEPS;
    let mut states = vec![p.y0.clone()];
    let run = match method {
        Method::Bdf => problem.bdf::<LS>().map(|s| drive(s, times, &mut states)),
        Method::TrBdf2 => problem.tr_bdf2::<LS>().map(|s| drive(s, times, &mut states)),
        Method::Esdirk34 => problem.esdirk34::<LS>().map(|s| drive(s, times, &mut states)),
        Method::Tsit45 => problem.tsit45().map(|s| drive(s, times, &mut states)),
    };
    let (flag, t_reached, steps) = run.unwrap_or_else(|e| (Some(format!("solver: {e}")), 0.0, 0));
    RunResult { ok: flag.is_none(), flag, t_reached, states, wall: t0.elapsed().as_secs_f64(), rhs: count.get(), steps }
}

/// Max over the output times (after t = 0) of granstokes' own max-norm differences.
fn errors(p: &Problem, states: &[Vec<f64>], reference: &[Vec<f64>]) -> (f64, f64) {
    states.iter().zip(reference).skip(1).fold((f64::NAN, f64::NAN), |(eu, ep), (s, r)| {
        let (a, b) = granstokes::integration::state_difference(p, s, r);
        (eu.max(a), ep.max(b))
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).unwrap_or_else(|| "bench/out".into());
    let pj: Value = serde_json::from_str(&std::fs::read_to_string(format!("{out}/problem.json"))?)?;
    let name = pj["case"].as_str().ok_or("problem.json: case")?;
    let cells = pj["cells"].as_i64().ok_or("problem.json: cells")?;
    let case = Case::load(name, &[("grid.cells".into(), toml::Value::Integer(cells))])?;
    let p = Problem::new(&case.scene()?);
    let f64s = |v: &Value| -> Vec<f64> { v.as_array().map(|a| a.iter().filter_map(Value::as_f64).collect()).unwrap_or_default() };
    let reference: Vec<Vec<f64>> = pj["reference_states"].as_array().ok_or("reference_states")?.iter().map(f64s).collect();
    let times = f64s(&pj["times"]);
    let ladder = f64s(&pj["ladder"]);
    let target = pj["target_error"].as_f64().ok_or("target_error")?;
    let (af, cap) = (pj["atol_factor"].as_f64().unwrap_or(1e-2), pj["velocity_atol_cap"].as_f64().unwrap_or(f64::INFINITY));
    let phi_af = pj["phi_atol_factor"].as_f64().unwrap_or(af);
    let repeats = pj["repeats"].as_u64().unwrap_or(5) as usize;
    let extra = pj["extra_rungs"].as_u64().unwrap_or(0) as usize;
    eprintln!("diffsol peer (diffsol 0.19.0: BDF, TR-BDF2, ESDIRK34 + faer sparse LU; Tsit45): {name}, N = {cells}");
    let mut rows: Vec<Value> = Vec::new();
    let variants = [
        ("bdf-sparse-analytic-jv", false, Method::Bdf),
        ("bdf-sparse-fd-jv", true, Method::Bdf),
        ("tr_bdf2-sparse-analytic-jv", false, Method::TrBdf2),
        ("esdirk34-sparse-analytic-jv", false, Method::Esdirk34),
        ("tsit45", false, Method::Tsit45),
    ];
    for (variant, fd, method) in variants {
        let (mut chosen, mut past) = (None, 0);
        for &rtol in &ladder {
            if chosen.is_some() {
                if past == extra {
                    break;
                }
                past += 1;
            }
            let atol: Vec<f64> = (0..p.disc.len()).map(|k| if p.disc.is_velocity(k) { (af * rtol).min(cap) } else { phi_af * rtol }).collect();
            let r = solve(&p, &times, rtol, &atol, fd, method);
            let (eu, ep) = if r.states.len() > 1 { errors(&p, &r.states, &reference) } else { (f64::NAN, f64::NAN) };
            eprintln!(
                "diffsol peer: {variant:<24} rtol {rtol:.2e}: {}, error u {eu:.2e} phi {ep:.2e}, {:.3} s, {} steps, {} RHS",
                if r.ok { "ok".to_string() } else { format!("FAILED at t = {:.3e} ({})", r.t_reached, r.flag.clone().unwrap_or_default()) },
                r.wall, r.steps, r.rhs
            );
            rows.push(json!({
                "peer": "diffsol", "variant": variant, "rtol": rtol, "ok": r.ok, "flag": r.flag, "t_reached": r.t_reached,
                "error_u_hat": eu, "error_phi": ep, "wall_seconds": r.wall, "rhs_evals": r.rhs, "steps": r.steps, "timed": false,
            }));
            if !r.ok {
                break;
            }
            if chosen.is_none() && eu.max(ep) <= target {
                chosen = Some((rows.len() - 1, rtol, atol));
            }
        }
        if let Some((at, rtol, atol)) = chosen {
            // A run of over a second varies by a few per cent from run to run: three repeats
            // (as SciPy's) are enough there.
            let first = solve(&p, &times, rtol, &atol, fd, method).wall;
            let n = if first > 1.0 { repeats.min(3) } else { repeats };
            let mut walls: Vec<f64> = std::iter::once(first).chain((1..n).map(|_| solve(&p, &times, rtol, &atol, fd, method).wall)).collect();
            walls.sort_by(f64::total_cmp);
            let row = &mut rows[at];
            row["timed"] = json!(true);
            row["wall_seconds"] = json!(walls[walls.len() / 2]);
            row["wall_all"] = json!(walls);
        }
    }
    std::fs::write(format!("{out}/diffsol.json"), serde_json::to_string_pretty(&rows)?)?;
    eprintln!("diffsol peer: wrote {out}/diffsol.json");
    Ok(())
}
