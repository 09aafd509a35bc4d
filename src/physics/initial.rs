//! Initial concentration profiles (docs/model.md §3): graded (small grains on
//! top, figure 1a), mixed (figure 1b), inverse, or a tabulated profile read
//! from a CSV file (read by `case`). Cell values of the step profiles are exact cell
//! averages, so `sum phi_i / N` is exactly the requested mean.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialKind {
    /// Small grains on top (`phi = 1` above `z = phi H`), figure 1a.
    Graded,
    /// Uniform `phi`, figure 1b.
    Mixed,
    /// Large grains on top (`phi = 1` below `z = (1 - phi) H`).
    Inverse,
    /// A profile `z_hat,phi_s` read from a CSV file.
    File,
}

/// A resolved initial concentration: a step profile with its `phi`, or a
/// table `(z_hat, phi)` (already read from its file).
#[derive(Clone, Debug, PartialEq)]
pub enum InitialProfile {
    /// `graded`, `mixed` or `inverse` with `phibar` (or `phi0`).
    Step { kind: InitialKind, phi: f64 },
    /// Linear interpolation in a table that covers [0, 1].
    Table { z_hat: Vec<f64>, phi: Vec<f64> },
}

impl InitialProfile {
    /// The initial `phi` of each of `n` cells.
    pub fn cells(&self, n: usize) -> Vec<f64> {
        match self {
            InitialProfile::Step { kind: InitialKind::Graded, phi } => (0..n).map(|i| overlap(i, n, 0.0, *phi)).collect(),
            InitialProfile::Step { kind: InitialKind::Inverse, phi } => (0..n).map(|i| overlap(i, n, 1.0 - phi, 1.0)).collect(),
            InitialProfile::Step { phi, .. } => vec![*phi; n],
            InitialProfile::Table { z_hat, phi } => (0..n).map(|i| interpolate(z_hat, phi, (i as f64 + 0.5) / n as f64)).collect(),
        }
    }

    /// Whether `phi` is one value everywhere (`Some(phi)`).
    pub fn uniform(&self) -> Option<f64> {
        match self {
            InitialProfile::Step { kind: InitialKind::Mixed, phi } => Some(*phi),
            _ => None,
        }
    }

    /// `phi` at `zhat` (point values, for the exact solutions).
    pub fn at(&self, zhat: f64) -> f64 {
        match self {
            InitialProfile::Step { kind, phi } => point_phi(*kind, *phi, zhat),
            InitialProfile::Table { z_hat, phi } => interpolate(z_hat, phi, zhat),
        }
    }

    /// The depths (as fractions of H) where a step profile jumps.
    pub fn breaks(&self) -> Vec<f64> {
        match self {
            InitialProfile::Step { kind: InitialKind::Graded, phi } => vec![*phi],
            InitialProfile::Step { kind: InitialKind::Inverse, phi } => vec![1.0 - phi],
            _ => vec![],
        }
    }
}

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
