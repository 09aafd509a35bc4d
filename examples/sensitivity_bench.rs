//! Benchmark of the forward sensitivities and of `fit` (docs/performance.md,
//! "Sensitivities and fitting"), in one process, side by side:
//!
//!     cargo run --release --example sensitivity_bench -- [CASE] [REPS]
//!
//! For the case (default fig3-rd2, its default grid and tolerances): the
//! median wall time of a plain run, of a run with p = 1, 2, 3 sensitivities
//! (`mixture.chi_mu`, `segregation.diffusion`, `wall.pressure`) with the
//! sensitivities in the error test and without, and of the 2p plain runs
//! that central differences would need, each as a multiple of the plain
//! run (each the median ratio of pairs run back to back, so that a shared
//! machine's load weighs on both alike); then a two-parameter fit (chi_mu and `segregation.diffusion`) of
//! phi profiles at t_hat = 10, 100, 1000 made at chi_mu = 0.02, A = 0.09,
//! from the case's values, in runs and as a multiple of a plain run to the
//! same times.

use std::rc::Rc;
use std::sync::Arc;
use std::time::Instant;

use granstokes::commands::fit::{fit, Data};
use granstokes::commands::sensitivity::problem;
use granstokes::integration::{simulate_quiet, simulate_sensitive, Problem, Unwatched};
use granstokes::io::Case;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn timed(reps: usize, mut f: impl FnMut()) -> f64 {
    median((0..reps).map(|_| once(&mut f)).collect())
}

fn once(f: &mut impl FnMut()) -> f64 {
    let t = Instant::now();
    f();
    t.elapsed().as_secs_f64()
}

/// `b`'s time as a multiple of `a`'s: the median of the ratios of `reps`
/// pairs run back to back (a shared machine's load then weighs on both
/// alike), and `b`'s median time.
fn paired(reps: usize, mut a: impl FnMut(), mut b: impl FnMut()) -> (f64, f64) {
    let (mut ratios, mut times) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let ta = once(&mut a);
        let tb = once(&mut b);
        ratios.push(tb / ta);
        times.push(tb);
    }
    (median(ratios), median(times))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("fig3-rd2", String::as_str);
    let reps: usize = args.get(1).map_or(Ok(5), |s| s.parse())?;
    let case = Case::load(name, &[])?;
    let cpu = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())).unwrap_or_default();
    println!("sensitivity benchmark: {name}, {} cells, rtol {:e}, medians of {reps}; CPU {cpu}", case.grid.cells, case.solver.options.rtol);
    let plain_problem = Problem::new(&case.scene()?);
    let mut steps = 0;
    let plain = timed(reps, || steps = simulate_quiet(&plain_problem).expect("plain run").stats.steps);
    println!("{:<44} {:>9.4} s {:>7.2}x  {:>7} steps", "plain run", plain, 1.0, steps);
    let all = ["mixture.chi_mu", "segregation.diffusion", "wall.pressure"];
    for p in 1..=all.len() {
        let keys: Vec<String> = all[..p].iter().map(|k| k.to_string()).collect();
        for error_control in [true, false] {
            let mut sp = problem(&case, &keys)?;
            sp.error_control = error_control;
            let sp = Rc::new(sp);
            let mut st = 0;
            let (ratio, t) = paired(reps, || drop(simulate_quiet(&plain_problem)), || st = simulate_sensitive(&sp, Arc::new(Unwatched), &mut |_| Ok(())).expect("sensitivity run").stats.steps);
            let label = format!("p = {p}, error control {}", if error_control { "on" } else { "off" });
            println!("{label:<44} {t:>9.4} s {ratio:>7.2}x  {st:>7} steps   (budget 1 + p = {})", 1 + p);
        }
        println!("{:<44} {:>9.4} s {:>7.2}x", format!("p = {p}, central differences: {} plain runs", 2 * p), 2.0 * p as f64 * plain, 2.0 * p as f64);
    }
    accuracy(&case, &plain_problem, reps)?;
    // The fit: data made at other values, from the case's own.
    let mut short = case.clone();
    short.output.times = vec![10.0, 100.0, 1000.0];
    let truth = short.with_numbers(&[("mixture.chi_mu", 0.02), ("segregation.diffusion", 0.09)])?;
    let tp = Problem::new(&truth.scene()?);
    let o = simulate_quiet(&tp)?;
    let d = &tp.disc;
    let (mut t, mut z, mut phi) = (vec![], vec![], vec![]);
    for s in o.snapshots.iter().skip(1) {
        for i in 0..d.n {
            t.push(s.t_hat);
            z.push((i as f64 + 0.5) / d.n as f64);
            phi.push(d.phi(&s.y, i));
        }
    }
    let data = Data::from_columns("data", vec![("t_hat".into(), t), ("z_hat".into(), z), ("phi_s".into(), phi)])?;
    let short_problem = Problem::new(&short.scene()?);
    let keys = vec!["mixture.chi_mu".to_string(), "segregation.diffusion".to_string()];
    let mut r = None;
    let (ratio, tf) = paired(reps.min(3), || drop(simulate_quiet(&short_problem)), || r = Some(fit(&short, &keys, &data, 30, Arc::new(Unwatched)).expect("fit")));
    let r = r.expect("a fit ran");
    println!(
        "fit of chi_mu, A to phi at t_hat 10, 100, 1000: {tf:.4} s = {ratio:.1} plain runs to t_hat 1000; {} iterations, {} runs, {}; chi_mu {:.9} (0.02), A {:.9} (0.09)",
        r.iterations, r.runs, r.status, r.values[0], r.values[1]
    );
    Ok(())
}

/// The largest difference between two derivative histories (one vector
/// per output time), relative to the largest entry of `reference`.
fn relative_error(got: &[Vec<f64>], reference: &[Vec<f64>]) -> f64 {
    let big = reference.iter().flatten().fold(0f64, |m, v| m.max(v.abs()));
    got.iter().flatten().zip(reference.iter().flatten()).fold(0f64, |m, (a, b)| m.max((a - b).abs())) / big
}

/// What `d/d mixture.chi_mu` costs and how accurate it is, each way: the
/// sensitivities with and without error control, and differences of
/// plain runs (forward: 1 + p runs, central: 2p + 1, each with the run
/// itself) at the case's tolerance
/// and at tighter ones, against the sensitivities at rtol 1e-11 with error
/// control (themselves checked against central differences of runs at
/// rtol 1e-11). Times as multiples of the plain run at the case's rtol.
fn accuracy(case: &Case, plain_problem: &Problem, reps: usize) -> Result<(), Box<dyn std::error::Error>> {
    let key = "mixture.chi_mu";
    let history = |o: &granstokes::integration::Outcome| -> Vec<Vec<f64>> { o.snapshots.iter().map(|s| s.sens.as_ref().map_or_else(|| s.y.clone(), |v| v[0].clone())).collect() };
    let sens_run = |c: &Case, error_control: bool| -> Result<granstokes::integration::Outcome, Box<dyn std::error::Error>> {
        let mut sp = problem(c, &[key.to_string()])?;
        sp.error_control = error_control;
        Ok(simulate_sensitive(&Rc::new(sp), Arc::new(Unwatched), &mut |_| Ok(()))?)
    };
    let at_rtol = |rtol: f64| {
        let mut c = case.clone();
        c.solver.options.rtol = rtol;
        c
    };
    let reference = history(&sens_run(&at_rtol(1e-11), true)?);
    // The reference against central differences of two runs at rtol 1e-11
    // (step 3e-4, where their truncation, as the step squared, and their
    // noise, as its inverse, are both near 4e-7).
    let tight = at_rtol(1e-11);
    let value = case.perturbation(key)?.value;
    let run_at = |c: &Case, v: f64| -> Result<Vec<Vec<f64>>, Box<dyn std::error::Error>> {
        Ok(simulate_quiet(&Problem::new(&c.with_numbers(&[(key, v)])?.scene()?))?.snapshots.into_iter().map(|s| s.y).collect())
    };
    let difference = |hi: &[Vec<f64>], lo: &[Vec<f64>], w: f64| -> Vec<Vec<f64>> { hi.iter().zip(lo).map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y) / w).collect()).collect() };
    let check = difference(&run_at(&tight, value + 3e-4)?, &run_at(&tight, value - 3e-4)?, 6e-4);
    println!();
    println!("d/d {key}, errors relative to the largest derivative, against the sensitivities at rtol 1e-11 with error control");
    println!("(which central differences of runs at rtol 1e-11, step 3e-4, meet to {:.1e}); times as multiples of the plain run at rtol {:e}:", relative_error(&check, &reference), case.solver.options.rtol);
    for error_control in [true, false] {
        let mut err = 0.0;
        let (ratio, _) = paired(reps, || drop(simulate_quiet(plain_problem)), || err = relative_error(&history(&sens_run(case, error_control).expect("sensitivity run")), &reference));
        println!("  {:<58} {ratio:>7.2}x  error {err:.1e}", format!("sensitivities, error control {}", if error_control { "on" } else { "off" }));
    }
    for rtol in [case.solver.options.rtol, 1e-10, 1e-11] {
        let c = at_rtol(rtol);
        let base = run_at(&c, value)?;
        let (ratio, _) = paired(reps.min(3), || drop(simulate_quiet(plain_problem)), || drop(simulate_quiet(&Problem::new(&c.scene().expect("scene")))));
        println!("  runs at rtol {rtol:e} ({ratio:.2}x each): forward differences (the run and one more) {:.2}x, central (the run and two more) {:.2}x", 2.0 * ratio, 3.0 * ratio);
        for step in [1e-3, 1e-4, 1e-5] {
            let hi = run_at(&c, value + step)?;
            let forward = relative_error(&difference(&hi, &base, step), &reference);
            let central = relative_error(&difference(&hi, &run_at(&c, value - step)?, 2.0 * step), &reference);
            println!("    step {step:e}: error {forward:.1e} forward, {central:.1e} central");
        }
    }
    Ok(())
}

