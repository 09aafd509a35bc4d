//! Methods raced on one case, interleaved, for ratios that a shared
//! machine's load weighs on alike (docs/performance.md, "One-step methods
//! against their counterparts").
//!
//!     cargo run --release --example race -- CASE CELLS ROUNDS METHOD@RTOL...
//!
//! Each round solves every METHOD (a method word, `bdf-band`,
//! `dirk-band:ARKODE_ESDIRK325L2SA_5_2_3`, …) at its RTOL once, in turn,
//! with the peer benchmark's absolute tolerances (`1e-2 rtol`, the
//! velocity's capped as a run caps it, phi's `1e-3 rtol`). Prints each
//! method's median integration time, steps and error against BDF + band at
//! rtol 1e-12, and the median over the rounds of its time over the first
//! method's in the same round.

use granstokes::integration::{errors_against, simulate_quiet, Problem};
use granstokes::io::Case;
use sundials_wrap::MethodChoice;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 4 {
        return Err("usage: race CASE CELLS ROUNDS METHOD@RTOL...".into());
    }
    let (name, cells, rounds): (&str, i64, usize) = (&args[0], args[1].parse()?, args[2].parse()?);
    let case = Case::load(name, &[("grid.cells".into(), toml::Value::Integer(cells))])?;
    let scene = case.scene()?;
    let (_, reference, _) = granstokes::commands::sweep::reference(&case, &scene, 1e-12, 1e-2)?;
    let mut runs = Vec::new();
    for spec in &args[3..] {
        let (m, r) = spec.split_once('@').ok_or_else(|| format!("`{spec}`: METHOD@RTOL"))?;
        let rtol: f64 = r.parse()?;
        let mut c = scene.with_method(&MethodChoice::parse(m)?)?;
        c.solver.rtol = rtol;
        c.solver.atol = 1e-2 * rtol;
        c.atol_phi = Some(1e-3 * rtol);
        runs.push((spec.clone(), Problem::new(&c)));
    }
    let mut times = vec![Vec::new(); runs.len()];
    let mut last: Vec<Option<granstokes::integration::Outcome>> = (0..runs.len()).map(|_| None).collect();
    for _ in 0..rounds {
        for (k, (_, p)) in runs.iter().enumerate() {
            let o = simulate_quiet(p)?;
            if let Some(e) = &o.error {
                return Err(format!("{}: {e}", runs[k].0).into());
            }
            times[k].push(o.integrate_seconds);
            last[k] = Some(o);
        }
    }
    let cpu = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string()));
    println!("{name}, N = {cells}, {rounds} rounds interleaved; {}", cpu.unwrap_or_else(|| "unknown CPU".into()));
    for (k, (spec, p)) in runs.iter().enumerate() {
        let o = last[k].as_ref().expect("rounds > 0");
        let (eu, ep, _, _) = errors_against(p, &o.snapshots, &reference.snapshots);
        let ratio = median(times[k].iter().zip(&times[0]).map(|(a, b)| a / b).collect());
        println!(
            "  {spec:<46} median {:.4} s  steps {:>6}  error {:.2e}  × first {ratio:.2}",
            median(times[k].clone()),
            o.stats.steps,
            eu.max(ep)
        );
    }
    Ok(())
}
