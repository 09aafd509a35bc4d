//! Cost against grid size (docs/performance.md; `make bench-scaling`),
//! fig3-rd2 with CVODE BDF + analytic Jacobian at rtol 1e-6 (atol 1e-8):
//!
//! - whole solves to t_hat = 1e5 for N = 100 … WHOLE_MAX (default 100 000),
//!   band and KLU, dense up to 400 cells;
//! - the cost of a step: the first STEPS (300) steps from rest, band and
//!   KLU, for N = 100 … MAX_CELLS (default 100 000).
//!
//! Prints wall time, steps and time per step and unknown, fits `wall ∝ N^k`
//! per linear solver (least squares in log–log), and writes
//! OUT_DIR/scaling.csv and the scaling chart.
//!
//!     cargo run --release --example scaling -- [OUT_DIR] [MAX_CELLS] [WHOLE_MAX]

use std::path::PathBuf;
use std::time::Instant;

use granstokes::io::Case;
use granstokes::io::{save, Axis, LineChart, Panel, Series, Style};
use granstokes::integration::{simulate_quiet, Problem};
use granstokes::io::write_rows;
use sundials_wrap::MethodChoice;

const STEPS: i64 = 300;
/// Dense LU is O(N^3) per factorisation (and Debian's is unoptimised): 200 cells take seconds.
const DENSE_MAX: usize = 400;

/// The CPU's model name (Linux), for the printed header.
fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| t.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split(':').nth(1)).map(|m| m.trim().to_string()))
        .unwrap_or_else(|| "unknown".into())
}

#[derive(serde::Serialize)]
struct Row {
    /// `whole` (to t_hat = 1e5) or `steps` (the first STEPS steps).
    kind: String,
    method: String,
    cells: usize,
    unknowns: usize,
    ok: bool,
    steps: i64,
    rhs_evals: i64,
    jac_evals: i64,
    wall_seconds: f64,
    micros_per_step_per_unknown: f64,
    /// The threads the kernels used (solve::kernel_threads).
    threads: usize,
}

/// Least-squares slope of log(y) against log(x).
fn slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = pts.iter().map(|(x, y)| (x.ln(), y.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = PathBuf::from(args.first().map(String::as_str).unwrap_or("bench/out"));
    let max: usize = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(100_000);
    std::fs::create_dir_all(&out)?;
    let whole_max: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(100_000);
    let grid = [100usize, 200, 400, 800, 1_000, 1600, 3200, 10_000, 31_623, 100_000];
    let mut rows = Vec::new();
    println!("CPU: {}, {} cores", cpu_model(), std::thread::available_parallelism().map_or(1, |n| n.get()));
    println!("{:<6} {:<10} {:>8} {:>9} {:>8} {:>9} {:>12} {:>16} {:>7}", "kind", "method", "cells", "unknowns", "steps", "jac", "wall (s)", "µs/step/unknown", "threads");
    for kind in ["whole", "steps"] {
        for m in ["bdf-band", "bdf-klu", "bdf-dense"] {
            let cap = match (kind, m) {
                (_, "bdf-dense") => DENSE_MAX,
                ("whole", _) => whole_max,
                _ => max,
            };
            for &n in grid.iter().filter(|&&n| n <= max.min(cap)) {
                let sets = [
                    ("grid.cells".to_string(), toml::Value::Integer(n as i64)),
                    ("solver.rtol".to_string(), toml::Value::Float(1e-6)),
                    ("solver.atol".to_string(), toml::Value::Float(1e-8)),
                ];
                let mut scene = Case::load("fig3-rd2", &sets)?.scene()?.with_method(&MethodChoice::parse(m)?)?;
                if kind == "steps" {
                    // Stops with TOO_MUCH_WORK after STEPS steps (no automatic
                    // restarts): what is timed is those steps.
                    scene.solver.max_steps = STEPS;
                    scene.solver.recoveries = 0;
                    scene.times = vec![1e5];
                }
                let p = Problem::new(&scene);
                let threads = granstokes::integration::kernel_threads(&p.disc, &p.scene);
                let t0 = Instant::now();
                let o = simulate_quiet(&p)?;
                let wall = t0.elapsed().as_secs_f64();
                let per = 1e6 * wall / (o.stats.steps.max(1) as f64 * p.disc.len() as f64);
                let ok = if kind == "steps" { o.stats.steps == STEPS } else { o.ok() };
                println!(
                    "{kind:<6} {m:<10} {n:>8} {:>9} {:>8} {:>9} {wall:>12.3} {per:>16.3} {threads:>7}{}",
                    p.disc.len(),
                    o.stats.steps,
                    o.stats.jac_evals,
                    if ok { String::new() } else { format!("  FAILED at t_hat {:.3e}", o.t_hat_reached) }
                );
                rows.push(Row {
                    kind: kind.into(),
                    method: m.into(),
                    cells: n,
                    unknowns: p.disc.len(),
                    ok,
                    steps: o.stats.steps,
                    rhs_evals: o.stats.rhs_evals,
                    jac_evals: o.stats.jac_evals,
                    wall_seconds: wall,
                    micros_per_step_per_unknown: per,
                    threads,
                });
            }
        }
    }
    write_rows(&out.join("scaling.csv"), &rows, true)?;
    let mut panels = Vec::new();
    for (kind, title) in [("whole", "whole solves to t_hat = 1e5"), ("steps", "the first 300 steps")] {
        let mut series = Vec::new();
        for (k, m) in ["bdf-band", "bdf-klu", "bdf-dense"].iter().enumerate() {
            let sel: Vec<&Row> = rows.iter().filter(|r| r.kind == kind && r.method == *m && r.ok).collect();
            let pts: Vec<(f64, f64)> = sel.iter().map(|r| (r.cells as f64, r.wall_seconds)).collect();
            if pts.len() >= 2 {
                let s = slope(&pts);
                let steps: Vec<(f64, f64)> = sel.iter().map(|r| (r.cells as f64, r.steps as f64)).collect();
                println!("{kind} {m}: wall time ∝ N^{s:.2} (fit over N = {} … {}); steps ∝ N^{:.2}", pts[0].0, pts[pts.len() - 1].0, slope(&steps));
                series.push(Series::new(&format!("{m}: N^{s:.2}"), pts, Style::LineMarkers, Some(k)));
                // From N = 1 000 on: the growth and the spread of the cost
                // per step and unknown.
                let big: Vec<&&Row> = sel.iter().filter(|r| r.cells >= 1_000).collect();
                if big.len() >= 2 {
                    let pb: Vec<(f64, f64)> = big.iter().map(|r| (r.cells as f64, r.wall_seconds)).collect();
                    let per: Vec<f64> = big.iter().map(|r| 1e3 * r.micros_per_step_per_unknown).collect();
                    let (lo, hi) = (per.iter().cloned().fold(f64::INFINITY, f64::min), per.iter().cloned().fold(0.0, f64::max));
                    println!(
                        "{kind} {m}: from N = 1 000 to {}: wall time ∝ N^{:.2}; {lo:.0} to {hi:.0} ns per step and unknown ({:.2}x)",
                        pb[pb.len() - 1].0,
                        slope(&pb),
                        hi / lo
                    );
                }
            }
        }
        if let Some(first) = rows.iter().find(|r| r.kind == kind && r.method == "bdf-band") {
            let (n0, w0) = (first.cells as f64, first.wall_seconds);
            let n1 = rows.iter().filter(|r| r.kind == kind && r.method == "bdf-band").map(|r| r.cells).max().unwrap_or(first.cells) as f64;
            series.push(Series::new("N^1 (linear)", vec![(n0, w0), (n1, w0 * n1 / n0)], Style::Dashed, None));
        }
        let chart = LineChart::new(&format!("fig3-rd2, BDF, rtol 1e-6: {title}"), Axis::log("cells N"), Axis::log("wall time (s)"), series);
        panels.push(Panel::Line(chart.legend(granstokes::io::Corner::UpperLeft)));
    }
    save(&out.join("scaling"), &panels, 640, 520)?;
    println!("wrote {}/scaling.csv, scaling.svg, scaling.png", out.display());
    Ok(())
}
