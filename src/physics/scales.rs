//! Time scales and numbers of docs/model.md §5 (paper 3.5–3.10), with
//! `gammadot = u_w/h`, `dbar = dbar(phibar)` and the paper's
//! `muhat_w = mu_w (1 - 2.7 (1 - phibar) chi_mu)/(1 - chi_mu phibar)`:
//! `t_gamma = h/u_w`; `nu_g = muhat_w dbar sqrt(p_w/rho)/I(muhat_w)`,
//! `t_nu = h^2/nu_g`; `t_f = h/f_sl`; `t_D = h^2/D`;
//! `Sc = muhat_w/(A I(muhat_w)^2)`; `Pe_sr = h f_sl/nu_g`.
//! All use the paper's sheared-layer depth h (2.4), not the domain depth.
//! `Sc` is docs/model.md §5's `muhat_w/(A I^2)`; it equals `nu_g/D` only when the
//! shear rate in D is the rheological `I sqrt(p_w/rho)/dbar`, not `u_w/h`.

use serde::Serialize;

use crate::physics::params::Params;

/// The time scales and numbers. In JSON a quantity that is not finite is
/// absent (`t_f` where nothing segregates, `size_ratio = 1`).
#[derive(Clone, Debug, Serialize)]
pub struct Scales {
    #[serde(skip_serializing_if = "undefined")]
    pub h: f64,
    #[serde(skip_serializing_if = "undefined")]
    pub depth: f64,
    #[serde(skip_serializing_if = "undefined")]
    pub a_reg: f64,
    #[serde(skip_serializing_if = "undefined")]
    pub muhat_w: f64,
    #[serde(skip_serializing_if = "undefined")]
    pub inertial_number: f64,
    #[serde(skip_serializing_if = "undefined")]
    pub nu_g: f64,
    #[serde(skip_serializing_if = "undefined")]
    pub f_sl: f64,
    #[serde(skip_serializing_if = "undefined")]
    pub diffusivity: f64,
    #[serde(skip_serializing_if = "undefined")]
    pub t_gamma: f64,
    #[serde(skip_serializing_if = "undefined")]
    pub t_nu: f64,
    #[serde(skip_serializing_if = "undefined")]
    pub t_f: f64,
    #[serde(rename = "t_D")]
    #[serde(skip_serializing_if = "undefined")]
    pub t_d: f64,
    #[serde(rename = "Sc")]
    #[serde(skip_serializing_if = "undefined")]
    pub sc: f64,
    #[serde(rename = "Pe_sr")]
    #[serde(skip_serializing_if = "undefined")]
    pub pe_sr: f64,
}

fn undefined(v: &f64) -> bool {
    !v.is_finite()
}

impl Scales {
    /// The JSON names of the fields, in order (the columns of `scales-map.csv`).
    pub const COLUMNS: [&'static str; 14] =
        ["h", "depth", "a_reg", "muhat_w", "inertial_number", "nu_g", "f_sl", "diffusivity", "t_gamma", "t_nu", "t_f", "t_D", "Sc", "Pe_sr"];

    pub fn new(p: &Params, phibar: f64) -> Self {
        let h = p.h;
        let gd = p.u_w / h;
        let d = p.dbar(phibar).0;
        let muhat_w = p.mu_w * (1.0 - 2.7 * (1.0 - phibar) * p.chi_mu) / (1.0 - p.chi_mu * phibar);
        let i = p.rheology.inverse(muhat_w);
        let nu_g = muhat_w * d * (p.p_w / p.rho).sqrt() / i;
        let f_sl = p.f_sl(gd, phibar, p.p_w);
        let diffusivity = p.diffusivity(gd, phibar);
        Scales {
            h,
            depth: p.depth,
            a_reg: p.rheology.a_reg,
            muhat_w,
            inertial_number: i,
            nu_g,
            f_sl,
            diffusivity,
            t_gamma: h / p.u_w,
            t_nu: h * h / nu_g,
            t_f: h / f_sl,
            t_d: h * h / diffusivity,
            sc: muhat_w / (p.a * i * i),
            pe_sr: h * f_sl / nu_g,
        }
    }

    /// The first quantity that cannot be computed (NaN: e.g. a wall
    /// friction the law cannot reach), if any. An infinite time scale is a
    /// result (no segregation at `R_d = 1`: `t_f` is infinite).
    pub fn non_finite(&self) -> Option<(&'static str, f64)> {
        [
            ("h", self.h),
            ("muhat_w", self.muhat_w),
            ("inertial_number", self.inertial_number),
            ("nu_g", self.nu_g),
            ("f_sl", self.f_sl),
            ("diffusivity", self.diffusivity),
            ("t_nu", self.t_nu),
            ("t_f", self.t_f),
            ("t_D", self.t_d),
            ("Sc", self.sc),
            ("Pe_sr", self.pe_sr),
        ]
        .into_iter()
        .find(|(_, v)| v.is_nan())
    }

    /// A two-column table for the terminal.
    pub fn table(&self) -> String {
        let rows: [(&str, f64, &str); 14] = [
            ("h", self.h, "m  sheared-layer depth (2.4)"),
            ("H", self.depth, "m  domain depth"),
            ("A_reg", self.a_reg, "   regularisation constant"),
            ("muhat_w", self.muhat_w, "   effective wall friction (paper 3.4)"),
            ("I", self.inertial_number, "   I(muhat_w)"),
            ("nu_g", self.nu_g, "m^2/s granular viscosity"),
            ("f_sl", self.f_sl, "m/s segregation velocity"),
            ("D", self.diffusivity, "m^2/s diffusivity"),
            ("t_gamma", self.t_gamma, "s  shear time h/u_w"),
            ("t_nu", self.t_nu, "s  momentum diffusion time"),
            ("t_f", self.t_f, "s  segregation time"),
            ("t_D", self.t_d, "s  diffusion time"),
            ("Sc", self.sc, "   Schmidt number"),
            ("Pe_sr", self.pe_sr, "   segregation Peclet number"),
        ];
        rows.iter().map(|(k, v, u)| format!("{k:<8} {v:>12.5e} {u}\n")).collect()
    }
}
