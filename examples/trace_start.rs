//! Diagnostic: follows CVODE step by step through the start from rest of a
//! case (default fig3-rd2) and prints, every 50 steps and at convergence
//! failures, the step size, the order, and the cell whose weighted local
//! error is largest, with its velocity and inertial number. This is how the
//! start-up cost described in docs/numerics.md was traced to cells sitting at the
//! yield-like transition of mu(I) (I close to I_min).
//!
//!     cargo run --release --example trace_start -- [CASE] [KEY=VALUE ...]
//!
//! `TRACE_END=T` follows the steps to `t_hat = T` instead of the first
//! output time (the first step is still chosen for the first output time, as
//! in a run); `TRACE_AT=K` prints the cells (`TRACE_CELLS=A..B`, default
//! all) after step K: velocity, concentration, I, the right-hand side and
//! the weighted local errors (the two-field models).

use granstokes::io::{parse_set, Case};
use granstokes::integration::{start_of, ModelSystem, Problem};

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let name = if args.first().is_some_and(|a| !a.contains('=')) { args.remove(0) } else { "fig3-rd2".into() };
    let sets: Vec<_> = args.iter().map(|s| parse_set(s).expect("KEY=VALUE")).collect();
    let case = Case::load(&name, &sets).unwrap_or_else(|e| panic!("{e}"));
    let scene = case.scene().unwrap_or_else(|e| panic!("{e}"));
    let p = Problem::new(&scene);
    let d = &p.disc;
    let mut cv = sundials_wrap::build_cvode(ModelSystem::new(d, std::sync::Arc::new(granstokes::integration::Unwatched)), &start_of(&p), &scene.solver).unwrap();
    let t_end = std::env::var("TRACE_END").ok().map(|v| v.parse::<f64>().unwrap()).unwrap_or(case.output.times[0]);
    let trace_at: Option<i64> = std::env::var("TRACE_AT").ok().and_then(|v| v.parse().ok());
    let (a, b) = std::env::var("TRACE_CELLS")
        .ok()
        .and_then(|v| v.split_once("..").map(|(a, b)| (a.parse().unwrap_or(0), b.parse().unwrap_or(d.n))))
        .unwrap_or((0, d.n));
    let mut last_fails = 0;
    for k in 0..20_000 {
        let t = match cv.step(if k == 0 { case.output.times[0] } else { t_end }) {
            Ok(t) => t,
            Err(e) => {
                println!("stopped: {e}");
                break;
            }
        };
        let s = cv.stats();
        let fails = s.nonlin_conv_fails - last_fails;
        last_fails = s.nonlin_conv_fails;
        if k % 50 == 0 || fails > 0 && k % 5 == 0 || t >= t_end {
            let le = cv.weighted_local_errors().unwrap();
            let imax = (0..le.len()).max_by(|&a, &b| le[a].abs().partial_cmp(&le[b].abs()).unwrap()).unwrap_or(0);
            let cell = imax * d.n / d.len();
            let c = d.cells(cv.y())[cell];
            println!(
                "step {:>6} t_hat {:.4e} h {:.3e} order {} conv-fails {} worst cell {:>4} u_hat {:.3e} I {:.3e}",
                s.steps, t, s.last_step, s.last_order, fails, cell, c.u_hat, c.inertial_number
            );
        }
        if trace_at == Some(s.steps) {
            let y = cv.y();
            let mut f = vec![0.0; y.len()];
            d.rhs(y, &mut f);
            let le = cv.weighted_local_errors().unwrap();
            let cs = d.cells(y);
            for i in a..b.min(d.n) {
                let c = cs[i];
                println!(
                    "  cell {i} u_hat {:.6e} phi {:.6e} I {:.3e} du/dt {:.3e} dphi/dt {:.3e} weighted local error u {:.2e} phi {:.2e}",
                    c.u_hat,
                    c.phi,
                    c.inertial_number,
                    f[2 * i],
                    f[2 * i + 1],
                    le[2 * i],
                    le[2 * i + 1]
                );
            }
        }
        if t >= t_end {
            break;
        }
    }
}
