//! Diagnostic: the cost and error of solver variants against one reference
//! (CVODE BDF + band at rtol 1e-12), to find where a start from rest spends
//! its steps (docs/performance.md).
//!
//!     cargo run --release --example tune -- CASE CELLS "METHOD[;KEY=VALUE...]" ...
//!
//! Besides case keys, a variant may set `phi_factor=X` or `u_factor=X`:
//! the absolute tolerance of phi (of u_hat) as X rtol instead of 1e-2 rtol
//! (for phi; the capped rule for u_hat).
//!
//! Each variant walks the quarter-decade rtol ladder (atol = 1e-2 rtol) from
//! 1e-4 down to the first rtol whose error is at most 1e-6 (1e-8 at the
//! most), printing steps, RHS evaluations, Jacobians, the wall time (best
//! of 2 after a warm-up) and the errors; with TUNE_DETAIL set, also the
//! errors at each output time and the cell where each is largest; with
//! TUNE_ALL set, every rung from 1e-5 to 1e-8 whatever the errors (and the
//! details at each), then the steps and the time at which a least-squares
//! line through (ln steps, ln error), and one through (ln time, ln error),
//! reaches error 1e-6: a measure of cost at the target that does not hang
//! on where one rung's error happens to fall (the achieved error scatters
//! by a factor of 1.5-4 about that line from rung to rung).

use granstokes::io::{parse_set, Case};
use granstokes::integration::{simulate_quiet, Problem};
use granstokes::commands::sweep::reference;
use granstokes::integration::errors_against;
use sundials_wrap::MethodChoice;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = &args[0];
    let cells: i64 = args[1].parse()?;
    let base = Case::load(name, &[("grid.cells".into(), toml::Value::Integer(cells))])?;
    let (problem, refo, _) = reference(&base, &base.scene()?, 1e-12, 1e-2)?;
    let (all, detail) = (std::env::var("TUNE_ALL").is_ok(), std::env::var("TUNE_DETAIL").is_ok());
    for v in &args[2..] {
        let mut parts = v.split(';');
        let m = MethodChoice::parse(parts.next().unwrap())?;
        let (mut sets, mut phi_factor, mut u_factor) = (Vec::new(), None, None);
        for s in parts {
            match s.split_once('=') {
                Some(("phi_factor", x)) => phi_factor = Some(x.parse::<f64>()?),
                Some(("u_factor", x)) => u_factor = Some(x.parse::<f64>()?),
                _ => sets.push(parse_set(s).expect("KEY=VALUE")),
            }
        }
        let mut rungs: Vec<(f64, f64, f64)> = Vec::new(); // (steps, seconds, error)
        for k in if all { 4 } else { 0 }..17 {
            let rtol = 10f64.powf(-4.0 - 0.25 * k as f64);
            let mut s = sets.clone();
            s.push(("grid.cells".into(), toml::Value::Integer(cells)));
            s.push(("solver.rtol".into(), toml::Value::Float(rtol)));
            s.push(("solver.atol".into(), toml::Value::Float(1e-2 * rtol)));
            if let Some(f) = phi_factor {
                s.push(("solver.atol_phi".into(), toml::Value::Float(f * rtol)));
            }
            if let Some(f) = u_factor {
                s.push(("solver.atol_u".into(), toml::Value::Float(f * rtol)));
            }
            let c = Case::load(name, &s)?.scene()?.with_method(&m)?;
            let p = Problem::new(&c);
            simulate_quiet(&p)?; // warm-up
            let (o, o2) = (simulate_quiet(&p)?, simulate_quiet(&p)?);
            let best = o.integrate_seconds.min(o2.integrate_seconds);
            let (eu, ep, _, _) = errors_against(&problem, &o.snapshots, &refo.snapshots);
            let st = &o.stats;
            println!(
                "{v:<50} rtol {rtol:.1e} {} steps {:>6} rhs {:>6} jac {:>5} setups {:>5} {:.4} s  err {:.2e} {:.2e}",
                if o.ok() { "ok  " } else { "FAIL" },
                st.steps, st.rhs_evals + st.rhs_evals_jac, st.jac_evals, st.lin_setups, best, eu, ep
            );
            if o.ok() {
                rungs.push((st.steps as f64, best, eu.max(ep)));
            }
            let landed = o.ok() && eu <= 1e-6 && ep <= 1e-6;
            if landed || all {
                if detail {
                    for (a, b) in o.snapshots.iter().zip(&refo.snapshots).skip(1) {
                        let (du, dp) = granstokes::integration::state_difference(&problem, &a.y, &b.y);
                        let d = &problem.disc;
                        let worst = |f: &dyn Fn(&[f64], usize) -> f64| (0..d.n).max_by(|&i, &j| (f(&a.y, i) - f(&b.y, i)).abs().total_cmp(&(f(&a.y, j) - f(&b.y, j)).abs())).unwrap();
                        let (wu, wp) = (worst(&|y, i| d.u(y, i)), worst(&|y, i| d.phi(y, i)));
                        println!("    t_hat {:.0e}: steps {:>6}  err u {du:.2e} (cell {wu}) phi {dp:.2e} (cell {wp}, phi {:.3})", a.t_hat, a.steps, d.phi(&b.y, wp));
                    }
                }
                if !all {
                    break;
                }
            }
        }
        if all && rungs.len() > 2 {
            let at_target = |x: &dyn Fn(&(f64, f64, f64)) -> f64| {
                let pts: Vec<(f64, f64)> = rungs.iter().map(|r| (x(r).ln(), r.2.ln())).collect();
                let n = pts.len() as f64;
                let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
                let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
                (mx + (1e-6f64.ln() - my) / slope).exp()
            };
            println!(
                "{v:<50} fitted at error 1e-6: {:.0} steps, {:.4} s",
                at_target(&|r| r.0),
                at_target(&|r| r.1)
            );
        }
    }
    Ok(())
}
