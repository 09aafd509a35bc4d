//! The exact solutions of docs/model.md §4, by quadrature (no time stepping):
//!
//! 1. the zero-flux steady concentration
//!    `G(phi(z)) = G(phi(0)) + K(z)`, `G(phi) = ln(phi)/a - ln(1-phi) + (eps/a) ln(a - eps phi)`,
//!    `a = 1 + eps`, `eps = E (R_d - 1)`, `K = k z` (constant p) or
//!    `B (R_d - 1)/(A Phi) ln(p/p_w)` (lithostatic), with `G(phi(0))` fixed
//!    by the mean `phibar`; for `E = 0` the paper's logistic (3.3);
//! 2. the velocity for a given `phi(z)` once the momentum balance is steady:
//!    `mubar p = mu_c p_w`, `I = I_inv(mu_c p_w m(phi) / p)`,
//!    `du/dz = -I sqrt(p/rho)/dbar(phi)`, `u(H) = 0`, with `mu_c = mu_w`
//!    (stress wall) or the root giving `u(0) = u_w` (velocity wall), and
//!    `m(phi) = 1/(1 - chi_mu phi)` (exact) or the paper's empirical (3.4)
//!    `(1 - 2.7 (1 - phi) chi_mu)/(1 - chi_mu phi)`.

use crate::physics::params::{Params, PressureProfile, WallCondition};

/// Which friction factor `m(phi)` of §4.3.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrictionForm {
    /// `1/(1 - chi_mu phi)`: the exact steady state of the model.
    Exact,
    /// The paper's (3.4): `(1 - 2.7 (1 - phi) chi_mu)/(1 - chi_mu phi)`.
    Paper34,
}

fn softplus(x: f64) -> f64 {
    if x > 0.0 {
        x + (-x).exp().ln_1p()
    } else {
        x.exp().ln_1p()
    }
}

fn logistic(s: f64) -> f64 {
    if s >= 0.0 {
        1.0 / (1.0 + (-s).exp())
    } else {
        let e = s.exp();
        e / (1.0 + e)
    }
}

/// `G` of §4.1 as a function of `s = logit(phi)` (exact at phi near 0 or 1).
pub fn g_of_logit(s: f64, eps: f64) -> f64 {
    let a = 1.0 + eps;
    let phi = logistic(s);
    -softplus(-s) / a + softplus(s) + eps / a * (a - eps * phi).ln()
}

/// `G(phi)`.
pub fn g_of_phi(phi: f64, eps: f64) -> f64 {
    let a = 1.0 + eps;
    phi.ln() / a - (1.0 - phi).ln() + eps / a * (a - eps * phi).ln()
}

/// The `phi` with `G(phi) = target` (Newton in the logit, where
/// `dG/ds = 1/(1 + eps (1 - phi))` lies in `[1/(1+eps), 1]`).
pub fn g_inverse(target: f64, eps: f64) -> f64 {
    let mut s = target;
    for _ in 0..100 {
        let phi = logistic(s);
        let step = (g_of_logit(s, eps) - target) * (1.0 + eps * (1.0 - phi));
        s -= step;
        if step.abs() < 1e-15 * (1.0 + s.abs()) {
            break;
        }
    }
    logistic(s)
}

/// Quadrature of `f` on `[a, b]` with `panels` 5-point Gauss–Legendre panels.
pub fn integrate(f: &dyn Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    gauss_nodes(&[a, b], (b - a) / panels as f64).into_iter().map(|(z, w)| w * f(z)).sum()
}

/// The zero-flux steady concentration of §4.1.
#[derive(Clone, Debug)]
pub struct SteadyConcentration {
    params: Params,
    eps: f64,
    /// `G(phi(0))`; `None` when the profile is uniform (no segregation).
    g0: Option<f64>,
    phibar: f64,
}

impl SteadyConcentration {
    pub fn new(params: &Params, phibar: f64) -> Self {
        let mut sc = SteadyConcentration { params: params.clone(), eps: params.eps(), g0: None, phibar };
        let segregates = params.r_d > 1.0 && params.b > 0.0 && phibar > 0.0 && phibar < 1.0;
        if segregates {
            let h = params.depth;
            let eps = sc.eps;
            let nodes = gauss_nodes(&[0.0, h], h / 2000.0);
            let ks: Vec<f64> = nodes.iter().map(|&(z, _)| sc.k_integral(z)).collect();
            // mean(g0) and its derivative, d phi / d G = phi (1-phi) (1 + eps (1-phi)).
            let mean = |g0: f64| {
                let (mut m, mut dm) = (0.0, 0.0);
                for (&(_, w), &k) in nodes.iter().zip(&ks) {
                    let ph = g_inverse(g0 + k, eps);
                    m += w * ph;
                    dm += w * ph * (1.0 - ph) * (1.0 + eps * (1.0 - ph));
                }
                (m / h - phibar, dm / h)
            };
            let (mut lo, mut hi): (f64, f64) = (-1.0, 1.0);
            while mean(lo).0 > 0.0 {
                lo *= 2.0;
            }
            while mean(hi).0 < 0.0 {
                hi *= 2.0;
            }
            let g = crate::physics::roots::newton_bracketed(mean, lo, hi, 0.5 * (lo + hi), 1e-15);
            sc.g0 = Some(g);
        }
        sc
    }

    /// `K(z) = integral of k from 0 to z`.
    pub fn k_integral(&self, z: f64) -> f64 {
        let p = &self.params;
        match p.profile {
            PressureProfile::Constant => p.k(0.0) * z,
            PressureProfile::Lithostatic => p.b * (p.r_d - 1.0) / (p.a * p.phi_solid) * (p.pressure(z) / p.p_w).ln(),
        }
    }

    /// `phi` at depth `z` (m).
    pub fn phi(&self, z: f64) -> f64 {
        match self.g0 {
            Some(g0) => g_inverse(g0 + self.k_integral(z), self.eps),
            None => self.phibar,
        }
    }
}

/// The paper's logistic (3.3), `E = 0`, constant pressure:
/// `phi = e^{(zhat+K)/lambda} / (1 + e^{(zhat+K)/lambda})`, `zhat = z/h`,
/// `lambda = A p_w / (B rho g h (R_d - 1))`, with `K` from the mean (-1/2 for 1/2).
pub fn paper_logistic(p: &Params, z: f64, k_const: f64) -> f64 {
    let lambda = p.a * p.p_w / (p.b * p.rho * p.g * p.h * (p.r_d - 1.0));
    logistic((z / p.h + k_const) / lambda)
}

/// Velocity profile of §4.2 for a concentration `phi(z)`.
pub struct SteadyVelocity {
    /// The uniform `mubar p / p_w` (`mu_w` for a stress wall).
    pub mu_c: f64,
    /// `u` (m/s) at the requested depths.
    pub u: Vec<f64>,
}

/// Computes §4.2 at depths `zs` (any order). `breaks` are depths where
/// `phi` jumps (panel edges are put there).
pub fn steady_velocity(
    p: &Params,
    phi: &dyn Fn(f64) -> f64,
    form: FrictionForm,
    zs: &[f64],
    breaks: &[f64],
) -> SteadyVelocity {
    let h = p.depth;
    let m = |ph: f64| match form {
        FrictionForm::Exact => 1.0 / (1.0 - p.chi_mu * ph),
        FrictionForm::Paper34 => (1.0 - 2.7 * (1.0 - ph) * p.chi_mu) / (1.0 - p.chi_mu * ph),
    };
    // Panel edges at 0, H, every break and every requested depth, so that
    // u at each depth is a prefix sum of node contributions.
    let mut edges: Vec<f64> = vec![0.0, h];
    edges.extend(breaks.iter().copied().filter(|&x| x > 0.0 && x < h));
    edges.extend(zs.iter().map(|&z| z.clamp(0.0, h)));
    edges.sort_by(|a, b| a.partial_cmp(b).unwrap());
    edges.dedup();
    // Per node: weight, the factor p_w m(phi)/p, and sqrt(p/rho)/dbar.
    struct Node {
        w: f64,
        scale: f64,
        conv: f64,
    }
    let mut cells: Vec<Vec<Node>> = Vec::with_capacity(edges.len());
    for win in edges.windows(2) {
        let nodes = gauss_nodes(win, h / 2000.0);
        cells.push(
            nodes
                .into_iter()
                .map(|(z, w)| {
                    let ph = phi(z);
                    let pz = p.pressure(z);
                    Node { w, scale: p.p_w * m(ph) / pz, conv: (pz / p.rho).sqrt() / p.dbar(ph).0 }
                })
                .collect(),
        );
    }
    let piece = |mu_c: f64, c: &[Node]| c.iter().map(|nd| nd.w * p.rheology.inverse(mu_c * nd.scale) * nd.conv).sum::<f64>();
    let total = |mu_c: f64| cells.iter().map(|c| piece(mu_c, c)).sum::<f64>();
    let mu_c = match p.wall {
        WallCondition::Stress => p.mu_w,
        WallCondition::Velocity => {
            let (mut lo, mut hi) = (0.0, p.rheology.mu2.max(p.mu_w));
            while total(hi) < p.u_w && hi < 1e3 {
                hi *= 1.5;
            }
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if total(mid) < p.u_w {
                    lo = mid;
                } else {
                    hi = mid;
                }
                if hi - lo < 1e-15 * hi {
                    break;
                }
            }
            0.5 * (lo + hi)
        }
    };
    // u at edge k = sum of the pieces below it.
    let mut below = vec![0.0; edges.len()];
    for k in (0..edges.len() - 1).rev() {
        below[k] = below[k + 1] + piece(mu_c, &cells[k]);
    }
    let u = zs
        .iter()
        .map(|&z| {
            let k = edges.partition_point(|&e| e < z.clamp(0.0, h));
            below[k.min(edges.len() - 1)]
        })
        .collect();
    SteadyVelocity { mu_c, u }
}

/// Gauss–Legendre nodes and weights on the intervals between consecutive
/// `edges`, each split into panels no wider than `max_width`.
fn gauss_nodes(edges: &[f64], max_width: f64) -> Vec<(f64, f64)> {
    const X: [f64; 5] = [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
    const W: [f64; 5] = [0.236_926_885_056_189, 0.478_628_670_499_366, 0.568_888_888_888_889, 0.478_628_670_499_366, 0.236_926_885_056_189];
    let mut out = Vec::new();
    for win in edges.windows(2) {
        let (a, b) = (win[0], win[1]);
        let panels = (((b - a) / max_width).ceil() as usize).max(1);
        let hp = (b - a) / panels as f64;
        for k in 0..panels {
            let c = a + (k as f64 + 0.5) * hp;
            for j in 0..5 {
                out.push((c + 0.5 * hp * X[j], 0.5 * hp * W[j]));
            }
        }
    }
    out
}
