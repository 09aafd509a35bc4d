//! `∂f/∂p` of the semi-discrete system in closed form (docs/sensitivity.md,
//! "How df/dp is formed"), for the parameters of the segregation law (A, B,
//! E of (2.8)), of the mixture (chi_mu of (2.3), R_d and d_l of (2.7)), of
//! mu(I) (mu1, mu2, I0 of (2.2), with `A_reg` continuous at I1 and the joint
//! below I_min) and of the plate (p_w, mu_w, u_w). At fixed `y` each is the
//! derivative of the face stress `sigma = s p (1 - chi_mu phi_f) mu(I)`,
//! `I = |g| dbar isq`, `isq = sqrt(rho / p)`, and of the face flux `F = |g|
//! dbar² b`, `b = c1 (1 + eps (1 - phi_f)) W(Pe) - A (phi_R - phi_L)/dz`,
//! `Pe = c1 (1 + eps (1 - phi_f)) dz / A`, `c1 = B rho g (R_d - 1) / p`,
//! assembled as the right-hand side assembles the faces.
//!
//! Three of them move the depth `H = (mu_w / mu1 - 1) p_w / (rho g Phi)`
//! (2.4) unless `domain.depth` fixes it: p_w, mu_w and mu1. At fixed `y`
//! (in `u_hat`, at fixed `z_hat`) H scales the face shear `g = u_w N (u_R -
//! u_L) / H` as `1/H`, the cell width `dz = H / N` as `H`, and a lithostatic
//! face's pressure `p_w + rho Phi g z` through `z = z_hat H`; the rows'
//! factors `N / (rho Phi u_w²)` and `N / u_w` do not hold H, so `∂f/∂p`
//! carries `(∂H/∂p) ∂f/∂H` beside the direct part (p_w in every face's
//! pressure, mu_w and p_w in a stress plate's `-mu_w p_w`). u_w moves the
//! time map only: `g` grows as u_w, the momentum rows' factor falls as
//! `u_w⁻²` and the concentration rows' as `u_w⁻¹`, so the stress term
//! gives `(g ∂sigma/∂g - 2 sigma) / u_w` per face and the flux term,
//! `F` growing as `|g|`, nothing.

#[cfg(target_arch = "x86_64")]
use crate::physics::lanes::F4;
use crate::physics::lanes::Real;

use super::{Discretisation, FaceInputs, WallCondition};

/// At most this many closed forms at once (one per [`ClosedForm`]).
pub const MAX_CLOSED: usize = 12;

/// Interior faces per pass of the two-field loop: stack arrays of this
/// length per parameter hold a pass's face values (small, since they are
/// zeroed at each call).
const CHUNK: usize = 16;

/// What the closed forms asked for need of a face: mu, its slope, its
/// derivatives in the law's constants, the flux.
#[derive(Clone, Copy)]
struct Needs {
    stress: bool,
    slope: bool,
    law: bool,
    flux: bool,
}

impl Needs {
    fn of(which: &[ClosedForm]) -> Needs {
        use ClosedForm::*;
        let any = |f: fn(&ClosedForm) -> bool| which.iter().any(f);
        Needs {
            stress: any(|w| !matches!(w, Diffusion | SegregationB | SegregationE | Mu2 | I0)),
            slope: any(|w| !matches!(w, Diffusion | SegregationB | SegregationE | Mu2 | I0 | ChiMu)),
            law: any(|w| matches!(w, Mu1 | Mu2 | I0)),
            flux: any(|w| !matches!(w, ChiMu | WallVelocity | Mu2 | I0)),
        }
    }
}

/// A parameter whose `∂f/∂p` the scheme gives in closed form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClosedForm {
    /// `segregation.diffusion`, A.
    Diffusion,
    /// `segregation.b`, B.
    SegregationB,
    /// `segregation.e`, E.
    SegregationE,
    /// `mixture.chi_mu`.
    ChiMu,
    /// `mixture.size_ratio`, R_d.
    SizeRatio,
    /// `mixture.d_large`, d_l.
    DLarge,
    /// `wall.velocity`, u_w: it sets the time map (`t_hat = u_w t / H`)
    /// and the plate's speed, not the depth.
    WallVelocity,
    /// `wall.pressure`, p_w: every face's pressure, and the depth.
    WallPressure,
    /// `wall.friction`, mu_w: the depth, and a stress plate's stress.
    WallFriction,
    /// `rheology.mu1`: mu(I), and the depth.
    Mu1,
    /// `rheology.mu2`.
    Mu2,
    /// `rheology.i0`.
    I0,
}

impl ClosedForm {
    /// The parameter of a case key, if its `∂f/∂p` is in closed form.
    pub fn of_key(key: &str) -> Option<ClosedForm> {
        Some(match key {
            "segregation.diffusion" => ClosedForm::Diffusion,
            "segregation.b" => ClosedForm::SegregationB,
            "segregation.e" => ClosedForm::SegregationE,
            "mixture.chi_mu" => ClosedForm::ChiMu,
            "mixture.size_ratio" => ClosedForm::SizeRatio,
            "mixture.d_large" => ClosedForm::DLarge,
            "wall.velocity" => ClosedForm::WallVelocity,
            "wall.pressure" => ClosedForm::WallPressure,
            "wall.friction" => ClosedForm::WallFriction,
            "rheology.mu1" => ClosedForm::Mu1,
            "rheology.mu2" => ClosedForm::Mu2,
            "rheology.i0" => ClosedForm::I0,
            _ => return None,
        })
    }
}

impl Discretisation {
    /// `(∂H/∂p) / H` of each of `which`: 0 where it does not move the depth
    /// or `domain.depth` fixes it.
    fn depth_log_derivatives(&self, which: &[ClosedForm]) -> [f64; MAX_CLOSED] {
        let pr = &self.p;
        let mu1 = pr.rheology.mu1;
        let mut out = [0.0; MAX_CLOSED];
        if pr.depth_given {
            return out;
        }
        for (k, w) in which.iter().enumerate() {
            out[k] = match w {
                ClosedForm::WallPressure => 1.0 / pr.p_w,
                ClosedForm::WallFriction => 1.0 / (pr.mu_w - mu1),
                ClosedForm::Mu1 => -pr.mu_w / (mu1 * (pr.mu_w - mu1)),
                _ => 0.0,
            };
        }
        out
    }

    /// Face `f`'s inputs for [`Discretisation::one_face`], any face
    /// of any model: the sides' velocities chosen so that `gs (ur - ul)` is
    /// the face's shear (the plate's `2 gs (u_0 - 1)` at the top, `-2 gs
    /// u_(N-1)` at the bottom, the prescribed `u` of the segregation model)
    /// and both sides' concentration the face's at a wall.
    fn any_face_inputs(&self, y: &[f64], f: usize) -> FaceInputs<f64> {
        let n = self.n;
        let (ul, ur, pl, pr) = if f == 0 {
            (2.0, 2.0 * self.u(y, 0), self.phi(y, 0), self.phi(y, 0))
        } else if f == n {
            (2.0 * self.u(y, n - 1), 0.0, self.phi(y, n - 1), self.phi(y, n - 1))
        } else {
            (self.u(y, f - 1), self.u(y, f), self.phi(y, f - 1), self.phi(y, f))
        };
        FaceInputs { ul, ur, pl, pr, p: self.p_face[f], isq: self.inv_sq[f], c1: self.c1[f] }
    }

    /// What every closed form of a face shares, from its inputs: one face
    /// or four ([`Real`]).
    #[inline(always)]
    fn face_common<T: Real>(&self, x: FaceInputs<T>, needs: Needs) -> Common<T> {
        let pr = &self.p;
        let (zero, one, two) = (T::splat(0.0), T::splat(1.0), T::splat(2.0));
        let g = T::splat(self.gs) * (x.ur - x.ul);
        let gd = g.abs();
        let phif = T::splat(0.5) * (x.pl + x.pr);
        let (d, _) = pr.dbar(phif);
        let i = gd * d * x.isq;
        let (m, dm) = match (needs.slope, needs.stress) {
            (true, _) => pr.rheology.mu_dmu(i),
            (false, true) => (pr.rheology.mu_t(i), zero),
            (false, false) => (zero, zero),
        };
        let law = if needs.law { pr.rheology.mu_dparams(i) } else { [zero; 3] };
        let (s, c) = (g.sign(), one - T::splat(pr.chi_mu) * phif);
        let sp = s * x.p;
        // sigma in ln|g| (I grows as |g|) and in p (I as p^(-1/2)); then in
        // ln H, through g (as 1/H) and a lithostatic face's p - p_w (as H).
        let ds_lng = sp * c * dm * i;
        let ds_p = s * c * (m - T::splat(0.5) * i * dm);
        let over_pw = x.p - T::splat(pr.p_w);
        let mut k = Common { gd, phif, d, m, dm, law, c, sp, ds_lng, ds_p, ds_lnh: over_pw * ds_p - ds_lng, b: zero, fl_c1: zero, fl_lnh: zero, fl_p: zero, w: zero, dw_pe: zero, pe: zero, br: zero };
        if needs.flux {
            let (l, r, c1) = (x.pl, x.pr, x.c1);
            let d2 = d * d;
            let (dz_a, a_dz) = (T::splat(self.dz / pr.a), T::splat(pr.a / self.dz));
            k.br = one + T::splat(pr.eps()) * (one - phif);
            k.pe = c1 * k.br * dz_a;
            let sq = k.pe.mul_add(k.pe, T::splat(4.0)).sqrt();
            let theta = one - two / sq;
            let dtheta = two * k.pe / (sq * sq * sq);
            let wc = phif * (one - phif);
            let wu = l * (one - r);
            k.w = theta.mul_add(wu - wc, wc);
            k.dw_pe = (wu - wc) * dtheta;
            k.b = c1 * k.br * k.w - a_dz * (r - l);
            // F in c1 (which falls as 1/p), in ln dz (as H) and in ln H.
            k.fl_c1 = gd * d2 * k.br * (k.w + k.pe * k.dw_pe);
            k.fl_p = -k.fl_c1 * c1 * x.isq * x.isq * T::splat(1.0 / pr.rho);
            let fl_lndz = gd * d2 * (c1 * k.br * k.dw_pe * k.pe + a_dz * (r - l));
            k.fl_lnh = fl_lndz - gd * d2 * k.b + over_pw * k.fl_p;
        }
        k
    }

    /// `(∂sigma/∂p, ∂F/∂p)` of a face for one parameter, from the face's
    /// inputs and [`Discretisation::face_common`]; `dlnh` its `(∂H/∂p)/H`
    /// ([`Discretisation::depth_log_derivatives`]).
    #[inline(always)]
    fn param_face<T: Real>(&self, x: FaceInputs<T>, k: &Common<T>, which: ClosedForm, dlnh: f64) -> (T, T) {
        let pr = &self.p;
        let (zero, one, two) = (T::splat(0.0), T::splat(1.0), T::splat(2.0));
        let (l, r, c1, d, d2) = (x.pl, x.pr, x.c1, k.d, k.d * k.d);
        let dz_a = T::splat(self.dz / pr.a);
        // 1/p = isq² / rho: c1 = B rho g (R_d - 1) / p in B and in R_d.
        let inv_p_rho = x.isq * x.isq;
        let h = T::splat(dlnh);
        match which {
            ClosedForm::ChiMu => (-k.sp * k.phif * k.m, zero),
            ClosedForm::SizeRatio => {
                let d_rd = -k.phif * T::splat(pr.d_l / (pr.r_d * pr.r_d));
                let c1_rd = T::splat(pr.b * pr.g) * inv_p_rho;
                let br_rd = T::splat(pr.e) * (one - k.phif);
                let cb_rd = c1_rd * k.br + c1 * br_rd;
                let b_rd = cb_rd * k.w + c1 * k.br * k.dw_pe * cb_rd * dz_a;
                (k.sp * k.c * k.dm * k.gd * x.isq * d_rd, k.gd * (two * d * d_rd * k.b + d2 * b_rd))
            }
            ClosedForm::DLarge => {
                let d_dl = d * T::splat(1.0 / pr.d_l);
                (k.sp * k.c * k.dm * k.gd * x.isq * d_dl, k.gd * two * d * d_dl * k.b)
            }
            ClosedForm::Diffusion => (zero, k.gd * d2 * (c1 * k.br * k.dw_pe * (-k.pe * T::splat(1.0 / pr.a)) - (r - l) * T::splat(1.0 / self.dz))),
            ClosedForm::SegregationB => (zero, k.fl_c1 * T::splat(pr.g * (pr.r_d - 1.0)) * inv_p_rho),
            ClosedForm::SegregationE => {
                let br_e = T::splat(pr.r_d - 1.0) * (one - k.phif);
                (zero, k.gd * d2 * (c1 * br_e * k.w + c1 * k.br * k.dw_pe * (c1 * br_e * dz_a)))
            }
            ClosedForm::WallVelocity => ((k.ds_lng - two * k.sp * k.c * k.m) * T::splat(1.0 / pr.u_w), zero),
            ClosedForm::WallPressure => (h * k.ds_lnh + k.ds_p, h * k.fl_lnh + k.fl_p),
            ClosedForm::WallFriction => (h * k.ds_lnh, h * k.fl_lnh),
            ClosedForm::Mu1 => (h * k.ds_lnh + k.sp * k.c * k.law[0], h * k.fl_lnh),
            ClosedForm::Mu2 => (k.sp * k.c * k.law[1], zero),
            ClosedForm::I0 => (k.sp * k.c * k.law[2], zero),
        }
    }

    /// Face `f`'s `(∂sigma/∂p, ∂F/∂p)` for each of `params`, any face of
    /// any model: a stress plate's own at the top, no flux through a wall
    /// (a method, not a closure, so that it is compiled with the AVX2
    /// loop's target features where it is inlined into it).
    #[inline(always)]
    fn one_face(&self, y: &[f64], f: usize, params: &[ClosedForm], needs: Needs, dlnh: &[f64; MAX_CLOSED]) -> ([f64; MAX_CLOSED], [f64; MAX_CLOSED]) {
        let x = self.any_face_inputs(y, f);
        let k = self.face_common::<f64>(x, needs);
        let (mut ds, mut dfl) = ([0.0; MAX_CLOSED], [0.0; MAX_CLOSED]);
        let plate = f == 0 && self.p.wall == WallCondition::Stress;
        let flux = f > 0 && f < self.n && self.iphi(0).is_some();
        for (j, w) in params.iter().enumerate() {
            let (a, b) = self.param_face::<f64>(x, &k, *w, dlnh[j]);
            ds[j] = if plate { self.stress_plate_derivative(*w) } else { a };
            dfl[j] = if flux { b } else { 0.0 };
        }
        (ds, dfl)
    }

    /// A stress plate's `∂sigma/∂p` (its stress `-mu_w p_w`; the momentum
    /// row's factor for u_w): replaces the face's.
    fn stress_plate_derivative(&self, w: ClosedForm) -> f64 {
        let pr = &self.p;
        match w {
            ClosedForm::WallVelocity => 2.0 * pr.mu_w * pr.p_w / pr.u_w,
            ClosedForm::WallPressure => -pr.mu_w,
            ClosedForm::WallFriction => -pr.p_w,
            _ => 0.0,
        }
    }

    /// Adds face `f`'s `(∂sigma/∂p, ∂F/∂p)` to the rates of the cells on
    /// both sides, as the right-hand side adds its stress and flux.
    #[inline(always)]
    fn add_param_face(&self, f: usize, which: &[(usize, ClosedForm)], ds: &[f64], dfl: &[f64], out: &mut [Vec<f64>]) {
        for (k, (j, _)) in which.iter().enumerate() {
            let o = &mut out[*j];
            if let Some(i) = f.checked_sub(1) {
                // The bottom face of cell f - 1.
                if let Some(r) = self.iu(i) {
                    o[r] += self.cu * ds[k];
                }
                if let Some(r) = self.iphi(i) {
                    o[r] -= self.cphi * dfl[k];
                }
            }
            if f < self.n {
                // The top face of cell f.
                if let Some(r) = self.iu(f) {
                    o[r] -= self.cu * ds[k];
                }
                if let Some(r) = self.iphi(f) {
                    o[r] += self.cphi * dfl[k];
                }
            }
        }
    }

    /// [`Discretisation::df_dp_closed`]; with `V` (x86-64 with AVX2 only)
    /// the two-field models' interior faces four at a time.
    #[inline(always)]
    ///
    /// With `faces` (the two-field models only) the same pass keeps each
    /// interior face's Jacobian derivatives ([`Linearisation`]).
    pub(super) fn df_dp_closed_any<const V: bool>(&self, y: &[f64], which: &[(usize, ClosedForm)], out: &mut [Vec<f64>], mut faces: Option<&mut [Vec<f64>; 5]>) {
        assert!(which.len() <= MAX_CLOSED, "at most one of each closed form");
        let mut kinds = [ClosedForm::ChiMu; MAX_CLOSED];
        for (k, w) in which.iter().enumerate() {
            kinds[k] = w.1;
        }
        let params = &kinds[..which.len()];
        let needs = Needs::of(params);
        let dlnh = self.depth_log_derivatives(params);
        let n = self.n;
        if self.len() != 2 * n {
            assert!(faces.is_none(), "a linearisation of the two-field models only");
            // The one-field models face by face, added into zeros.
            for (j, _) in which {
                out[*j].fill(0.0);
            }
            for f in 0..=n {
                let (ds, dfl) = self.one_face(y, f, params, needs, &dlnh);
                self.add_param_face(f, which, &ds, &dfl, out);
            }
            return;
        }
        // The two-field models by chunks of faces, as `rhs_cells_any`: slot 0
        // of each parameter's arrays is the face above the chunk.
        let (cu, cphi) = (self.cu, self.cphi);
        let (mut ds, mut dfl) = ([[0.0; CHUNK + 1]; MAX_CLOSED], [[0.0; CHUNK + 1]; MAX_CLOSED]);
        let (top, _) = self.one_face(y, 0, params, needs, &dlnh);
        for k in 0..params.len() {
            ds[k][0] = top[k];
        }
        for f0 in (1..n).step_by(CHUNK) {
            let m = CHUNK.min(n - f0);
            let mut j = 0;
            #[cfg(target_arch = "x86_64")]
            while V && j + 4 <= m {
                let x = self.face_inputs4(y, f0 + j);
                if let Some(d) = faces.as_deref_mut() {
                    let v = self.interior_derivatives(x);
                    for k in 0..5 {
                        v[k].store(&mut d[k][f0 + j..]);
                    }
                }
                let common = self.face_common::<F4>(x, needs);
                for (k, w) in params.iter().enumerate() {
                    let (a, b) = self.param_face::<F4>(x, &common, *w, dlnh[k]);
                    a.store(&mut ds[k][j + 1..]);
                    b.store(&mut dfl[k][j + 1..]);
                }
                j += 4;
            }
            for j in j..m {
                let x = self.face_inputs(y, f0 + j);
                if let Some(d) = faces.as_deref_mut() {
                    let v = self.interior_derivatives(x);
                    for k in 0..5 {
                        d[k][f0 + j] = v[k];
                    }
                }
                let common = self.face_common::<f64>(x, needs);
                for (k, w) in params.iter().enumerate() {
                    (ds[k][j + 1], dfl[k][j + 1]) = self.param_face::<f64>(x, &common, *w, dlnh[k]);
                }
            }
            // Cells f0 - 1 .. f0 + m - 2, each between slots j and j + 1.
            for (k, (o, _)) in which.iter().enumerate() {
                let (a, b, o) = (&ds[k], &dfl[k], &mut out[*o]);
                for j in 0..m {
                    let c = 2 * (f0 - 1 + j);
                    o[c] = cu * (a[j + 1] - a[j]);
                    o[c + 1] = cphi * (b[j] - b[j + 1]);
                }
                (ds[k][0], dfl[k][0]) = (ds[k][m], dfl[k][m]);
            }
        }
        // The last cell, between face n - 1 (or the plate) and the bottom.
        let (bottom, _) = self.one_face(y, n, params, needs, &dlnh);
        for (k, (o, _)) in which.iter().enumerate() {
            let c = 2 * (n - 1);
            out[*o][c] = cu * (bottom[k] - ds[k][0]);
            out[*o][c + 1] = cphi * dfl[k][0];
        }
    }
}

/// A face's quantities that its closed forms share
/// ([`Discretisation::face_common`]).
#[derive(Clone, Copy)]
struct Common<T> {
    gd: T,
    phif: T,
    d: T,
    m: T,
    dm: T,
    law: [T; 3],
    c: T,
    sp: T,
    ds_lng: T,
    ds_p: T,
    ds_lnh: T,
    b: T,
    fl_c1: T,
    fl_lnh: T,
    fl_p: T,
    w: T,
    dw_pe: T,
    pe: T,
    br: T,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::params::{Domain, Material, Mixture, Physical, Pressure, PressureProfile, Segregation, Wall};
    use crate::physics::rheology::RheologyConstants;
    use crate::physics::{Model, Params};

    /// A sheared, graded state of `d`'s model.
    fn state(d: &Discretisation) -> Vec<f64> {
        let mut y = vec![0.0; d.len()];
        for i in 0..d.n {
            let z = (i as f64 + 0.5) / d.n as f64;
            if let Some(k) = d.iu(i) {
                y[k] = (1.0 - z).powf(1.3) + 0.02 * (7.0 * z).sin();
            }
            if let Some(k) = d.iphi(i) {
                y[k] = 0.5 + 0.45 * (5.0 * (z - 0.45)).tanh();
            }
        }
        y
    }

    /// A case's constants, from which [`Params::new`] derives the depth,
    /// `A_reg` and the rest as a run does.
    #[derive(Clone)]
    struct Consts {
        material: Material,
        rheology: RheologyConstants,
        mixture: Mixture,
        segregation: Segregation,
        wall: Wall,
        pressure: Pressure,
        domain: Domain,
    }

    impl Consts {
        fn params(&self) -> Params {
            Params::new(&Physical {
                material: &self.material,
                rheology: &self.rheology,
                mixture: &self.mixture,
                segregation: &self.segregation,
                wall: &self.wall,
                pressure: &self.pressure,
                domain: &self.domain,
            })
        }

        fn slot(&mut self, w: ClosedForm) -> &mut f64 {
            match w {
                ClosedForm::Diffusion => &mut self.segregation.diffusion,
                ClosedForm::SegregationB => &mut self.segregation.b,
                ClosedForm::SegregationE => &mut self.segregation.e,
                ClosedForm::ChiMu => &mut self.mixture.chi_mu,
                ClosedForm::SizeRatio => &mut self.mixture.size_ratio,
                ClosedForm::DLarge => &mut self.mixture.d_large,
                ClosedForm::WallVelocity => &mut self.wall.velocity,
                ClosedForm::WallPressure => &mut self.wall.pressure,
                ClosedForm::WallFriction => &mut self.wall.friction,
                ClosedForm::Mu1 => &mut self.rheology.mu1,
                ClosedForm::Mu2 => &mut self.rheology.mu2,
                ClosedForm::I0 => &mut self.rheology.i0,
            }
        }
    }

    /// Each closed form equals central differences of the right-hand side
    /// of the case rebuilt at the other value (so the depth and `A_reg`
    /// move as in a run; step 1e-5 of the value, or 1e-4 where it is 0:
    /// truncation about 1e-10 relative, rounding about 1e-11 / 1e-5) to
    /// 1e-6 of the largest entry plus the differences' rounding, in every
    /// model, with both pressures, both walls, a given depth, the chord
    /// joint and a given `A_reg` (the blended law).
    #[test]
    fn closed_forms_equal_differences_of_the_right_hand_side() {
        use ClosedForm::*;
        let all = [Diffusion, SegregationB, SegregationE, ChiMu, SizeRatio, DLarge, WallVelocity, WallPressure, WallFriction, Mu1, Mu2, I0];
        let base = Consts {
            material: Material::default(),
            rheology: RheologyConstants::default(),
            mixture: Mixture { chi_mu: 0.02, ..Mixture::default() },
            segregation: Segregation::default(),
            wall: Wall::default(),
            pressure: Pressure::default(),
            domain: Domain::default(),
        };
        let h = base.params().h;
        let variants: Vec<(&str, Consts)> = vec![
            ("constant pressure, velocity plate", base.clone()),
            ("lithostatic, stress plate", Consts { pressure: Pressure { profile: PressureProfile::Lithostatic }, wall: Wall { condition: WallCondition::Stress, ..Wall::default() }, ..base.clone() }),
            ("lithostatic, given depth", Consts { pressure: Pressure { profile: PressureProfile::Lithostatic }, domain: Domain { depth: Some(1.3 * h) }, ..base.clone() }),
            ("chord joint, given A_reg", Consts { rheology: RheologyConstants { joint: crate::physics::rheology::Joint::Chord, a_reg: Some(1.5647e4), i_min: 1e-3, ..RheologyConstants::default() }, ..base.clone() }),
        ];
        for model in [Model::Coupled, Model::Momentum, Model::Segregation] {
            for (what, consts) in &variants {
                let p = consts.params();
                let n = 24;
                let phi0: Vec<f64> = (0..n).map(|i| if i < n / 2 { 1.0 } else { 0.0 }).collect();
                let d = Discretisation::new(p.clone(), model, &phi0);
                let y = state(&d);
                let mut out = vec![vec![0.0; d.len()]; all.len()];
                let which: Vec<(usize, ClosedForm)> = all.iter().copied().enumerate().collect();
                d.df_dp_closed(&y, &which, &mut out);
                let mut f0 = vec![0.0; d.len()];
                d.rhs(&y, &mut f0);
                for (k, w) in all.iter().enumerate() {
                    let v = *consts.clone().slot(*w);
                    let step = if v == 0.0 { 1e-4 } else { 1e-5 * v.abs() };
                    let rhs_at = |x: f64| {
                        let mut c = consts.clone();
                        *c.slot(*w) = x;
                        let dq = Discretisation::new(c.params(), model, &phi0);
                        let mut f = vec![0.0; dq.len()];
                        dq.rhs(&y, &mut f);
                        f
                    };
                    let (hi, lo) = (rhs_at(v + step), rhs_at(v - step));
                    let dq: Vec<f64> = hi.iter().zip(&lo).map(|(a, b)| (a - b) / (2.0 * step)).collect();
                    // The differences' own rounding, 1e3 eps |f| / h: what a derivative
                    // that vanishes (u_w in the segregation model) is measured against.
                    let noise = 1e3 * f64::EPSILON * f0.iter().fold(0.0f64, |m, x| m.max(x.abs())) / step;
                    let scale = dq.iter().chain(&out[k]).fold(0.0f64, |m, x| m.max(x.abs()));
                    let err = out[k].iter().zip(&dq).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                    assert!(err <= 1e-6 * scale + noise, "{model:?}, {what}, {w:?}: error {err:e} of {scale:e} (rounding {noise:e})");
                }
                // Four faces at a time (where the CPU has AVX2) and one at a time agree.
                let mut one = vec![vec![0.0; d.len()]; all.len()];
                d.df_dp_closed_any::<false>(&y, &which, &mut one, None);
                for (a, b) in out.iter().flatten().zip(one.iter().flatten()) {
                    assert!((a - b).abs() <= 1e-13 * a.abs().max(b.abs()).max(1e-300), "{model:?}: {a} against {b}");
                }
                if d.linearises() {
                    linearisation_agrees(&d, &y, &which, &out, what);
                }
            }
        }
    }

    /// The linearisation's `df/dp` is `df_dp_closed`'s, and its `J v` the
    /// product with the entries of the analytic Jacobian, for vectors of
    /// both signs in every unknown, to rounding (1e-13 of the largest term).
    fn linearisation_agrees(d: &Discretisation, y: &[f64], which: &[(usize, ClosedForm)], dfdp: &[Vec<f64>], what: &str) {
        let mut lin = crate::physics::Linearisation::for_cells(d.n);
        let mut out = vec![vec![f64::NAN; d.len()]; which.len()];
        d.linearise(y, which, &mut out, &mut lin);
        assert_eq!(out, dfdp, "{what}: the linearisation's df/dp");
        for seed in 0..3 {
            let v: Vec<f64> = (0..d.len()).map(|k| ((k * 7 + seed * 13) % 11) as f64 / 5.0 - 1.0).collect();
            let mut jv = vec![0.0; d.len()];
            d.jacobian_times(y, &v, &mut jv);
            let mut terms = 0.0f64;
            d.jacobian_entries(y, &mut |_, c, x| terms = terms.max((x * v[c]).abs()));
            let base = vec![0.5; d.len()];
            let mut got = vec![f64::NAN; d.len()];
            d.linearised_times_plus(&lin, &v, &base, &mut got);
            // And one face at a time, as where the CPU has no AVX2.
            let mut scalar = vec![f64::NAN; d.len()];
            d.linearised_times_plus_scalar(&lin, &v, &base, &mut scalar);
            for (k, ((a, s), b)) in got.iter().zip(&scalar).zip(&jv).enumerate() {
                assert!((a - 0.5 - b).abs() <= 1e-13 * terms, "{what}: (J v)[{k}] = {} against {b}", a - 0.5);
                assert!((s - a).abs() <= 1e-14 * terms, "{what}: (J v)[{k}] one face at a time {s} against {a}");
            }
        }
    }
}
