//! Benchmark of the exact steady state against the time integration it
//! checks (docs/performance.md, "The exact steady state"), in one process:
//!
//!     cargo run --release --example steady_bench -- [REPS] [CASE ...]
//!
//! Per case (default: the four peer cases and fig5-chimu0.00, their
//! default grids): the median wall time of the time integration, of the
//! exact steady state on its grid (`steady_state`: concentration and both
//! friction forms), and of a map point (the integration plus its distance
//! from the exact steady state, as `stability` computes it), with the
//! ratios (medians of each repetition's own: the three timed back to back).

use std::time::Instant;

use granstokes::integration::{simulate_quiet, steady_distance, steady_state, Problem};
use granstokes::io::Case;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn timed(reps: usize, mut f: impl FnMut()) -> f64 {
    median(
        (0..reps)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .collect(),
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let reps: usize = args.first().map_or(Ok(7), |s| s.parse())?;
    let default = ["fig3-rd2", "fig2b-lithostatic", "fig4-phi0.5", "fig8-base", "fig5-chimu0.00"];
    let cases: Vec<String> = if args.len() > 1 { args[1..].to_vec() } else { default.iter().map(|s| s.to_string()).collect() };
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string()))
        .unwrap_or_default();
    println!("steady-state benchmark, medians of {reps}; CPU {cpu}");
    println!("{:<20} {:>6} {:>12} {:>12} {:>9} {:>12} {:>9}", "case", "cells", "run (s)", "steady (s)", "÷ run", "point (s)", "÷ run");
    for name in &cases {
        let scene = Case::load(name, &[])?.scene()?;
        let problem = Problem::new(&scene);
        // Each rep times a run, the steady state, and a map point back to
        // back: the ratios are medians of each rep's own (a shared
        // machine's load weighs on all three alike).
        let (mut runs, mut steadies, mut points, mut r_steady, mut r_point) = (vec![], vec![], vec![], vec![], vec![]);
        let mut y = Vec::new();
        for _ in 0..reps {
            let t = Instant::now();
            let o = simulate_quiet(&problem).expect("run");
            let run = t.elapsed().as_secs_f64();
            y = o.last().y.clone();
            let steady = timed(1, || drop(steady_state(&scene)));
            let point = timed(1, || {
                let o = simulate_quiet(&problem).expect("run");
                let _ = steady_distance(&problem, &o.last().y);
            });
            (r_steady.push(steady / run), r_point.push(point / run));
            (runs.push(run), steadies.push(steady), points.push(point));
        }
        let (ep, eu) = steady_distance(&problem, &y);
        println!(
            "{name:<20} {:>6} {:>12.5} {:>12.5} {:>9.3} {:>12.5} {:>9.3}   (final state from the exact: phi {ep:.1e}, u_hat {eu:.1e})",
            scene.cells,
            median(runs),
            median(steadies),
            median(r_steady),
            median(points),
            median(r_point)
        );
    }
    Ok(())
}
