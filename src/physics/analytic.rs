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

use std::cell::RefCell;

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
    logistic(g_inverse_logit(target, eps, target))
}

/// [`g_inverse`] as the logit `s` of phi, from the start `s0` (a nearby
/// root: the logit `G`'s inverse took for a nearby target).
pub fn g_inverse_logit(target: f64, eps: f64, s0: f64) -> f64 {
    let mut s = s0;
    for _ in 0..100 {
        let phi = logistic(s);
        let step = (g_of_logit(s, eps) - target) * (1.0 + eps * (1.0 - phi));
        s -= step;
        if step.abs() < 1e-15 * (1.0 + s.abs()) {
            break;
        }
    }
    s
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
            let kh = sc.k_integral(h);
            if params.profile == PressureProfile::Constant && kh > 1e-3 {
                sc.g0 = Some(constant_pressure_g0(eps, kh, phibar));
                return sc;
            }
            let nodes = gauss_nodes(&[0.0, h], h / 500.0);
            let ks: Vec<f64> = nodes.iter().map(|&(z, _)| sc.k_integral(z)).collect();
            // mean(g0) and its derivative, d phi / d G = phi (1-phi) (1 + eps (1-phi));
            // each node's logit starts from its root for the last g0 tried.
            let starts = RefCell::new(ks.clone());
            let mean = |g0: f64| {
                let (mut m, mut dm) = (0.0, 0.0);
                for ((&(_, w), &k), s0) in nodes.iter().zip(&ks).zip(starts.borrow_mut().iter_mut()) {
                    *s0 = g_inverse_logit(g0 + k, eps, *s0);
                    let ph = logistic(*s0);
                    m += w * ph;
                    dm += w * ph * (1.0 - ph) * (1.0 + eps * (1.0 - ph));
                }
                (m / h - phibar, dm / h)
            };
            // Newton from the constant-pressure root with the same K(H) (a
            // close start), in a bracket wide enough for any mean: the mean
            // rises from 0 to 1 with G(phi(0)), within a few units of
            // [-K(H), 0] for phibar away from 0 and 1.
            let start = if kh > 1e-3 { constant_pressure_g0(eps, kh, phibar) } else { 0.0 };
            let (mut lo, mut hi): (f64, f64) = (start - 1.0, start + 1.0);
            while mean(lo).0 > 0.0 {
                lo = start - 2.0 * (start - lo);
            }
            while mean(hi).0 < 0.0 {
                hi = start + 2.0 * (hi - start);
            }
            let g = crate::physics::roots::newton_bracketed(mean, lo, hi, start, 1e-15);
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

    /// [`SteadyConcentration::phi`] with the inversion started from the
    /// logit in `near` (the root at a nearby depth; NaN for none), which
    /// then holds this one's: for a sequence of close depths.
    pub fn phi_near(&self, z: f64, near: &std::cell::Cell<f64>) -> f64 {
        match self.g0 {
            Some(g0) => {
                let target = g0 + self.k_integral(z);
                let start = if near.get().is_finite() { near.get() } else { target };
                let s = g_inverse_logit(target, self.eps, start);
                near.set(s);
                logistic(s)
            }
            None => self.phibar,
        }
    }
}

/// `G(phi(0))` for constant pressure, where `G(phi(z)) = G(phi(0)) + k z`
/// is linear in depth and the mean has a closed form: with `dz = dG / k`,
/// `H phibar = (1/k) integral of phi dG = (Phi(phi_H) - Phi(phi_0)) / k`,
/// `Phi' = phi G'`, `Phi(phi) = -ln(1 - phi) + ln(1 + eps (1 - phi))` (in the
/// logit, without cancellation near 0 and 1). Newton in `G(phi(0))`, the
/// mean's slope being `(phi_H - phi_0) / (k H)`. `kh = k H` not small (the
/// difference of the two `Phi` would lose digits).
fn constant_pressure_g0(eps: f64, kh: f64, phibar: f64) -> f64 {
    let big_phi = |s: f64| softplus(s) + (eps * logistic(-s)).ln_1p();
    let starts = std::cell::Cell::new((f64::NAN, f64::NAN));
    let mean = |g0: f64| {
        let (a, b) = starts.get();
        let s0 = g_inverse_logit(g0, eps, if a.is_finite() { a } else { g0 });
        let sh = g_inverse_logit(g0 + kh, eps, if b.is_finite() { b } else { g0 + kh });
        starts.set((s0, sh));
        ((big_phi(sh) - big_phi(s0)) / kh - phibar, (logistic(sh) - logistic(s0)) / kh)
    };
    let (mut lo, mut hi): (f64, f64) = (-1.0, 1.0);
    while mean(lo).0 > 0.0 {
        lo *= 2.0;
    }
    while mean(hi).0 < 0.0 {
        hi *= 2.0;
    }
    crate::physics::roots::newton_bracketed(mean, lo, hi, 0.5 * (lo + hi), 1e-15)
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
    // Each node's I at the last mu_c tried: the next inversion starts there
    // (Rheology::inverse_near), so the root search costs an iteration or
    // two per node and step instead of a search from scratch.
    let guesses: Vec<RefCell<Vec<f64>>> = cells.iter().map(|c| RefCell::new(vec![f64::NAN; c.len()])).collect();
    // A cell's part of u and of du/dmu_c (dI/dmu = 1/mu'(I)).
    let piece = |mu_c: f64, k: usize| {
        let mut g = guesses[k].borrow_mut();
        let (mut u, mut du) = (0.0, 0.0);
        // Neighbouring nodes often ask for the same mu (a uniform mubar p /
        // p_w: constant pressure with chi_mu = 0 or a uniform phi): one
        // inversion serves a run of them.
        let (mut last, mut i, mut slope) = (f64::NAN, 0.0, 0.0);
        for (nd, gi) in cells[k].iter().zip(g.iter_mut()) {
            let target = mu_c * nd.scale;
            if target != last {
                i = if gi.is_finite() { p.rheology.inverse_near(target, *gi) } else { p.rheology.inverse(target) };
                slope = p.rheology.dmu(i);
                last = target;
            }
            *gi = i;
            u += nd.w * i * nd.conv;
            du += nd.w * nd.conv * nd.scale / slope;
        }
        (u, du)
    };
    // The cells' parts of u at the last mu_c tried: where the root is that
    // mu_c to its tolerance, they are u's without another pass.
    let last: RefCell<(f64, Vec<f64>)> = RefCell::new((f64::NAN, vec![0.0; cells.len()]));
    let total = |mu_c: f64| {
        let parts: Vec<(f64, f64)> = (0..cells.len()).map(|k| piece(mu_c, k)).collect();
        {
            let mut l = last.borrow_mut();
            l.0 = mu_c;
            l.1.iter_mut().zip(&parts).for_each(|(a, b)| *a = b.0);
        }
        let (u, du) = parts.iter().fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        // In logarithms: u grows about exponentially as mu_c falls to the
        // yield (mu_1), where Newton on u itself creeps. An infinite slope
        // (a law flat at rest) leaves the step to bisection.
        if u <= 0.0 {
            return (f64::NEG_INFINITY, 0.0);
        }
        ((u / p.u_w).ln(), if du.is_finite() { du / u } else { 0.0 })
    };
    let mu_c = match p.wall {
        WallCondition::Stress => p.mu_w,
        WallCondition::Velocity => {
            // u(mu_c) grows from 0 at mu_c = 0 without bound (mu_inf > 0;
            // Jop's law: to infinity at mu2), so [0, 1e3] brackets the root;
            // Newton from the start below rarely leaves it.
            let (lo, hi) = (0.0, 1e3);
            // Start from the friction of uniform shear (u_w/H) at the wall's
            // pressure and the mean grain size: within a few per cent.
            let phi_mean = integrate(phi, 0.0, h, 50) / h;
            let uniform = p.rheology.mu(p.inertial_number(p.u_w / h, phi_mean, p.p_w)) / m(phi_mean);
            crate::physics::roots::newton_bracketed(total, lo, hi, uniform.clamp(lo, hi), 1e-15)
        }
    };
    // u at edge k = sum of the pieces below it.
    let kept = {
        let l = last.borrow();
        ((l.0 - mu_c).abs() <= 1e-14 * mu_c).then(|| l.1.clone())
    };
    let parts = kept.unwrap_or_else(|| (0..cells.len()).map(|k| piece(mu_c, k).0).collect());
    let mut below = vec![0.0; edges.len()];
    for k in (0..edges.len() - 1).rev() {
        below[k] = below[k + 1] + parts[k];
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::params::{PressureProfile, WallCondition};

    /// The velocity of §4.2 as it was first computed, the oracle's
    /// reference: every node inverted from scratch (`Rheology::inverse`)
    /// and the wall's friction by bisection, on the same nodes.
    fn reference_velocity(p: &Params, phi: &dyn Fn(f64) -> f64, zs: &[f64]) -> (f64, Vec<f64>) {
        let h = p.depth;
        let mut edges: Vec<f64> = vec![0.0, h];
        edges.extend(zs.iter().copied());
        edges.sort_by(f64::total_cmp);
        edges.dedup();
        let cells: Vec<Vec<(f64, f64, f64)>> = edges
            .windows(2)
            .map(|w| gauss_nodes(w, h / 2000.0).into_iter().map(|(z, wt)| (wt, p.p_w / (1.0 - p.chi_mu * phi(z)) / p.pressure(z), (p.pressure(z) / p.rho).sqrt() / p.dbar(phi(z)).0)).collect())
            .collect();
        let piece = |mu_c: f64, c: &[(f64, f64, f64)]| c.iter().map(|&(w, s, v)| w * p.rheology.inverse(mu_c * s) * v).sum::<f64>();
        let total = |mu_c: f64| cells.iter().map(|c| piece(mu_c, c)).sum::<f64>();
        let mu_c = if p.wall == WallCondition::Stress {
            p.mu_w
        } else {
            let (mut lo, mut hi) = (0.0, p.rheology.mu2.max(p.mu_w));
            while total(hi) < p.u_w {
                hi *= 1.5;
            }
            while hi - lo >= 1e-15 * hi {
                let mid = 0.5 * (lo + hi);
                if total(mid) < p.u_w {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let mut below = vec![0.0; edges.len()];
        for k in (0..edges.len() - 1).rev() {
            below[k] = below[k + 1] + piece(mu_c, &cells[k]);
        }
        (mu_c, zs.iter().map(|&z| below[edges.partition_point(|&e| e < z)]).collect())
    }

    /// The warm-started inversions and the Newton iteration for the wall's
    /// friction give the reference's steady state to 1e-10 (u / u_w and
    /// phi), on the paper's default case, lithostatic pressure, a friction
    /// asymmetry, a stress wall and figure 8's deep layer near the yield.
    #[test]
    fn the_fast_steady_state_is_the_reference_one() {
        let base = Params::paper_defaults();
        let mut cases = vec![base.clone()];
        let mut l = base.clone();
        l.profile = PressureProfile::Lithostatic;
        cases.push(l);
        let mut c = base.clone();
        c.chi_mu = -0.03;
        cases.push(c);
        let mut s = base.clone();
        s.wall = WallCondition::Stress;
        cases.push(s);
        let mut f8 = base.clone();
        (f8.p_w, f8.u_w, f8.mu_w) = (1000.0, 1.0, 0.8);
        f8.h = (f8.mu_w / 0.342 - 1.0) * f8.p_w / (f8.rho * f8.g * f8.phi_solid);
        f8.depth = f8.h;
        cases.push(f8);
        for (k, p) in cases.iter().enumerate() {
            let sc = SteadyConcentration::new(p, 0.5);
            let zs: Vec<f64> = (0..200).map(|i| (i as f64 + 0.5) * p.depth / 200.0).collect();
            let phi = |z: f64| sc.phi(z);
            let fast = steady_velocity(p, &phi, FrictionForm::Exact, &zs, &[]);
            let (mu_c, u) = reference_velocity(p, &phi, &zs);
            let du = fast.u.iter().zip(&u).map(|(a, b)| (a - b).abs() / p.u_w).fold(0.0, f64::max);
            assert!((fast.mu_c - mu_c).abs() < 1e-12 && du < 1e-10, "case {k}: mu_c {} against {mu_c}, u_hat {du:e}", fast.mu_c);
            // The closed-form mean (constant pressure) and the quadrature's
            // (lithostatic) give phibar by a quadrature of their own.
            let mean = integrate(&|z| sc.phi(z), 0.0, p.depth, 4000) / p.depth;
            assert!((mean - 0.5).abs() < 1e-12, "case {k}: mean phi {mean}");
            // phi: warm-started along the depths against from scratch.
            let near = std::cell::Cell::new(f64::NAN);
            let dphi = zs.iter().map(|&z| (sc.phi_near(z, &near) - g_inverse(sc.g0.unwrap() + sc.k_integral(z), sc.eps)).abs()).fold(0.0, f64::max);
            assert!(dphi < 1e-12, "case {k}: phi {dphi:e}");
        }
    }
}
