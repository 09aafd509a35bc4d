//! The resolved physical parameters of a case (docs/model.md §1), with the mixture
//! relations (§2): `dbar = (1 - chi_d phi) d_l` (paper 2.7),
//! `mubar = (1 - chi_mu phi) mu(I)` (2.3), the pressure (constant or
//! lithostatic, §3), the sheared-layer depth h (2.4) and the segregation
//! coefficients of (2.8).

use crate::case::{Case, PressureProfile, WallCondition};
use crate::lanes::Real;
use crate::rheology::Rheology;

#[derive(Clone, Debug, serde::Serialize)]
pub struct Params {
    pub rho: f64,
    pub phi_solid: f64,
    pub g: f64,
    pub rheology: Rheology,
    pub d_l: f64,
    pub r_d: f64,
    pub chi_d: f64,
    pub chi_mu: f64,
    /// Diffusion constant A, segregation constants B and E.
    pub a: f64,
    pub b: f64,
    pub e: f64,
    pub wall: WallCondition,
    pub p_w: f64,
    pub u_w: f64,
    pub mu_w: f64,
    pub profile: PressureProfile,
    /// The paper's sheared-layer depth h (2.4).
    pub h: f64,
    /// The domain depth H (h unless `domain.depth` is given).
    pub depth: f64,
}

impl Params {
    pub fn new(c: &Case) -> Self {
        let rho = c.material.grain_density;
        let phi_solid = c.material.solid_fraction;
        let g = c.material.gravity;
        let rheology = Rheology::new(&c.rheology);
        let h = (c.wall.friction / c.rheology.mu1 - 1.0) * c.wall.pressure / (rho * g * phi_solid);
        let r_d = c.mixture.size_ratio;
        Params {
            rho,
            phi_solid,
            g,
            rheology,
            d_l: c.mixture.d_large,
            r_d,
            chi_d: (r_d - 1.0) / r_d,
            chi_mu: c.mixture.chi_mu,
            a: c.segregation.diffusion,
            b: c.segregation.b,
            e: c.segregation.e,
            wall: c.wall.condition,
            p_w: c.wall.pressure,
            u_w: c.wall.velocity,
            mu_w: c.wall.friction,
            profile: c.pressure.profile,
            h,
            depth: c.domain.depth.unwrap_or(h),
        }
    }

    /// Pressure at depth z (docs/model.md §3).
    pub fn pressure(&self, z: f64) -> f64 {
        match self.profile {
            PressureProfile::Constant => self.p_w,
            PressureProfile::Lithostatic => self.p_w + self.rho * self.phi_solid * self.g * z,
        }
    }

    /// Mean grain diameter `dbar(phi)` and its derivative.
    #[inline(always)]
    pub fn dbar<T: Real>(&self, phi: T) -> (T, T) {
        ((T::splat(1.0) - T::splat(self.chi_d) * phi) * T::splat(self.d_l), T::splat(-self.chi_d * self.d_l))
    }

    /// `eps = E (R_d - 1)` of the segregation velocity's bracket.
    pub fn eps(&self) -> f64 {
        self.e * (self.r_d - 1.0)
    }

    /// `B rho g (R_d - 1) / p`: the segregation velocity per `gammadot dbar^2`
    /// without the bracket `1 + eps (1 - phi)`.
    pub fn seg_coefficient(&self, p: f64) -> f64 {
        self.b * self.rho * self.g * (self.r_d - 1.0) / p
    }

    /// `k(z) = B rho g (R_d - 1) / (A p(z))` of the zero-flux profile (docs/model.md §4.1).
    pub fn k(&self, z: f64) -> f64 {
        self.seg_coefficient(self.pressure(z)) / self.a
    }

    /// Segregation velocity f_sl (2.8) for shear rate `gd`, concentration `phi`, pressure `p`.
    pub fn f_sl(&self, gd: f64, phi: f64, p: f64) -> f64 {
        let d = self.dbar(phi).0;
        self.seg_coefficient(p) * gd * (1.0 + self.eps() * (1.0 - phi)) * d * d
    }

    /// Diffusivity `D = A gammadot dbar^2` (2.8).
    pub fn diffusivity(&self, gd: f64, phi: f64) -> f64 {
        let d = self.dbar(phi).0;
        self.a * gd * d * d
    }

    /// Inertial number `I = |du/dz| dbar / sqrt(p / rho)`.
    pub fn inertial_number(&self, gd: f64, phi: f64, p: f64) -> f64 {
        gd.abs() * self.dbar(phi).0 / (p / self.rho).sqrt()
    }
}
