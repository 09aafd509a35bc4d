//! Initial concentration profiles (docs/model.md §3): graded (small grains on
//! top, figure 1a), mixed (figure 1b), inverse, or read from a CSV file.
//! Cell values are exact cell averages, so `sum phi_i / N` is exactly the
//! requested mean.

use crate::case::{Case, InitialKind};
use crate::error::InputError;

/// Fraction of cell `i` (of `n`) lying in `zhat` in `[a, b]`.
fn overlap(i: usize, n: usize, a: f64, b: f64) -> f64 {
    let (lo, hi) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
    ((hi.min(b) - lo.max(a)) * n as f64).clamp(0.0, 1.0)
}

/// `phi` at `zhat` for the step profiles (point values, for the analytics).
pub fn point_phi(kind: InitialKind, phi: f64, zhat: f64) -> f64 {
    match kind {
        InitialKind::Graded => (zhat < phi) as u8 as f64,
        InitialKind::Inverse => (zhat > 1.0 - phi) as u8 as f64,
        _ => phi,
    }
}

/// The initial `phi` of each of `n` cells.
pub fn initial_phi(case: &Case, n: usize) -> Result<Vec<f64>, InputError> {
    let phi = case.initial.phi;
    Ok(match case.initial.kind {
        InitialKind::Graded => (0..n).map(|i| overlap(i, n, 0.0, phi)).collect(),
        InitialKind::Inverse => (0..n).map(|i| overlap(i, n, 1.0 - phi, 1.0)).collect(),
        InitialKind::Mixed => vec![phi; n],
        InitialKind::File => {
            let path = case.initial.file.as_ref().ok_or_else(|| InputError::new("initial.file", "missing"))?;
            let (z, p) = read_profile(path)?;
            (0..n).map(|i| interpolate(&z, &p, (i as f64 + 0.5) / n as f64)).collect()
        }
    })
}

/// Reads `z_hat,phi_s` columns (header required, z_hat increasing in [0, 1]).
pub fn read_profile(path: &std::path::Path) -> Result<(Vec<f64>, Vec<f64>), InputError> {
    let err = |r: String| InputError::new("initial.file", format!("{}: {r}", path.display()));
    let mut rd = csv::Reader::from_path(path).map_err(|e| err(e.to_string()))?;
    let headers = rd.headers().map_err(|e| err(e.to_string()))?.clone();
    let col = |name: &str| headers.iter().position(|h| h.trim() == name).ok_or_else(|| err(format!("no column `{name}`")));
    let (cz, cp) = (col("z_hat")?, col("phi_s")?);
    let (mut z, mut p) = (Vec::new(), Vec::new());
    for (k, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| err(e.to_string()))?;
        let num = |c: usize| -> Result<f64, InputError> {
            rec.get(c).and_then(|s| s.trim().parse().ok()).ok_or_else(|| err(format!("row {}: not a number", k + 2)))
        };
        let (zv, pv) = (num(cz)?, num(cp)?);
        if !(0.0..=1.0).contains(&pv) {
            return Err(err(format!("row {}: phi_s = {pv} outside [0, 1]", k + 2)));
        }
        if z.last().is_some_and(|&l| zv <= l) {
            return Err(err(format!("row {}: z_hat must increase", k + 2)));
        }
        z.push(zv);
        p.push(pv);
    }
    if z.len() < 2 {
        return Err(err("needs at least two rows".into()));
    }
    Ok((z, p))
}

fn interpolate(z: &[f64], p: &[f64], x: f64) -> f64 {
    if x <= z[0] {
        return p[0];
    }
    if x >= z[z.len() - 1] {
        return p[p.len() - 1];
    }
    let k = z.partition_point(|&v| v <= x);
    let t = (x - z[k - 1]) / (z[k] - z[k - 1]);
    p[k - 1] + t * (p[k] - p[k - 1])
}
