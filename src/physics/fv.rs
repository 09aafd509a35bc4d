//! Conservative finite volumes for docs/model.md §3 (paper 2.1b, 2.5a, 2.8), in
//! the variables `uhat = u/u_w`, `phi` and `that = u_w t / H`.
//!
//! N uniform cells of width `dz = H/N`; face `f` (0..=N) lies between cells
//! `f-1` (above) and `f` (below), face 0 at the plate, face N at the bottom.
//!
//! - Momentum: `duhat_i/dthat = N (sigma_{i+1} - sigma_i) / (rho Phi u_w^2)`
//!   with the face stress `sigma = mubar(I, phi_f) p_f sign(du/dz)`. The face
//!   gradient is `(u_R - u_L)/dz` inside, `(u_0 - u_w)/(dz/2)` at a moving
//!   plate and `(0 - u_{N-1})/(dz/2)` at the bottom; a stress plate sets
//!   `sigma_0 = -mu_w p_w`. `phi_f` is the mean of the two cells (the cell
//!   itself on a wall face).
//! - Segregation: `dphi_i/dthat = -N (F_{i+1} - F_i) / u_w`, `F = 0` on both
//!   walls, so `sum phi_i` is conserved by construction. Inside,
//!   `F = gammadot dbar^2 [ (B rho g (R_d-1)/p) (1 + eps (1 - phi_f)) W - A (phi_R - phi_L)/dz ]`
//!   with the advective weight `W = (1 - theta) phi_f (1 - phi_f) + theta phi_L (1 - phi_R)`:
//!   central where the cell Peclet number `Pe = f_sl dz / D` is small, the
//!   upwind (monotone) flux `phi_L (1 - phi_R)` where it is large, blended
//!   by `theta = 1 - 2 / sqrt(4 + Pe^2)`. Since `(1 - theta) Pe < 2` always,
//!   a cell at `phi = 0` (or 1) cannot be emptied (or overfilled) by its
//!   neighbours: `[0, 1]` is invariant for the semi-discrete system at every
//!   Peclet number, and `theta = O(Pe^2) = O(dz^2)` keeps second order where
//!   the profile is resolved. `Pe` does not depend on the shear rate (f_sl
//!   and D both scale with it).
//!
//! Unknowns are interleaved `(u_0, phi_0, u_1, phi_1, ...)` in the coupled
//! model, so the Jacobian is banded with upper and lower bandwidth 3; the
//! single-field models are tridiagonal (bandwidths 1). The Jacobian is in
//! `fv/jacobian.rs`.

mod jacobian;
mod linearised;
mod param_derivatives;
mod simd;

pub use jacobian::JacobianSink;
pub use linearised::Linearisation;
pub use param_derivatives::ClosedForm;

use serde::{Deserialize, Serialize};

use crate::physics::params::WallCondition;
#[cfg(target_arch = "x86_64")]
use crate::physics::lanes::F4;
use crate::physics::lanes::Real;
use crate::physics::params::Params;

/// One face's stress and segregation flux, with their derivatives with
/// respect to at most four unknowns (`(index, value)` pairs).
#[derive(Clone, Copy, Default)]
struct Face {
    sigma: f64,
    ds: [(usize, f64); 4],
    ns: usize,
    flux: f64,
    df: [(usize, f64); 4],
    nf: usize,
    /// Velocity gradient du/dz (1/s).
    g: f64,
}

impl Face {
    fn push_s(&mut self, k: Option<usize>, v: f64) {
        if let Some(k) = k {
            self.ds[self.ns] = (k, v);
            self.ns += 1;
        }
    }
    fn push_f(&mut self, k: Option<usize>, v: f64) {
        if let Some(k) = k {
            self.df[self.nf] = (k, v);
            self.nf += 1;
        }
    }
}

/// An interior face's inputs: the velocities and concentrations on its two
/// sides (`ul, ur, pl, pr`) and its pressure, `sqrt(rho/p)` and segregation
/// coefficient: one face or four ([`Real`]).
#[derive(Clone, Copy)]
struct FaceInputs<T> {
    ul: T,
    ur: T,
    pl: T,
    pr: T,
    p: T,
    isq: T,
    c1: T,
}

/// Interior faces per pass of the two-field face loops (`rhs`, `entries`):
/// stack arrays of this length hold a pass's face values, so the callbacks
/// allocate nothing.
const FACE_CHUNK: usize = 64;

/// Cell-centred quantities for the output.
#[derive(Clone, Copy, Debug)]
pub struct CellState {
    pub z: f64,
    pub u_hat: f64,
    pub phi: f64,
    pub gamma_dot: f64,
    pub inertial_number: f64,
    pub mu_bar: f64,
}

/// Which equations a run solves (docs/model.md §3: no more than a scene
/// needs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Model {
    /// Velocity and concentration, 2N unknowns.
    Coupled,
    /// Velocity alone, `phi` frozen at its initial profile, N unknowns.
    Momentum,
    /// Concentration alone under the uniform shear rate `u_w / H`, N unknowns.
    Segregation,
    /// Coupled, without the momentum's inertia: `d sigma/dz = 0` is an
    /// algebraic equation for `u`, an index-1 DAE solved by IDA. Valid for
    /// `t >> t_nu` (after the momentum transient).
    QuasiStatic,
}

/// The semi-discrete system `y' = f(y)` of one case. The quasi-static
/// model uses the same unknowns and `f`, but its velocity rows are the
/// algebraic equations `0 = f_u(y)` (the momentum balance without inertia);
/// see `solve::ModelSystem` (its mass) and `sundials_wrap::build_ida`.
#[derive(Clone, Debug)]
pub struct Discretisation {
    pub p: Params,
    pub model: Model,
    pub n: usize,
    /// Cell width (m).
    pub dz: f64,
    p_face: Vec<f64>,
    /// Per face: `sqrt(rho / p)` (I = |g| dbar sqrt(rho/p)) and the
    /// segregation coefficient `B rho g (R_d - 1) / p` (params.rs).
    inv_sq: Vec<f64>,
    c1: Vec<f64>,
    /// Concentration of the momentum model (frozen).
    phi_frozen: Vec<f64>,
    cu: f64,
    cphi: f64,
    gs: f64,
}

impl Discretisation {
    /// `phi0` is the initial concentration per cell (frozen for `momentum`).
    pub fn new(p: Params, model: Model, phi0: &[f64]) -> Self {
        let n = phi0.len();
        let h = p.depth;
        let dz = h / n as f64;
        let p_face: Vec<f64> = (0..=n).map(|f| p.pressure(f as f64 * dz)).collect();
        let inv_sq = p_face.iter().map(|&pf| (p.rho / pf).sqrt()).collect();
        let c1 = p_face.iter().map(|&pf| p.seg_coefficient(pf)).collect();
        Discretisation {
            inv_sq,
            c1,
            cu: n as f64 / (p.rho * p.phi_solid * p.u_w * p.u_w),
            cphi: n as f64 / p.u_w,
            gs: p.u_w * n as f64 / h,
            p,
            model,
            n,
            dz,
            p_face,
            phi_frozen: phi0.to_vec(),
        }
    }

    /// Number of unknowns.
    pub fn len(&self) -> usize {
        match self.model {
            Model::Coupled | Model::QuasiStatic => 2 * self.n,
            _ => self.n,
        }
    }
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Upper and lower bandwidths of the Jacobian.
    pub fn bandwidths(&self) -> (usize, usize) {
        match self.model {
            Model::Coupled | Model::QuasiStatic => (3, 3),
            _ => (1, 1),
        }
    }

    /// Depth of the centre of cell i (m).
    pub fn z(&self, i: usize) -> f64 {
        (i as f64 + 0.5) * self.dz
    }

    /// The unknown holding cell `i`'s `u_hat`, if the model solves it.
    pub fn iu(&self, i: usize) -> Option<usize> {
        match self.model {
            Model::Coupled | Model::QuasiStatic => Some(2 * i),
            Model::Momentum => Some(i),
            Model::Segregation => None,
        }
    }
    /// The unknown holding cell `i`'s `phi`, if the model solves it.
    pub fn iphi(&self, i: usize) -> Option<usize> {
        match self.model {
            Model::Coupled | Model::QuasiStatic => Some(2 * i + 1),
            Model::Segregation => Some(i),
            Model::Momentum => None,
        }
    }

    /// The cell of unknown `k`.
    pub fn cell_of(&self, k: usize) -> usize {
        if self.len() == 2 * self.n {
            k / 2
        } else {
            k
        }
    }

    /// Whether unknown `k` is a velocity (else a concentration).
    pub fn is_velocity(&self, k: usize) -> bool {
        match self.model {
            Model::Coupled | Model::QuasiStatic => k % 2 == 0,
            Model::Momentum => true,
            Model::Segregation => false,
        }
    }

    /// `uhat` of cell i.
    pub fn u(&self, y: &[f64], i: usize) -> f64 {
        match self.iu(i) {
            Some(k) => y[k],
            None => 1.0 - (i as f64 + 0.5) / self.n as f64,
        }
    }
    /// `phi` of cell i.
    pub fn phi(&self, y: &[f64], i: usize) -> f64 {
        match self.iphi(i) {
            Some(k) => y[k],
            None => self.phi_frozen[i],
        }
    }

    /// The state at rest with concentration `phi0`.
    pub fn initial_state(&self, phi0: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.len()];
        for (i, &phi) in phi0.iter().enumerate() {
            if let Some(k) = self.iphi(i) {
                y[k] = phi;
            }
        }
        y
    }

    /// Stress `sigma = s(g) p (1 - chi phi) mu(I)` at a face of pressure
    /// `p` and `sqrt(rho/p)` `isq`, and its derivatives in g and phi
    /// (zeros unless `D`: the right-hand side needs no derivatives). One
    /// face or four ([`Real`]).
    #[inline(always)]
    fn stress<T: Real, const D: bool>(&self, g: T, phi: T, p: T, isq: T) -> (T, T, T) {
        let pr = &self.p;
        let (d, dd) = pr.dbar(phi);
        let i = g.abs() * d * isq;
        let s = g.sign();
        let c = T::splat(1.0) - T::splat(pr.chi_mu) * phi;
        if !D {
            let m = pr.rheology.mu_t(i);
            return (s * p * c * m, T::splat(0.0), T::splat(0.0));
        }
        let (m, dm) = pr.rheology.mu_dmu(i);
        (s * p * c * m, p * c * dm * d * isq, s * p * (-T::splat(pr.chi_mu) * m + c * dm * g.abs() * dd * isq))
    }

    /// Segregation flux at an interior face with segregation coefficient
    /// `c1` and its derivatives in (gammadot, phi_L, phi_R) (zeros unless
    /// `D`). One face or four ([`Real`]).
    #[inline(always)]
    fn seg_flux<T: Real, const D: bool>(&self, gd: T, l: T, r: T, c1: T) -> (T, T, T, T) {
        let pr = &self.p;
        let one = T::splat(1.0);
        let phif = T::splat(0.5) * (l + r);
        let (d, dd) = pr.dbar(phif);
        let eps = T::splat(pr.eps());
        // dz / A and A / dz as constants: two divisions fewer per face.
        let (dz_a, a_dz) = (T::splat(self.dz / pr.a), T::splat(pr.a / self.dz));
        let br = one + eps * (one - phif);
        let dbr = -eps;
        let pe = c1 * br * dz_a;
        let dpe = c1 * dbr * dz_a;
        let sq = pe.mul_add(pe, T::splat(4.0)).sqrt();
        let theta = one - T::splat(2.0) / sq;
        let dtheta = T::splat(2.0) * pe / (sq * sq * sq) * dpe;
        let wc = phif * (one - phif);
        let dwc = one - T::splat(2.0) * phif;
        let wu = l * (one - r);
        let w = theta.mul_add(wu - wc, wc); // (1 - theta) wc + theta wu
        let dw_f = -dtheta * wc + (one - theta) * dwc + dtheta * wu;
        let dw_l = T::splat(0.5) * dw_f + theta * (one - r);
        let dw_r = T::splat(0.5) * dw_f - theta * l;
        let b = c1 * br * w - a_dz * (r - l);
        let zero = T::splat(0.0);
        if !D {
            let d2 = d * d;
            return (gd * d2 * b, zero, zero, zero);
        }
        let db_l = c1 * (T::splat(0.5) * dbr * w + br * dw_l) + a_dz;
        let db_r = c1 * (T::splat(0.5) * dbr * w + br * dw_r) - a_dz;
        let d2 = d * d;
        (gd * d2 * b, d2 * b, gd * (d * dd * b + d2 * db_l), gd * (d * dd * b + d2 * db_r))
    }

    /// The inputs of interior face `f` (of the two-field models): the
    /// velocities and concentrations on its two sides and its constants.
    #[inline(always)]
    fn face_inputs(&self, y: &[f64], f: usize) -> FaceInputs<f64> {
        let (ul, ur, pl, pr) = (y[2 * f - 2], y[2 * f], y[2 * f - 1], y[2 * f + 1]);
        FaceInputs { ul, ur, pl, pr, p: self.p_face[f], isq: self.inv_sq[f], c1: self.c1[f] }
    }

    /// [`Discretisation::face_inputs`] of faces `f .. f + 3` (`f + 3 <= n - 1`:
    /// cells `f - 1 .. f + 3`) in AVX2 lanes, deinterleaved from the state.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn face_inputs4(&self, y: &[f64], f: usize) -> FaceInputs<F4> {
        let (ul, pl) = F4::deinterleave(&y[2 * f - 2..2 * f + 6]);
        let (ur, pr) = F4::deinterleave(&y[2 * f..2 * f + 8]);
        FaceInputs { ul, ur, pl, pr, p: F4::load(&self.p_face[f..]), isq: F4::load(&self.inv_sq[f..]), c1: F4::load(&self.c1[f..]) }
    }

    /// The stress and flux of interior faces from their inputs: one face or
    /// four.
    #[inline(always)]
    fn interior_values<T: Real>(&self, x: FaceInputs<T>) -> (T, T) {
        let g = T::splat(self.gs) * (x.ur - x.ul);
        let sigma = self.stress::<T, false>(g, T::splat(0.5) * (x.pl + x.pr), x.p, x.isq).0;
        (sigma, self.seg_flux::<T, false>(g.abs(), x.pl, x.pr, x.c1).0)
    }

    /// The stress and segregation flux at face `f`, with their derivatives
    /// when `D` (the Jacobian) and without (the right-hand side).
    #[inline(always)]
    fn face<const D: bool>(&self, y: &[f64], f: usize) -> Face {
        let n = self.n;
        let mut out = Face::default();
        let has_u = self.iu(0).is_some();
        // The velocity gradient and its derivatives (dg/du_L, dg/du_R).
        let (g, dl, dr) = if !has_u {
            (-self.p.u_w / self.p.depth, 0.0, 0.0)
        } else if f == 0 {
            (2.0 * self.gs * (self.u(y, 0) - 1.0), 0.0, 2.0 * self.gs)
        } else if f == n {
            (-2.0 * self.gs * self.u(y, n - 1), -2.0 * self.gs, 0.0)
        } else {
            (self.gs * (self.u(y, f) - self.u(y, f - 1)), -self.gs, self.gs)
        };
        out.g = g;
        let (cl, cr) = (f.checked_sub(1), (f < n).then_some(f));
        // Face concentration: mean of the neighbours, one-sided on a wall.
        let (wl, wr) = match (cl, cr) {
            (Some(_), Some(_)) => (0.5, 0.5),
            (None, _) => (0.0, 1.0),
            (_, None) => (1.0, 0.0),
        };
        let phi_l = cl.map_or(0.0, |i| self.phi(y, i));
        let phi_r = cr.map_or(0.0, |i| self.phi(y, i));
        let phif = wl * phi_l + wr * phi_r;
        let iul = cl.and_then(|i| self.iu(i));
        let iur = cr.and_then(|i| self.iu(i));
        let ipl = cl.and_then(|i| self.iphi(i));
        let ipr = cr.and_then(|i| self.iphi(i));
        if has_u {
            if f == 0 && self.p.wall == WallCondition::Stress {
                out.sigma = -self.p.mu_w * self.p.p_w;
            } else {
                let (s, dsg, dsp) = self.stress::<f64, D>(g, phif, self.p_face[f], self.inv_sq[f]);
                out.sigma = s;
                out.push_s(iul, dsg * dl);
                out.push_s(iur, dsg * dr);
                if wl > 0.0 {
                    out.push_s(ipl, dsp * wl);
                }
                if wr > 0.0 {
                    out.push_s(ipr, dsp * wr);
                }
            }
        }
        if let (Some(_), Some(_), true) = (cl, cr, self.iphi(0).is_some()) {
            let (fl, dfg, dfl, dfr) = self.seg_flux::<f64, D>(g.abs(), phi_l, phi_r, self.c1[f]);
            out.flux = fl;
            let sg = g.sign();
            out.push_f(iul, dfg * sg * dl);
            out.push_f(iur, dfg * sg * dr);
            out.push_f(ipl, dfl);
            out.push_f(ipr, dfr);
        }
        out
    }

    /// The right-hand side; with `V` (x86-64 with AVX2 only) the interior
    /// faces four at a time.
    #[inline(always)]
    fn rhs_any<const V: bool>(&self, y: &[f64], ydot: &mut [f64]) {
        if self.len() == 2 * self.n {
            return self.rhs_cells_any::<V>(y, ydot, 0, self.n);
        }
        ydot.fill(0.0);
        for f in 0..=self.n {
            self.add_face(f, &self.face::<false>(y, f), ydot);
        }
    }

    /// The two-field models' rates of cells `c0 .. c1` into `out` (two per
    /// cell, `out[0]` the rate of `u_c0`). The wall faces through face(),
    /// the interior ones without the per-model index lookups (the same
    /// formulas: stress() and seg_flux()), a chunk of faces at a time:
    /// first every face's stress and flux, four faces at a time with `V`,
    /// then each cell's two rates from the faces above and below it,
    /// written once. A face's values do not depend on which chunk or lane
    /// computed it, so any split of the cells gives the same bits. The sums
    /// are those of adding face by face into zeros (add_face, faces 0 and
    /// n first, then 1, 2, ...), in that order, so the bits are too:
    /// `0 - a + b` for u and `0 + a - b` for phi (`0 +` turns a -0 into
    /// +0, as the sum into zeros does).
    #[inline(always)]
    fn rhs_cells_any<const V: bool>(&self, y: &[f64], out: &mut [f64], c0: usize, c1: usize) {
        let n = self.n;
        // Slot 0: the face above the chunk (the last of the one before).
        let (mut sigma, mut flux) = ([0.0; FACE_CHUNK + 1], [0.0; FACE_CHUNK + 1]);
        (sigma[0], flux[0]) = if c0 == 0 {
            let top = self.face::<false>(y, 0);
            (top.sigma, top.flux)
        } else {
            self.interior_values(self.face_inputs(y, c0))
        };
        let (cu, cphi) = (self.cu, self.cphi);
        // The interior faces below cells c0 .. c1 - 1: c0 + 1 ..= min(c1, n - 1).
        let end = c1.min(n - 1) + 1;
        for f0 in (c0 + 1..end).step_by(FACE_CHUNK) {
            let m = FACE_CHUNK.min(end - f0);
            let mut j = 0;
            #[cfg(target_arch = "x86_64")]
            while V && j + 4 <= m {
                let (s, fl) = self.interior_values(self.face_inputs4(y, f0 + j));
                s.store(&mut sigma[j + 1..]);
                fl.store(&mut flux[j + 1..]);
                j += 4;
            }
            for j in j..m {
                (sigma[j + 1], flux[j + 1]) = self.interior_values(self.face_inputs(y, f0 + j));
            }
            // Cells f0 - 1 .. f0 + m - 2, each between faces j and j + 1.
            for j in 0..m {
                let k = 2 * (f0 - 1 + j - c0);
                out[k] = (0.0 - cu * sigma[j]) + cu * sigma[j + 1];
                out[k + 1] = (0.0 + cphi * flux[j]) - cphi * flux[j + 1];
            }
            (sigma[0], flux[0]) = (sigma[m], flux[m]);
        }
        if c1 == n {
            // The last cell, between face n - 1 (or the plate) and the bottom.
            let bottom = self.face::<false>(y, n);
            let k = 2 * (n - 1 - c0);
            out[k] = (0.0 - cu * sigma[0]) + cu * bottom.sigma;
            out[k + 1] = (0.0 + cphi * flux[0]) - cphi * bottom.flux;
        }
    }

    /// Adds face `f`'s stress and flux to the cells on both sides.
    #[inline(always)]
    fn add_face(&self, f: usize, fc: &Face, ydot: &mut [f64]) {
        if let Some(i) = f.checked_sub(1) {
            // Bottom face of cell f-1.
            if let Some(k) = self.iu(i) {
                ydot[k] += self.cu * fc.sigma;
            }
            if let Some(k) = self.iphi(i) {
                ydot[k] -= self.cphi * fc.flux;
            }
        }
        if f < self.n {
            // Top face of cell f.
            if let Some(k) = self.iu(f) {
                ydot[k] -= self.cu * fc.sigma;
            }
            if let Some(k) = self.iphi(f) {
                ydot[k] += self.cphi * fc.flux;
            }
        }
    }

    /// The wall friction reached, `mubar p / p_w` at the plate
    /// (`-sigma / p_w` on face 0; `mu_w` itself for a stress plate); NaN
    /// when the model has no velocity.
    pub fn wall_friction(&self, y: &[f64]) -> f64 {
        if self.iu(0).is_none() {
            return f64::NAN;
        }
        -self.face::<false>(y, 0).sigma / self.p.p_w
    }

    /// Cell-centred velocity, concentration, shear rate, I and mubar.
    pub fn cells(&self, y: &[f64]) -> Vec<CellState> {
        let mut faces: Vec<f64> = (0..=self.n).map(|f| self.face::<false>(y, f).g).collect();
        if self.p.wall == WallCondition::Stress && self.iu(0).is_some() {
            // A stress plate fixes sigma, not u: the plate's shear rate is the
            // one that stress implies, `I_inv(mu_w p_w / (p (1 - chi phi)))`
            // (face() leaves the velocity-wall difference there, which the
            // right-hand side does not use).
            let (phi, p) = (self.phi(y, 0), self.p_face[0]);
            let i = self.p.rheology.inverse(self.p.mu_w * self.p.p_w / (p * (1.0 - self.p.chi_mu * phi)));
            faces[0] = -i * (p / self.p.rho).sqrt() / self.p.dbar(phi).0;
        }
        (0..self.n)
            .map(|i| {
                let z = self.z(i);
                let phi = self.phi(y, i);
                let gd = 0.5 * (faces[i] + faces[i + 1]).abs();
                let p = self.p.pressure(z);
                let inertial_number = self.p.inertial_number(gd, phi, p);
                CellState {
                    z,
                    u_hat: self.u(y, i),
                    phi,
                    gamma_dot: gd,
                    inertial_number,
                    mu_bar: (1.0 - self.p.chi_mu * phi) * self.p.rheology.mu(inertial_number),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::{Discretisation, Model};
    use crate::physics::initial::{InitialKind, InitialProfile};
    use crate::physics::params::Params;

    /// The paper's figure 3 case (R_d = 2, graded) on `cells` cells, at rest.
    fn fig3(cells: usize) -> (Discretisation, Vec<f64>) {
        let phi0 = InitialProfile::Step { kind: InitialKind::Graded, phi: 0.5 }.cells(cells);
        let d = Discretisation::new(Params::paper_defaults(), Model::Coupled, &phi0);
        let y0 = d.initial_state(&phi0);
        (d, y0)
    }

    /// States near those of a start from rest: velocities decreasing with
    /// depth (some faces still, below I_min, some in each branch of mu(I)),
    /// concentrations in [0, 1], from a fixed pseudo-random sequence.
    fn states(d: &Discretisation, y0: &[f64]) -> Vec<Vec<f64>> {
        let mut x = 0.5f64;
        let mut next = || {
            x = (x * 3.7 + 0.1).fract();
            x
        };
        let mut out = vec![y0.to_vec()];
        for scale in [1e-9, 1e-3, 0.3] {
            let mut y = y0.to_vec();
            for i in 0..d.n {
                let front = (-(i as f64) / (0.2 * d.n as f64)).exp();
                y[2 * i] = scale * front * (1.0 + 0.2 * next());
                y[2 * i + 1] = next();
            }
            out.push(y);
        }
        out
    }

    /// The right-hand side's chunked interior loop (compiled for AVX2 here)
    /// and the Jacobian's equal the face-by-face path they replace, bit for
    /// bit: the same IEEE operations per face, whatever the vector width and
    /// wherever the chunks end (N - 1 interior faces: 6, 63, 64, 65, 199).
    #[test]
    fn chunked_face_loops_equal_face_by_face() {
        for cells in [7, 64, 65, 66, 200] {
            let (d, y0) = fig3(cells);
            assert_eq!(d.len(), 2 * d.n);
            for y in states(&d, &y0) {
                let mut fast = vec![0.0; d.len()];
                d.rhs(&y, &mut fast);
                let mut plain = vec![0.0; d.len()];
                for f in 0..=d.n {
                    d.add_face(f, &d.face::<false>(&y, f), &mut plain);
                }
                for k in 0..d.len() {
                    assert_eq!(fast[k].to_bits(), plain[k].to_bits(), "N = {cells}, rhs[{k}]: {} against {}", fast[k], plain[k]);
                }
                let mut fast = Vec::new();
                d.jacobian_entries(&y, &mut |r, c, v| fast.push((r, c, v)));
                let mut plain = Vec::new();
                for f in 0..=d.n {
                    d.add_face_entries(f, &d.face::<true>(&y, f), &mut |r, c, v| plain.push((r, c, v)));
                }
                let sum = |e: &[(usize, usize, f64)]| {
                    let mut m = std::collections::BTreeMap::new();
                    for &(r, c, v) in e {
                        *m.entry((r, c)).or_insert(0.0) += v;
                    }
                    m
                };
                let (a, b) = (sum(&fast), sum(&plain));
                assert_eq!(a.len(), b.len(), "N = {cells}");
                for ((k, x), (k2, z)) in a.iter().zip(&b) {
                    assert_eq!(k, k2, "N = {cells}");
                    assert!((x - z).abs() <= 4.0 * f64::EPSILON * x.abs().max(z.abs()), "N = {cells}, J{k:?}: {x} against {z}");
                }
            }
        }
    }
}
