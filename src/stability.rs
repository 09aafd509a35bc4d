//! `granstokes stability`: where each method fails. One or two case keys
//! are the axes of a grid ([`GridAxis`]); at each point each method runs the
//! case once, and the outcome is classified: `ok`; a SUNDIALS failure (too
//! much work, convergence or error-test failures, other flags); `phi` out
//! of [0, 1] beyond `10 (rtol + atol_phi)` (docs/model.md §3: the scheme keeps
//! `phi` in [0, 1] up to the tolerance); a non-finite state; an invalid
//! point (the case's own checks refuse it). For points that finish, the
//! final state's distance from the exact steady state (docs/model.md §4) is
//! recorded; beyond [`STEADY_BOUND`] the outcome is "ok, not at the steady
//! state": the run worked, but the last output is not the fully sheared,
//! segregated state of §4 (not yet there, or a region stopped shearing, where
//! segregation and diffusion stop with the shear rate).

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::batch::{run_all, GridAxis, Shard};
use crate::case::Case;
use crate::error::{InputError, RunError};
use crate::output::write_rows;
use crate::run::steady_distance;
use crate::solve::{simulate_quiet, Problem};
use crate::sweep::with_method;
use sundials_wrap::MethodChoice;

/// The outcome categories, in the order of the charts' legends.
pub const OUTCOMES: [&str; 9] = [
    "ok",
    "ok, not at the steady state",
    "too much work",
    "convergence failure",
    "error-test failure",
    "phi out of [0,1]",
    "non-finite",
    "other solver failure",
    "invalid input",
];

/// Distance (max norm, in phi or u_hat) from the exact steady state above
/// which a finished run is "ok, not at the steady state".
pub const STEADY_BOUND: f64 = 1e-2;

/// One row of `stability.csv`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StabilityRow {
    pub method: String,
    pub key_x: String,
    pub x: f64,
    /// Empty for a one-key map.
    pub key_y: String,
    pub y: f64,
    /// One of [`OUTCOMES`].
    pub outcome: String,
    /// The SUNDIALS flag, or the reason of an invalid point.
    pub flag: String,
    pub t_hat_reached: f64,
    pub phi_min: f64,
    pub phi_max: f64,
    /// Max-norm distance of the final state from the exact steady state (NaN unless ok).
    pub steady_error_phi: f64,
    pub steady_error_u_hat: f64,
    pub steps: i64,
    pub rhs_evals: i64,
    pub wall_seconds: f64,
}

/// The options of a stability map besides the case.
#[derive(Clone, Debug)]
pub struct StabilityOptions {
    pub axes: Vec<GridAxis>,
    pub methods: Vec<MethodChoice>,
    pub max_steps: i64,
    pub jobs: Option<usize>,
    pub shard: Shard,
}

fn classify_flag(flag: &str) -> &'static str {
    if flag.contains("TOO_MUCH_WORK") {
        "too much work"
    } else if flag.contains("CONV_FAIL") {
        "convergence failure"
    } else if flag.contains("ERR_FAIL") {
        "error-test failure"
    } else {
        "other solver failure"
    }
}

/// Runs one point of the map with one method.
fn point(base: &Case, method: &MethodChoice, axes: &[GridAxis], at: (f64, f64), max_steps: i64) -> StabilityRow {
    let mut row = StabilityRow {
        method: method.name(),
        key_x: axes[0].key.clone(),
        x: at.0,
        key_y: axes.get(1).map(|a| a.key.clone()).unwrap_or_default(),
        y: if axes.len() > 1 { at.1 } else { f64::NAN },
        outcome: "invalid input".into(),
        flag: String::new(),
        t_hat_reached: 0.0,
        phi_min: f64::NAN,
        phi_max: f64::NAN,
        steady_error_phi: f64::NAN,
        steady_error_u_hat: f64::NAN,
        steps: 0,
        rhs_evals: 0,
        wall_seconds: 0.0,
    };
    let mut sets = vec![axes[0].set(at.0)];
    if let Some(a) = axes.get(1) {
        sets.push(a.set(at.1));
    }
    let scene = match base.with_sets(&sets).and_then(|c| c.scene()).and_then(|s| with_method(&s, method)) {
        Ok(mut s) => {
            s.solver.max_steps = max_steps;
            s
        }
        Err(e) => {
            row.flag = e.to_string();
            return row;
        }
    };
    let problem = Problem::new(&scene);
    let t0 = Instant::now();
    let o = match simulate_quiet(&problem) {
        Ok(o) => o,
        Err(e) => {
            row.flag = e.to_string();
            row.outcome = "other solver failure".into();
            return row;
        }
    };
    row.wall_seconds = t0.elapsed().as_secs_f64();
    row.t_hat_reached = o.t_hat_reached;
    row.steps = o.stats.steps;
    row.rhs_evals = o.stats.rhs_evals;
    let d = &problem.disc;
    let (mut lo, mut hi, mut finite) = (f64::INFINITY, f64::NEG_INFINITY, true);
    for s in &o.snapshots {
        finite &= s.y.iter().all(|v| v.is_finite());
        for i in 0..d.n {
            lo = lo.min(d.phi(&s.y, i));
            hi = hi.max(d.phi(&s.y, i));
        }
    }
    row.phi_min = lo;
    row.phi_max = hi;
    let (_, atol_phi) = crate::solve::effective_atol(d, &scene);
    let bound = 10.0 * (scene.solver.rtol + atol_phi);
    if let Some(e) = &o.error {
        let flag = e.flag_name().map(str::to_string).unwrap_or_else(|| e.to_string());
        row.outcome = classify_flag(&flag).into();
        row.flag = flag;
    } else if !finite {
        row.outcome = "non-finite".into();
    } else if lo < -bound || hi > 1.0 + bound {
        row.outcome = "phi out of [0,1]".into();
    } else {
        row.outcome = "ok".into();
        let (ep, eu) = steady_distance(&problem, &o.last().y);
        row.steady_error_phi = ep;
        row.steady_error_u_hat = eu;
        if ep.max(eu) > STEADY_BOUND {
            row.outcome = "ok, not at the steady state".into();
        }
    }
    row
}

/// The points of the map in order: methods outermost, then `y`, then `x`.
fn points(opts: &StabilityOptions) -> Vec<(MethodChoice, (f64, f64))> {
    let ys: Vec<f64> = opts.axes.get(1).map(|a| a.values.clone()).unwrap_or_else(|| vec![f64::NAN]);
    let mut out = Vec::new();
    for m in &opts.methods {
        for &y in &ys {
            for &x in &opts.axes[0].values {
                out.push((*m, (x, y)));
            }
        }
    }
    out
}

/// `granstokes stability`: runs this shard's points in parallel and writes
/// `stability.csv` (the header only in shard 1).
pub fn stability(case: &Case, opts: &StabilityOptions, out_dir: &Path) -> Result<Vec<StabilityRow>, RunError> {
    if opts.axes.is_empty() || opts.axes.len() > 2 {
        return Err(InputError::new("--grid", "give one or two axes").into());
    }
    if opts.axes.len() == 2 && opts.axes[0].key == opts.axes[1].key {
        return Err(InputError::new("--grid", "the two axes name the same key").into());
    }
    // A key the case does not have fails here, before any run.
    let probe: Vec<_> = opts.axes.iter().map(|a| a.set(a.values[0])).collect();
    if let Err(e) = case.with_sets(&probe) {
        if e.reason.contains("unknown field") {
            return Err(InputError::new("--grid", e.to_string()).into());
        }
    }
    let all = points(opts);
    let mine = &all[opts.shard.range(all.len())];
    let rows = run_all(mine, opts.jobs, "stability", |(m, at)| point(case, m, &opts.axes, *at, opts.max_steps));
    std::fs::create_dir_all(out_dir)?;
    write_rows(&out_dir.join("stability.csv"), &rows, opts.shard.writes_header())?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_map_to_outcomes() {
        assert_eq!(classify_flag("CV_TOO_MUCH_WORK"), "too much work");
        assert_eq!(classify_flag("IDA_CONV_FAIL"), "convergence failure");
        assert_eq!(classify_flag("CV_CONV_FAILURE"), "convergence failure");
        assert_eq!(classify_flag("CV_ERR_FAILURE"), "error-test failure");
        assert_eq!(classify_flag("CV_RHSFUNC_FAIL"), "other solver failure");
        for o in ["too much work", "convergence failure", "error-test failure", "other solver failure"] {
            assert!(OUTCOMES.contains(&o));
        }
    }
}
