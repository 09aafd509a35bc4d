//! `granstokes plot DIR`: charts from the files a command wrote, each as
//! SVG and PNG (src/chart.rs):
//!
//! - `profiles.csv` → `profiles`: `phi_s` and `u_hat` against depth at the
//!   output times, the final one thick, the exact steady state (docs/model.md §4,
//!   from `steady.csv`) dashed — the paper's figure 3 d–i;
//!   `spacetime`: `phi_s(z_hat, t_hat)` — figure 3 a–c;
//! - with `rhomboid.csv` → `rhomboid`: `u_hat` at the output times against
//!   the transient (graded-step) and steady solutions of §4.2 — figure 6c;
//! - `convergence.csv` → `convergence`: error against N with a slope-2 line;
//! - `sweep.csv` → `work-precision`: wall time against error per method;
//! - `stability.csv` → `stability-<method>` (two keys) or `stability` (one);
//! - `scales-map.csv` → `sc-map`, `pe_sr-map` — figure 7.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::chart::{save, Axis, Corner, Fill, GridChart, LineChart, Panel, Series, Style};
use crate::error::{InputError, RunError};
use crate::run::ConvergenceRow;
use crate::stability::{StabilityRow, OUTCOMES};
use crate::output::read_rows;
use crate::sweep::SweepRow;

const W: u32 = 640;
const H: u32 = 520;

/// Reads the named columns of a CSV file.
pub fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>, RunError> {
    let mut r = csv::Reader::from_path(path)?;
    let header = r.headers()?.clone();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| {
            header.iter().position(|h| h == *n).ok_or_else(|| InputError::new(path.display().to_string(), format!("no column `{n}`")))
        })
        .collect::<Result<_, _>>()?;
    let mut cols = vec![Vec::new(); names.len()];
    for rec in r.records() {
        let rec = rec?;
        for (c, &i) in cols.iter_mut().zip(&idx) {
            let v = rec.get(i).unwrap_or("").trim();
            c.push(v.parse::<f64>().unwrap_or(f64::NAN));
        }
    }
    Ok(cols)
}

/// Profiles grouped by output time: `(t_hat, [(z_hat, u_hat, phi)])`.
fn profiles(dir: &Path) -> Result<Vec<(f64, Vec<(f64, f64, f64)>)>, RunError> {
    let c = read_columns(&dir.join("profiles.csv"), &["t_hat", "z_hat", "u_hat", "phi_s"])?;
    let mut out: Vec<(f64, Vec<(f64, f64, f64)>)> = Vec::new();
    for k in 0..c[0].len() {
        let t = c[0][k];
        if out.last().is_none_or(|(tl, _)| *tl != t) {
            out.push((t, Vec::new()));
        }
        out.last_mut().expect("pushed").1.push((c[1][k], c[2][k], c[3][k]));
    }
    Ok(out)
}

/// At most `max` of the times, evenly in log t (always the first and last).
fn pick(times: &[f64], max: usize) -> Vec<usize> {
    let n = times.len();
    if n <= max {
        return (0..n).collect();
    }
    let mut out: Vec<usize> = (0..max).map(|k| (k * (n - 1) + (max - 1) / 2) / (max - 1)).collect();
    out.dedup();
    out
}

fn label_t(t: f64) -> String {
    if t == 0.0 {
        "t_hat = 0".into()
    } else {
        format!("t_hat = {t:.3e}").replace(".000e", "e")
    }
}

/// Charts of a run's profiles (and of its steady state and rhomboid when present).
fn run_charts(dir: &Path, name: &str, written: &mut Vec<PathBuf>) -> Result<(), RunError> {
    let prof = profiles(dir)?;
    let steady = dir.join("steady.csv");
    let steady = if steady.exists() { Some(read_columns(&steady, &["z_hat", "phi_s", "u_hat"])?) } else { None };
    let times: Vec<f64> = prof.iter().map(|p| p.0).collect();
    // The decades when the outputs include them (the paper's figure 3), else 8 evenly in log t.
    let decades: Vec<usize> = (0..times.len()).filter(|&k| times[k] == 0.0 || (times[k].log10() - times[k].log10().round()).abs() < 1e-9).collect();
    let chosen = if (3..=9).contains(&decades.len()) && decades.last() == Some(&(times.len() - 1)) { decades } else { pick(&times, 8) };
    let last = prof.len().saturating_sub(1);
    let mut phi_series = Vec::new();
    let mut u_series = Vec::new();
    for (k, &i) in chosen.iter().enumerate() {
        let (t, cells) = &prof[i];
        let w = if i == last { 5 } else { 2 };
        let col = Some(k);
        phi_series.push(Series::new(&label_t(*t), cells.iter().map(|c| (c.2, c.0)).collect(), Style::Line, col).width(w));
        u_series.push(Series::new(&label_t(*t), cells.iter().map(|c| (c.1, c.0)).collect(), Style::Line, col).width(w));
    }
    if let Some(s) = &steady {
        let pts = |v: &Vec<f64>| s[0].iter().zip(v).map(|(z, x)| (*x, *z)).collect::<Vec<_>>();
        phi_series.push(Series::new("exact steady state", pts(&s[1]), Style::Dashed, None).width(2));
        u_series.push(Series::new("exact steady state", pts(&s[2]), Style::Dashed, None).width(2));
    }
    let depth = Axis::lin("depth ẑ = z/H (plate at 0)").range(0.0, 1.0).inverted();
    let panels = [
        Panel::Line(
            LineChart::new(&format!("{name}: small-grain concentration"), Axis::lin("φ_s").range(-0.02, 1.02), depth.clone(), phi_series)
                .legend(Corner::MiddleRight),
        ),
        Panel::Line(
            LineChart::new(&format!("{name}: velocity"), Axis::lin("û = u/u_w").range(-0.02, 1.02), depth.clone(), u_series)
                .legend(Corner::UpperLeft),
        ),
    ];
    written.extend(save(&dir.join("profiles"), &panels, W, H)?);

    // Space–time map of phi (t > 0 on a log axis).
    let later: Vec<&(f64, Vec<(f64, f64, f64)>)> = prof.iter().filter(|p| p.0 > 0.0).collect();
    if !later.is_empty() {
        let zs: Vec<f64> = later[0].1.iter().map(|c| c.0).collect();
        let ts: Vec<f64> = later.iter().map(|p| p.0).collect();
        let mut values = vec![f64::NAN; zs.len() * ts.len()];
        for (i, p) in later.iter().enumerate() {
            for (j, c) in p.1.iter().enumerate().take(zs.len()) {
                values[j * ts.len() + i] = c.2;
            }
        }
        let g = GridChart {
            title: format!("{name}: φ_s(ẑ, t_hat) at the {} output times", ts.len()),
            x: Axis::log("t_hat = u_w t / H"),
            y: depth.clone(),
            xs: ts,
            ys: zs,
            fill: Fill::Values { values, log: false, label: "φ_s".into() },
            overlays: vec![],
        };
        written.extend(save(&dir.join("spacetime"), &[Panel::Grid(g)], W + 160, H)?);
    }

    let rh = dir.join("rhomboid.csv");
    if rh.exists() {
        let r = read_columns(&rh, &["z_hat", "u_hat_graded", "u_hat_steady"])?;
        let mut series: Vec<Series> = chosen
            .iter()
            .filter(|&&i| prof[i].0 >= 1.0)
            .enumerate()
            .map(|(k, &i)| Series::new(&label_t(prof[i].0), prof[i].1.iter().map(|c| (c.1, c.0)).collect(), Style::Line, Some(k + 2)))
            .collect();
        let pts = |v: &Vec<f64>| r[0].iter().zip(v).map(|(z, x)| (*x, *z)).collect::<Vec<_>>();
        series.push(Series::new("transient state, graded step (§4.2)", pts(&r[1]), Style::Dashed, None).width(3));
        series.push(Series::new("exact steady state (§4.1)", pts(&r[2]), Style::Dashed, Some(1)).width(3));
        let c = LineChart::new(&format!("{name}: from the rhomboid to the steady state"), Axis::lin("û = u/u_w").range(-0.02, 1.02), depth, series)
            .legend(Corner::UpperLeft);
        written.extend(save(&dir.join("rhomboid"), &[Panel::Line(c)], W + 120, H)?);
    }
    Ok(())
}

/// The convergence chart: error against N, log–log, with a slope-2 line.
pub fn convergence_chart(dir: &Path, rows: &[ConvergenceRow]) -> Result<Vec<PathBuf>, RunError> {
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

/// The work–precision chart: one panel per error measure, wall time
/// against error, one line per method, failed runs as crosses.
pub fn work_precision_chart(dir: &Path, rows: &[SweepRow]) -> Result<Vec<PathBuf>, RunError> {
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

/// The paper's interval of `chi_mu` at `R_d = 2` (the paper, figures 5 and 6; docs/model.md §6).
const PAPER_CHI: (f64, f64) = (-0.033, 0.013);

fn paper_overlay(kx: &str, ky: &str, xs: &[f64], ys: &[f64]) -> Vec<Series> {
    let name = "paper: χ_μ -0.033..0.013";
    let span = |v: &[f64]| (v.iter().cloned().fold(f64::INFINITY, f64::min), v.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
    let (a, b) = PAPER_CHI;
    match (kx, ky) {
        ("mixture.chi_mu", "mixture.size_ratio") => vec![Series::new(name, vec![(a, 2.0), (b, 2.0)], Style::Line, None).width(4)],
        ("mixture.size_ratio", "mixture.chi_mu") => vec![Series::new(name, vec![(2.0, a), (2.0, b)], Style::Line, None).width(4)],
        ("mixture.chi_mu", _) => {
            let (lo, hi) = span(ys);
            vec![
                Series::new(name, vec![(a, lo), (a, hi)], Style::Dashed, None).width(3),
                Series::new("", vec![(b, lo), (b, hi)], Style::Dashed, None).width(3),
            ]
        }
        (_, "mixture.chi_mu") => {
            let (lo, hi) = span(xs);
            vec![
                Series::new(name, vec![(lo, a), (hi, a)], Style::Dashed, None).width(3),
                Series::new("", vec![(lo, b), (hi, b)], Style::Dashed, None).width(3),
            ]
        }
        _ => vec![],
    }
}

fn uniq(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for x in v {
        if !out.iter().any(|y| y == &x || (x.is_nan() && y.is_nan())) {
            out.push(x);
        }
    }
    out.sort_by(|a, b| a.total_cmp(b));
    out
}

/// A log axis for positive, geometrically spaced values spanning a factor 4 or more.
fn axis_for(key: &str, values: &[f64]) -> Axis {
    let geometric = values.len() > 2
        && values.iter().all(|v| *v > 0.0)
        && values[values.len() - 1] / values[0] >= 4.0
        && values.windows(3).all(|w| ((w[1] / w[0]).ln() - (w[2] / w[1]).ln()).abs() < 1e-6 * (w[1] / w[0]).ln().abs().max(1.0));
    if geometric {
        Axis::log(key)
    } else {
        Axis::lin(key)
    }
}

/// Stability charts: with two keys one grid per method
/// (`stability-<method>`); with one key a single grid with a row per method.
pub fn stability_charts(dir: &Path, rows: &[StabilityRow]) -> Result<Vec<PathBuf>, RunError> {
    let Some(first) = rows.first() else { return Ok(vec![]) };
    let names: Vec<String> = OUTCOMES.iter().map(|s| s.to_string()).collect();
    let cat = |o: &str| OUTCOMES.iter().position(|x| *x == o).unwrap_or(OUTCOMES.len() - 2);
    let mut methods: Vec<String> = Vec::new();
    for r in rows {
        if !methods.contains(&r.method) {
            methods.push(r.method.clone());
        }
    }
    let xs = uniq(rows.iter().map(|r| r.x));
    let find = |x: f64| xs.iter().position(|v| *v == x).expect("listed");
    let mut out = Vec::new();
    if first.key_y.is_empty() {
        let ys: Vec<f64> = (0..methods.len()).map(|k| k as f64).collect();
        let mut index = vec![cat("invalid input"); xs.len() * ys.len()];
        for r in rows {
            let j = methods.iter().position(|m| m == &r.method).expect("listed");
            index[j * xs.len() + find(r.x)] = cat(&r.outcome);
        }
        let mut y = Axis::lin(&format!("method (0 = {})", methods.join(", ")));
        y.range = None;
        let g = GridChart {
            title: format!("outcome over {}", first.key_x),
            x: axis_for(&first.key_x, &xs),
            y,
            overlays: paper_overlay(&first.key_x, "", &xs, &[-0.5, ys.len() as f64 - 0.5]),
            xs,
            ys,
            fill: Fill::Categories { names, index },
        };
        out.extend(save(&dir.join("stability"), &[Panel::Grid(g)], W + 200, H)?);
        return Ok(out);
    }
    let ys = uniq(rows.iter().map(|r| r.y));
    let findy = |y: f64| ys.iter().position(|v| *v == y).expect("listed");
    for m in &methods {
        let mut index = vec![cat("invalid input"); xs.len() * ys.len()];
        for r in rows.iter().filter(|r| &r.method == m) {
            index[findy(r.y) * xs.len() + find(r.x)] = cat(&r.outcome);
        }
        let g = GridChart {
            title: format!("{m}: outcome over {} × {}", first.key_x, first.key_y),
            x: axis_for(&first.key_x, &xs),
            y: axis_for(&first.key_y, &ys),
            overlays: paper_overlay(&first.key_x, &first.key_y, &xs, &ys),
            xs: xs.clone(),
            ys: ys.clone(),
            fill: Fill::Categories { names: names.clone(), index },
        };
        out.extend(save(&dir.join(format!("stability-{m}")), &[Panel::Grid(g)], W + 200, H)?);
    }
    Ok(out)
}

/// Figure 7's maps from `scales-map.csv` (columns `x`, `y`, `Sc`, `Pe_sr`
/// and the keys in `key_x`, `key_y`).
pub fn scales_charts(dir: &Path) -> Result<Vec<PathBuf>, RunError> {
    let path = dir.join("scales-map.csv");
    let c = read_columns(&path, &["x", "y", "Sc", "Pe_sr"])?;
    let mut r = csv::Reader::from_path(&path)?;
    let h = r.headers()?.clone();
    let first = r.records().next().transpose()?.ok_or_else(|| InputError::new(path.display().to_string(), "no rows"))?;
    let get = |n: &str| h.iter().position(|x| x == n).and_then(|i| first.get(i)).unwrap_or("").to_string();
    let (kx, ky) = (get("key_x"), get("key_y"));
    let xs = uniq(c[0].iter().cloned());
    let ys = uniq(c[1].iter().cloned());
    let mut out = Vec::new();
    for (col, name, label) in [(2usize, "sc-map", "Sc"), (3, "pe_sr-map", "Pe_sr")] {
        let mut values = vec![f64::NAN; xs.len() * ys.len()];
        for k in 0..c[0].len() {
            let i = xs.iter().position(|v| *v == c[0][k]).expect("listed");
            let j = ys.iter().position(|v| *v == c[1][k] || (v.is_nan() && c[1][k].is_nan())).expect("listed");
            values[j * xs.len() + i] = c[col][k];
        }
        let g = GridChart {
            title: format!("{label} over {kx} × {ky} (figure 7)"),
            x: axis_for(&kx, &xs),
            y: if ky.is_empty() { Axis::lin("") } else { axis_for(&ky, &ys) },
            xs: xs.clone(),
            ys: ys.clone(),
            fill: Fill::Values { values, log: true, label: format!("{label} (log scale)") },
            overlays: vec![],
        };
        out.extend(save(&dir.join(name), &[Panel::Grid(g)], W + 160, H)?);
    }
    Ok(out)
}

/// `granstokes plot DIR`: every chart the files in `dir` allow; returns the
/// files written. An empty or unknown directory is an input error.
pub fn plot_dir(dir: &Path) -> Result<Vec<PathBuf>, RunError> {
    if !dir.is_dir() {
        return Err(InputError::new("DIR", format!("{} is not a directory", dir.display())).into());
    }
    let name = dir.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut written = Vec::new();
    let mut found = BTreeMap::new();
    for f in ["profiles.csv", "convergence.csv", "sweep.csv", "stability.csv", "scales-map.csv"] {
        found.insert(f, dir.join(f).exists());
    }
    if found["profiles.csv"] {
        run_charts(dir, &name, &mut written)?;
    }
    if found["convergence.csv"] {
        written.extend(convergence_chart(dir, &read_rows(&dir.join("convergence.csv"))?)?);
    }
    if found["sweep.csv"] {
        written.extend(work_precision_chart(dir, &read_rows(&dir.join("sweep.csv"))?)?);
    }
    if found["stability.csv"] {
        written.extend(stability_charts(dir, &read_rows(&dir.join("stability.csv"))?)?);
    }
    if found["scales-map.csv"] {
        written.extend(scales_charts(dir)?);
    }
    if written.is_empty() {
        return Err(InputError::new(
            "DIR",
            format!("{} has none of profiles.csv, convergence.csv, sweep.csv, stability.csv, scales-map.csv", dir.display()),
        )
        .into());
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_keep_ends_and_count() {
        let t: Vec<f64> = (0..61).map(|k| k as f64).collect();
        let p = pick(&t, 8);
        assert_eq!(p.len(), 8);
        assert_eq!((p[0], p[7]), (0, 60));
        assert_eq!(pick(&t[..5], 8), vec![0, 1, 2, 3, 4]);
    }
}
