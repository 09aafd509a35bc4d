//! `granstokes sweep`: work against precision. For each method (integrator
//! × linear solver × Jacobian, `--methods`) and each tolerance, the
//! error against a tight reference on the same grid and the cost.
//!
//! The reference is CVODE BDF + band + analytic Jacobian at
//! `--reference-rtol` (default 1e-12); it is checked against IDA + band at
//! the same tolerance (for the quasi-static DAE: IDA + band, checked with
//! IDA + KLU), and both and their difference are recorded in `sweep.json`. Errors are max norms over the cells of `u_hat` and `phi`,
//! at every output time (their maximum) and at the final time. Cost is the
//! minimum wall time of `k` runs after one warm-up, and the counters.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use sundials_wrap::MethodChoice;

use super::{default_batch_dir, parse_methods, print_written, BatchArgs, CaseArgs};
use crate::commands::batch::{parse_tolerances, run_points, Flagged, MapRecord, RowsOut, Shard};
use crate::integration::effective_jobs;
use crate::io::Case;
use crate::io::{save, Axis, LineChart, Panel, Series, Style, H, W};
use crate::integration::{InputError, RunError};
use crate::integration::errors_against;
use crate::io::write_json;
use crate::integration::Scene;
use crate::integration::{simulate_watched, Outcome, Problem, Snapshot};

/// `granstokes sweep`'s options.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Comma-separated methods: words bdf|adams|ida|erk|dirk|imex|mri, band|dense|klu|gmres|fixedpoint,
    /// dq, analytic (GMRES's exact J v), noprec, arkode (ARKODE's own step control of dirk, imex, mri),
    /// and `:TABLE` (`:COUPLING` for mri) by SUNDIALS'
    /// name (e.g. bdf-band,ida-klu,bdf-gmres-noprec,dirk-band:ARKODE_TRBDF2_3_3_2,imex-band,mri-band,erk),
    /// or `default` (bdf-band,bdf-klu,bdf-dense,bdf-gmres,ida-band,adams-band).
    #[arg(long, default_value = "default")]
    pub methods: String,
    /// Relative tolerances FROM..TO (one per decade) or FROM..TO:COUNT.
    #[arg(long, default_value = "1e-3..1e-10", allow_hyphen_values = true)]
    pub rtol: String,
    /// solver.atol = FACTOR × rtol at each tolerance.
    #[arg(long, default_value = "1e-2")]
    pub atol_factor: f64,
    /// Tolerance of the reference (BDF + band), checked against IDA + band.
    #[arg(long, default_value = "1e-12")]
    pub reference_rtol: f64,
    /// Timed runs per point after one warm-up; the minimum is reported (0:
    /// one run, timed, without a warm-up).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    #[command(flatten)]
    pub batch: BatchArgs,
    /// Output directory (default out/<case name>/sweep).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs the command: the reference and a table of the rows go to stderr.
pub fn execute(args: &Args) -> Result<(), RunError> {
    let case = args.case.load()?;
    args.batch.check(&case)?;
    // --reference-rtol, as every tolerance of the sweep, is checked as a
    // case's solver.rtol is (with the points, before anything is written).
    let opts = SweepOptions {
        methods: parse_methods(&args.methods)?,
        rtols: parse_tolerances(&args.rtol)?,
        atol_factor: args.atol_factor,
        reference_rtol: args.reference_rtol,
        repeats: args.repeat,
        max_steps: args.batch.max_steps,
        jobs: args.batch.jobs,
        shard: args.batch.shard()?,
        resume: args.batch.resume,
    };
    opts.check()?;
    let dir = args.out.clone().unwrap_or_else(|| default_batch_dir(&case, "sweep", opts.shard));
    crate::io::check_out_dir(&dir)?;
    let (rows, rec) = sweep(&case, &opts, &dir)?;
    crate::say!(
        "reference {} ({} steps, {:.3} s) vs {}: max difference u_hat {:.2e}, phi {:.2e}",
        rec.method, rec.steps, rec.wall_seconds, rec.check_method, rec.difference_u_hat, rec.difference_phi
    );
    crate::say!("{:<18} {:>8} {:>11} {:>11} {:>10} {:>8} {:>8}  status", "method", "rtol", "err u_hat", "err phi", "wall (s)", "steps", "rhs");
    for r in &rows {
        crate::say!(
            "{:<18} {:>8.1e} {:>11.3e} {:>11.3e} {:>10.4} {:>8} {:>8}  {}",
            r.method,
            r.rtol,
            r.error_u_hat_max,
            r.error_phi_max,
            r.wall_seconds,
            r.steps,
            r.rhs_evals + r.rhs_evals_jac,
            if r.ok() { "ok".to_string() } else { format!("failed at t_hat {:.3e}: {}", r.t_hat_reached, r.flag) }
        );
    }
    if opts.shard.is_whole() {
        print_written(&chart(&dir, &rows)?);
    }
    crate::say!("wrote {}/sweep.csv", dir.display());
    Ok(())
}

/// One row of `sweep.csv`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SweepRow {
    pub method: String,
    pub rtol: f64,
    pub atol: f64,
    pub cells: usize,
    /// `ok` or `failed`.
    pub status: String,
    /// The SUNDIALS flag of a failure (empty when ok).
    pub flag: String,
    pub t_hat_reached: f64,
    pub error_u_hat_max: f64,
    pub error_phi_max: f64,
    pub error_u_hat_final: f64,
    pub error_phi_final: f64,
    /// Minimum over `repeats` timed runs (after one warm-up), seconds.
    pub wall_seconds: f64,
    pub repeats: usize,
    pub steps: i64,
    pub rhs_evals: i64,
    pub rhs_evals_jac: i64,
    pub jac_evals: i64,
    pub lin_setups: i64,
    pub nonlin_iters: i64,
    pub err_test_fails: i64,
}

impl Flagged for SweepRow {
    fn flag(&self) -> &str {
        &self.flag
    }
}

impl SweepRow {
    /// The larger of the two errors over all output times (the chart's x).
    pub fn error_max(&self) -> f64 {
        self.error_u_hat_max.max(self.error_phi_max)
    }
    pub fn ok(&self) -> bool {
        self.status == "ok"
    }
}

/// The options of a sweep besides the case.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    pub methods: Vec<MethodChoice>,
    pub rtols: Vec<f64>,
    /// `solver.atol = atol_factor × rtol` at each tolerance.
    pub atol_factor: f64,
    pub reference_rtol: f64,
    /// Timed runs per point (after one warm-up).
    pub repeats: usize,
    pub max_steps: i64,
    pub jobs: Option<usize>,
    pub shard: Shard,
    /// Keep the rows of `sweep.csv` and run only the missing points.
    pub resume: bool,
}

impl SweepOptions {
    /// The checks of `--repeat` and `--atol-factor`.
    pub fn check(&self) -> Result<(), InputError> {
        if self.repeats > 1000 {
            return Err(InputError::new("--repeat", "at most 1000"));
        }
        if !(self.atol_factor > 0.0 && self.atol_factor.is_finite()) {
            return Err(InputError::new("--atol-factor", "must be positive"));
        }
        Ok(())
    }
}

/// The reference and its check, as recorded in `sweep.json`.
#[derive(Clone, Debug, Serialize)]
pub struct ReferenceRecord {
    pub method: String,
    pub rtol: f64,
    pub atol: f64,
    pub wall_seconds: f64,
    pub steps: i64,
    pub check_method: String,
    pub check_wall_seconds: f64,
    /// Max over output times of the max-norm difference between the two.
    pub difference_u_hat: f64,
    pub difference_phi: f64,
}

#[derive(Serialize)]
struct SweepRecord<'a> {
    case: &'a Case,
    reference: &'a ReferenceRecord,
    methods: Vec<String>,
    rtols: &'a [f64],
    atol_factor: f64,
    repeats: usize,
    max_steps: i64,
    shard: String,
    jobs: usize,
}

/// `scene` with the solver tolerances `rtol`, `atol` and step limit
/// `max_steps`, checked as a case's `solver.*` keys are (an error names
/// the sweep's flag that gave the value).
fn with_tolerance(case: &Case, scene: &Scene, rtol: f64, atol: f64, max_steps: i64, flag: &str) -> Result<Scene, InputError> {
    let checked = case
        .with_numbers(&[("solver.rtol", rtol), ("solver.atol", atol), ("solver.max_steps", max_steps as f64)])
        .map_err(|e| {
            let flag = match e.key.as_str() {
                "solver.atol" => "--atol-factor",
                "solver.max_steps" => "--max-steps",
                _ => flag,
            };
            InputError::new(flag, format!("{}: {}", e.key, e.reason))
        })?;
    let mut s = scene.clone();
    s.solver = checked.solver.options.clone().with_method(&scene.solver.method());
    Ok(s)
}

fn complete(scene: &Scene, what: &str) -> Result<(Problem, Outcome), RunError> {
    let p = Problem::new(scene);
    let o = simulate_watched(&p, super::signals())?;
    match &o.error {
        Some(e) => {
            if !matches!(e, crate::integration::Failure::Interrupted { .. }) {
                crate::say!("granstokes sweep: the {what} failed at t_hat = {:e}", o.t_hat_reached);
            }
            Err(RunError::Solver { t_hat: o.t_hat_reached, source: e.clone() })
        }
        None => Ok((p, o)),
    }
}

/// Computes the reference (and its check) for `case`'s `scene`.
pub fn reference(case: &Case, scene: &Scene, rtol: f64, atol_factor: f64) -> Result<(Problem, Outcome, ReferenceRecord), RunError> {
    let atol = atol_factor * rtol;
    // The quasi-static model is a DAE: IDA only (band, checked with KLU).
    let quasi = scene.is_dae();
    let refm = MethodChoice::parse(if quasi { "ida-band" } else { "bdf-band" }).expect("a valid name");
    let chkm = MethodChoice::parse(if quasi { "ida-klu" } else { "ida-band" }).expect("a valid name");
    let steps = scene.solver.max_steps.max(2_000_000);
    let rc = with_tolerance(case, &scene.with_method(&refm)?, rtol, atol, steps, "--reference-rtol")?;
    let cc = with_tolerance(case, &scene.with_method(&chkm)?, rtol, atol, steps, "--reference-rtol")?;
    let (p, o) = complete(&rc, "reference (bdf-band)")?;
    let (_, oc) = complete(&cc, "reference check (ida-band)")?;
    let (du, dp, _, _) = errors_against(&p, &oc.snapshots, &o.snapshots);
    let rec = ReferenceRecord {
        method: refm.name(),
        rtol,
        atol,
        wall_seconds: o.integrate_seconds,
        steps: o.stats.steps,
        check_method: chkm.name(),
        check_wall_seconds: oc.integrate_seconds,
        difference_u_hat: du,
        difference_phi: dp,
    };
    Ok((p, o, rec))
}

/// Runs one method at one tolerance: a warm-up, then `repeats` timed runs.
fn measure(scene: &Scene, reference: &[Snapshot], repeats: usize) -> SweepRow {
    let mut row = SweepRow {
        method: scene.solver.method().name(),
        rtol: scene.solver.rtol,
        atol: scene.solver.atol,
        cells: scene.cells,
        status: "failed".into(),
        flag: String::new(),
        t_hat_reached: 0.0,
        error_u_hat_max: f64::NAN,
        error_phi_max: f64::NAN,
        error_u_hat_final: f64::NAN,
        error_phi_final: f64::NAN,
        wall_seconds: f64::NAN,
        repeats: 0,
        steps: 0,
        rhs_evals: 0,
        rhs_evals_jac: 0,
        jac_evals: 0,
        lin_setups: 0,
        nonlin_iters: 0,
        err_test_fails: 0,
    };
    let p = Problem::new(scene);
    let mut best = f64::INFINITY;
    let mut last = None;
    for k in 0..=repeats {
        let t0 = Instant::now();
        let o = match simulate_watched(&p, super::signals()) {
            Ok(o) => o,
            Err(e) => {
                row.flag = e.to_string();
                return row;
            }
        };
        let wall = t0.elapsed().as_secs_f64();
        if k > 0 || repeats == 0 {
            best = best.min(wall);
            row.repeats += 1;
        }
        let failed = !o.ok();
        last = Some(o);
        if failed {
            // A failure is timed once: repeating it teaches nothing.
            best = best.min(wall);
            break;
        }
    }
    let o = last.expect("at least one run");
    let (mu, mp, fu, fp) = errors_against(&p, &o.snapshots, reference);
    let s = &o.stats;
    row.status = if o.ok() { "ok".into() } else { "failed".into() };
    row.flag = o.error.as_ref().map(|e| e.flag_name().map(str::to_string).unwrap_or_else(|| e.to_string())).unwrap_or_default();
    row.t_hat_reached = o.t_hat_reached;
    row.error_u_hat_max = mu;
    row.error_phi_max = mp;
    row.error_u_hat_final = fu;
    row.error_phi_final = fp;
    row.wall_seconds = best;
    row.steps = s.steps;
    row.rhs_evals = s.rhs_evals;
    row.rhs_evals_jac = s.rhs_evals_jac;
    row.jac_evals = s.jac_evals;
    row.lin_setups = s.lin_setups;
    row.nonlin_iters = s.nonlin_iters;
    row.err_test_fails = s.err_test_fails;
    row
}

/// `granstokes sweep`: every method at every tolerance (this shard's part
/// of the method-major list), in parallel. Writes `sweep.csv` (the header
/// only in shard 1) and `sweep.json`; returns the rows and the reference.
pub fn sweep(case: &Case, opts: &SweepOptions, out_dir: &Path) -> Result<(Vec<SweepRow>, ReferenceRecord), RunError> {
    opts.check()?;
    let scene = case.scene()?;
    let mut points = Vec::new();
    for m in &opts.methods {
        let mc = scene.with_method(m)?;
        for &r in &opts.rtols {
            points.push(with_tolerance(case, &mc, r, opts.atol_factor * r, opts.max_steps, "--rtol")?);
        }
    }
    // The reference's tolerance too, before anything is written.
    with_tolerance(case, &scene, opts.reference_rtol, opts.atol_factor * opts.reference_rtol, opts.max_steps, "--reference-rtol")?;
    // Before the banner: a signal after it stops the work, not the process.
    crate::commands::interrupt::install()?;
    crate::say!(
        "granstokes sweep {}: {} cells, {} methods × {} tolerances (shard {}/{}), reference at rtol {:e}",
        case.name,
        case.grid.cells,
        opts.methods.len(),
        opts.rtols.len(),
        opts.shard.index,
        opts.shard.count,
        opts.reference_rtol
    );
    let range = opts.shard.range(points.len());
    let options = serde_json::json!({
        "--methods": opts.methods.iter().map(MethodChoice::name).collect::<Vec<_>>(),
        "--rtol": opts.rtols,
        "--atol-factor": opts.atol_factor,
        "--reference-rtol": opts.reference_rtol,
        "--repeat": opts.repeats,
        "--max-steps": opts.max_steps,
    });
    let record = MapRecord::new("sweep", case, options, opts.shard)?.with_points(points.len());
    let json = if opts.shard.is_whole() { "sweep.json".to_string() } else { format!("sweep-shard-{}-of-{}.json", opts.shard.index, opts.shard.count) };
    let derived = [json.as_str(), "work-precision.svg", "work-precision.png"];
    let out = RowsOut {
        what: "sweep",
        dir: out_dir,
        table: "sweep.csv",
        header: opts.shard.writes_header(),
        resume: opts.resume,
        jobs: opts.jobs,
        record: &record,
        derived: &derived,
    };
    let _claimed = out.claim()?;
    let (_, refo, rec) = reference(case, &scene, opts.reference_rtol, opts.atol_factor)?;
    let key = |m: &str, rtol: f64| format!("{m}|{rtol:e}");
    let range_len = range.len();
    let rows = run_points(
        &out,
        &points[range],
        |c: &Scene| key(&c.solver.method().name(), c.solver.rtol),
        |r: &SweepRow| key(&r.method, r.rtol),
        |c| measure(c, &refo.snapshots, opts.repeats),
    )?;
    let record_json = SweepRecord {
        case,
        reference: &rec,
        methods: opts.methods.iter().map(MethodChoice::name).collect(),
        rtols: &opts.rtols,
        atol_factor: opts.atol_factor,
        repeats: opts.repeats,
        max_steps: opts.max_steps,
        shard: format!("{}/{}", opts.shard.index, opts.shard.count),
        jobs: effective_jobs(opts.jobs, range_len),
    };
    write_json(&out_dir.join(json), &record_json)?;
    Ok((rows, rec))
}

/// The work–precision chart: one panel per error measure, wall time
/// against error, one line per method, failed runs as crosses.
pub fn chart(dir: &Path, rows: &[SweepRow]) -> Result<Vec<PathBuf>, RunError> {
    let mut methods: Vec<String> = Vec::new();
    for r in rows {
        if !methods.contains(&r.method) {
            methods.push(r.method.clone());
        }
    }
    let panel = |title: &str, xlabel: &str, err: &dyn Fn(&SweepRow) -> f64| {
        let right = rows.iter().map(err).filter(|e| e.is_finite() && *e > 0.0).fold(f64::NAN, f64::max);
        let mut series = Vec::new();
        for (k, m) in methods.iter().enumerate() {
            let mut ok: Vec<&SweepRow> = rows.iter().filter(|r| &r.method == m && r.ok()).collect();
            ok.sort_by(|a, b| b.rtol.total_cmp(&a.rtol));
            series.push(Series::new(m, ok.iter().map(|r| (err(r).max(1e-300), r.wall_seconds)).collect(), Style::LineMarkers, Some(k)));
            let failed: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| &r.method == m && !r.ok())
                .map(|r| {
                    let e = err(r);
                    (if e.is_finite() && e > 0.0 { e } else { right }, r.wall_seconds)
                })
                .collect();
            if !failed.is_empty() {
                series.push(Series::new(&format!("{m}: failed ({})", failed.len()), failed, Style::Crosses, Some(k)));
            }
        }
        Panel::Line(LineChart::new(title, Axis::log(xlabel), Axis::log("wall time (s)"), series))
    };
    let cells = rows.first().map_or(0, |r| r.cells);
    let panels = [
        panel(&format!("work–precision, û (N = {cells})"), "max error in û over the output times", &|r| r.error_u_hat_max),
        panel(&format!("work–precision, φ_s (N = {cells})"), "max error in φ_s over the output times", &|r| r.error_phi_max),
    ];
    Ok(save(&dir.join("work-precision"), &panels, W + 80, H)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_pairings_are_refused_naming_the_flag() {
        let scene = Case::default().scene().unwrap();
        let e = scene.with_method(&MethodChoice::parse("bdf-klu-dq").unwrap()).unwrap_err();
        assert_eq!(e.key, "--methods");
        assert!(e.reason.contains("bdf-klu-dq") && e.reason.contains("`solver.jacobian`"), "{}", e.reason);
        assert!(scene.with_method(&MethodChoice::parse("ida-fixedpoint").unwrap()).is_err());
        assert_eq!(parse_methods("rk4").unwrap_err().key, "--methods");
    }
}
