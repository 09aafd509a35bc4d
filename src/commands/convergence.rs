//! `granstokes convergence`: the error of the time-stepped steady state
//! against the exact one (docs/model.md §4) as the grid doubles, with the
//! observed orders (second order expected). Writes `convergence.csv` and the
//! log–log chart `convergence`. With `--i-min`, instead, the sensitivity of
//! the final state to the regularisation's `I_min` (docs/model.md §2), a
//! decade at a time: `i_min.csv`.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{default_out_dir, CaseArgs};
use crate::commands::batch::{MapRecord, RowsOut, Shard};
use crate::io::{Case, MAX_CELLS};
use crate::io::{save, Axis, LineChart, Panel, Series, Style, H, W};
use crate::integration::{InputError, RunError};
use crate::integration::steady_errors;
use crate::io::{read_existing_rows, OutputDir, RowStream};
use crate::physics::Scales;
use crate::integration::Scene;

/// `granstokes convergence`'s options.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Grid sizes FROM..TO, doubling (e.g. 25..800).
    #[arg(long, default_value = "25..400", value_name = "FROM..TO")]
    pub cells: String,
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Keep the grids already in convergence.csv (of an interrupted run) and
    /// run only the finer ones.
    #[arg(long)]
    pub resume: bool,
    /// Instead of grids: rheology.i_min from FROM to TO a decade at a time
    /// (e.g. 1e-7..1e-10), on the case's grid to its last output time; each
    /// final state against the previous one and the exact steady state.
    #[arg(long = "i-min", value_name = "FROM..TO")]
    pub i_min: Option<String>,
}

/// Runs the command: the table of errors and orders goes to stderr.
pub fn execute(args: &Args) -> Result<(), RunError> {
    let case = args.case.load()?;
    let cells = &args.cells;
    let (from, to) = cells
        .split_once("..")
        .and_then(|(a, b)| Some((a.trim().parse::<usize>().ok()?, b.trim().parse::<usize>().ok()?)))
        .ok_or_else(|| InputError::new("--cells", format!("expected FROM..TO, got `{cells}`")))?;
    if to > MAX_CELLS as usize {
        return Err(InputError::new("--cells", format!("at most {MAX_CELLS} cells, got {to}")).into());
    }
    let dir = args.out.clone().unwrap_or_else(|| default_out_dir(&case));
    if let Some(range) = &args.i_min {
        if args.resume {
            return Err(InputError::new("--resume", "continues a convergence study over --cells; --i-min runs its few decades whole").into());
        }
        let values = decades(range)?;
        let scenes = values
            .iter()
            .map(|v| {
                case.with_numbers(&[("rheology.i_min", *v)])
                    .and_then(|c| c.scene())
            })
            .collect::<Result<Vec<_>, _>>()?;
        i_min_sensitivity(&scenes, &dir)?;
        crate::say!("wrote {}/i_min.csv", dir.display());
        return Ok(());
    }
    convergence(&case, from, to, &dir, args.resume)?;
    crate::say!("wrote {}/convergence.csv, convergence.svg, convergence.png", dir.display());
    Ok(())
}

/// One row of `granstokes convergence`.
#[derive(Clone, Debug, Default, Serialize, serde::Deserialize)]
pub struct ConvergenceRow {
    pub cells: usize,
    pub error_phi: f64,
    pub error_u_hat: f64,
    /// Observed orders against the grid of half as many cells; NaN on the first.
    pub order_phi: f64,
    pub order_u_hat: f64,
    pub steps: i64,
    pub wall_seconds: f64,
}

/// `granstokes convergence`: the error against the exact steady state as
/// the grid doubles from `from` to `to` cells, with the observed orders
/// (each against the grid of half as many cells). With `resume`, the grids
/// already in the CSV of the same study (its `convergence.map.json`) are
/// kept. Each run goes to `t_hat = max(last output time, 20 t_D)`, long
/// after the slowest time scale. Writes `convergence.csv`.
pub fn convergence(case: &Case, from: usize, to: usize, out_dir: &Path, resume: bool) -> Result<Vec<ConvergenceRow>, RunError> {
    if from < 4 || to < from {
        return Err(InputError::new("--cells", format!("needs 4 <= FROM <= TO, got {from}..{to}")).into());
    }
    if to > MAX_CELLS as usize {
        return Err(InputError::new("--cells", format!("at most {MAX_CELLS} cells, got {to}")).into());
    }
    let scene = case.scene()?;
    let p = &scene.params;
    let t_d_hat = Scales::new(p, scene.phibar()).t_d * p.u_w / p.depth;
    let t_end = scene.times.last().copied().unwrap_or(1e5).max(20.0 * t_d_hat);
    let grids: Vec<usize> = std::iter::successors(Some(from), |n| n.checked_mul(2)).take_while(|n| *n <= to).collect();
    let record = MapRecord::new("convergence", case, serde_json::json!({ "--cells": [from, to], "t_hat_end": t_end }), Shard::WHOLE)?;
    let out = RowsOut {
        what: "convergence",
        dir: out_dir,
        table: "convergence.csv",
        header: true,
        resume,
        jobs: Some(1),
        record: &record,
        derived: &["convergence.svg", "convergence.png"],
    };
    let _claimed = out.claim()?;
    crate::commands::interrupt::install()?;
    let path = out.path();
    let mut rows: Vec<ConvergenceRow> = if resume { read_existing_rows(&path, true)? } else { Vec::new() };
    for (k, r) in rows.iter().enumerate() {
        if !grids.contains(&r.cells) || rows[..k].iter().any(|q| q.cells == r.cells) {
            return Err(InputError::new("--resume", format!("{}: row {} ({} cells) is not one of this study's grids {grids:?}, or repeats one", path.display(), k + 2, r.cells)).into());
        }
    }
    let mut stream = RowStream::open(&path, true, resume)?;
    stream.write_header(&ConvergenceRow::default())?;
    // Each grid's row is written, and printed, as soon as it is done.
    crate::say!("{:>7} {:>12} {:>8} {:>12} {:>8} {:>8}", "cells", "error phi", "order", "error u_hat", "order", "steps");
    for r in &rows {
        crate::say!("{:>7} {:>12.4e} {:>8.3} {:>12.4e} {:>8.3} {:>8}  (kept)", r.cells, r.error_phi, r.order_phi, r.error_u_hat, r.order_u_hat, r.steps);
    }
    for &n in &grids {
        if rows.iter().any(|r| r.cells == n) {
            continue;
        }
        let c = Scene { cells: n, times: vec![t_end], ..scene.clone() };
        let bar = crate::commands::progress::RunBar::start(t_end, t_end);
        let result = steady_errors(&c, super::signals());
        drop(bar);
        let (ep, eu, o, _) = result?;
        let (op, ou) = match rows.iter().find(|r| 2 * r.cells == n) {
            Some(coarser) => ((coarser.error_phi / ep).log2(), (coarser.error_u_hat / eu).log2()),
            None => (f64::NAN, f64::NAN),
        };
        let r = ConvergenceRow { cells: n, error_phi: ep, error_u_hat: eu, order_phi: op, order_u_hat: ou, steps: o.stats.steps, wall_seconds: o.integrate_seconds };
        crate::say!("{:>7} {:>12.4e} {:>8.3} {:>12.4e} {:>8.3} {:>8}", r.cells, r.error_phi, r.order_phi, r.error_u_hat, r.order_u_hat, r.steps);
        stream.write(&r)?;
        rows.push(r);
    }
    chart(out_dir, &rows)?;
    Ok(rows)
}

/// The convergence chart: error against N, log–log, with a slope-2 line.
pub fn chart(dir: &Path, rows: &[ConvergenceRow]) -> Result<Vec<PathBuf>, RunError> {
    let pu: Vec<(f64, f64)> = rows.iter().map(|r| (r.cells as f64, r.error_u_hat)).collect();
    let pp: Vec<(f64, f64)> = rows.iter().map(|r| (r.cells as f64, r.error_phi)).collect();
    let mut series = vec![
        Series::new("max |û - û_exact|", pu.clone(), Style::LineMarkers, Some(0)),
        Series::new("max |φ - φ_exact|", pp.clone(), Style::LineMarkers, Some(1)),
    ];
    if let (Some(first), Some(last)) = (rows.first(), rows.last()) {
        let top = first.error_u_hat.max(first.error_phi);
        let n0 = first.cells as f64;
        let slope = |n: f64| top * 1.5 * (n0 / n).powi(2);
        series.push(Series::new("slope -2 (second order)", vec![(n0, slope(n0)), (last.cells as f64, slope(last.cells as f64))], Style::Dashed, None));
    }
    let c = LineChart::new("error against the exact steady state", Axis::log("cells N"), Axis::log("max-norm error"), series);
    Ok(save(&dir.join("convergence"), &[Panel::Line(c)], W, H)?)
}

/// `FROM..TO` as the decades from one to the other (`1e-7..1e-10`: 1e-7,
/// 1e-8, 1e-9, 1e-10).
fn decades(range: &str) -> Result<Vec<f64>, InputError> {
    let bad = |why: &str| {
        InputError::new(
            "--i-min",
            format!("{why}, got `{range}` (e.g. 1e-7..1e-10)"),
        )
    };
    let (a, b) = range
        .split_once("..")
        .and_then(|(a, b)| Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?)))
        .ok_or_else(|| bad("expected FROM..TO"))?;
    if !(a > 0.0 && b > 0.0 && a.is_finite() && b.is_finite()) {
        return Err(bad("both ends must be positive"));
    }
    let count = (a / b).log10().abs().round() as usize + 1;
    if count > 8 {
        return Err(bad("at most 8 decades"));
    }
    Ok((0..count)
        .map(|k| {
            if b < a {
                a / 10f64.powi(k as i32)
            } else {
                a * 10f64.powi(k as i32)
            }
        })
        .collect())
}

/// One row of `i_min.csv`.
#[derive(Clone, Debug, Serialize)]
pub struct IMinRow {
    pub i_min: f64,
    /// `ok` or the flag the run stopped with.
    pub status: String,
    pub t_hat_reached: f64,
    /// Max-norm differences of the final state from the previous row's.
    pub change_phi: f64,
    pub change_u_hat: f64,
    /// Max-norm distances of the final state from the exact steady state.
    pub steady_error_phi: f64,
    pub steady_error_u_hat: f64,
    /// Absent where there are no small grains.
    pub phi_com_z_hat: Option<f64>,
    pub creeping_fraction: f64,
    /// Absent where the model solves no momentum.
    pub wall_friction: Option<f64>,
    pub steps: i64,
    pub recoveries: usize,
}

/// Runs each scene (the same case at each `I_min`) to its last output
/// time and compares the final states; a run that fails is a row with
/// its flag. Writes `i_min.csv`.
pub fn i_min_sensitivity(scenes: &[Scene], out_dir: &Path) -> Result<Vec<IMinRow>, RunError> {
    let _claimed = OutputDir::claim(out_dir, &["i_min.csv"])?;
    crate::commands::interrupt::install()?;
    let mut stream = RowStream::open(&out_dir.join("i_min.csv"), true, false)?;
    crate::say!(
        "{:>8} {:>16} {:>11} {:>11} {:>11} {:>11} {:>8} {:>7} {:>8}",
        "I_min",
        "status",
        "change phi",
        "change u",
        "steady phi",
        "steady u",
        "phi com",
        "creep",
        "steps"
    );
    let mut rows = Vec::new();
    let mut previous: Option<Vec<f64>> = None;
    for scene in scenes {
        let problem = crate::integration::Problem::new(scene);
        let bar =
            crate::commands::progress::RunBar::start(scene.times[0], scene.times[scene.times.len() - 1]);
        let o = crate::integration::simulate_watched(&problem, super::signals());
        drop(bar);
        let o = o?;
        if let Some(crate::integration::Failure::Interrupted { t_hat, signal }) = &o.error {
            return Err(RunError::Solver {
                t_hat: *t_hat,
                source: crate::integration::Failure::Interrupted {
                    t_hat: *t_hat,
                    signal: *signal,
                },
            });
        }
        let y = &o.last().y;
        let sum = crate::io::Summary::of(&problem.disc, o.last());
        let (cu, cp) = match (&previous, o.ok()) {
            (Some(prev), true) => crate::integration::state_difference(&problem, y, prev),
            _ => (f64::NAN, f64::NAN),
        };
        let (ep, eu) = if o.ok() {
            crate::integration::steady_distance(&problem, y)
        } else {
            (f64::NAN, f64::NAN)
        };
        let r = IMinRow {
            i_min: scene.params.rheology.i_min,
            status: o.error.as_ref().map_or("ok".into(), |e| {
                e.flag_name().unwrap_or("failed").to_string()
            }),
            t_hat_reached: o.t_hat_reached,
            change_phi: cp,
            change_u_hat: cu,
            steady_error_phi: ep,
            steady_error_u_hat: eu,
            phi_com_z_hat: sum.phi_com_z_hat,
            creeping_fraction: sum.creeping_fraction,
            wall_friction: sum.wall_friction,
            steps: o.stats.steps,
            recoveries: o.recoveries.len(),
        };
        crate::say!(
            "{:>8.1e} {:>16} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e} {:>8.4} {:>6.1}% {:>8}",
            r.i_min,
            r.status,
            r.change_phi,
            r.change_u_hat,
            r.steady_error_phi,
            r.steady_error_u_hat,
            r.phi_com_z_hat.unwrap_or(f64::NAN),
            100.0 * r.creeping_fraction,
            r.steps
        );
        previous = o.ok().then(|| y.clone());
        stream.write(&r)?;
        rows.push(r);
    }
    Ok(rows)
}
