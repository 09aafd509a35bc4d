//! Diagnostic: one case solved REPS times in one process, for timing and
//! for `perf record` without the command line's start-up and CSV output
//! (docs/performance.md, "Where the time goes").
//!
//!     cargo run --release --example repeat -- CASE REPS [KEY=VALUE ...]
//!
//! Prints the median and the minimum of the integration's wall time, the
//! solver's counters and the median cost per step. With `output.times` set
//! to one time, it measures a part of the solve (the start from rest up to
//! that time).

use granstokes::io::{parse_set, Case};
use granstokes::integration::{simulate_quiet, Problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (name, reps) = match (args.first(), args.get(1).map(|s| s.parse::<usize>())) {
        (Some(n), Some(Ok(r))) if r > 0 => (n, r),
        _ => return Err("usage: repeat CASE REPS [KEY=VALUE ...]".into()),
    };
    let sets = args[2..].iter().map(|s| parse_set(s)).collect::<Result<Vec<_>, _>>()?;
    let p = Problem::new(&Case::load(name, &sets)?.scene()?);
    let mut times = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps {
        let o = simulate_quiet(&p)?;
        if let Some(e) = &o.error {
            return Err(format!("{name}: {e}").into());
        }
        times.push(o.integrate_seconds);
        last = Some(o.stats);
    }
    times.sort_by(f64::total_cmp);
    let (median, s) = (times[reps / 2], last.expect("reps > 0"));
    println!(
        "{name}: median {median:.5} s, min {:.5} s over {reps}; steps {}, rhs {}, jac {}, setups {}; {:.2} us per step",
        times[0], s.steps, s.rhs_evals, s.jac_evals, s.lin_setups, median / s.steps as f64 * 1e6
    );
    Ok(())
}
