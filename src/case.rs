//! The case file: every parameter of docs/model.md §1 (defaults from the paper's
//! tables 1–2), the model, the grid, the solver and the output times. A case
//! is TOML; `--set key=value` overrides apply to the same tree before it is
//! read, so a key means the same in a file and on the command line.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::InputError;

/// Which equations a run solves (docs/model.md §3; "no more than a scene needs").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// `coupled` unless the concentration provably never changes (uniform
    /// `phi` of 0 or 1, or `size_ratio = 1` with uniform `phi`): `momentum`.
    Auto,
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

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Law {
    /// Barker & Gray's partially regularised mu(I) (paper 2.2).
    Regularised,
    /// Jop et al.'s mu(I), with the yield stress mu1 p.
    Jop,
}

/// How the law is continued below `rheology.i_min` (docs/model.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Joint {
    /// `mu(I) = (I/s) mu_law(s)`, `s = sqrt(I^2 + I_min^2)`: the chord's slope
    /// at rest, the law above I_min, smooth in between (the default).
    Smooth,
    /// the chord of docs/model.md §2 `mu(I_min) I / I_min` below I_min, the law above
    /// (a kink at I_min).
    Chord,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallCondition {
    /// The plate moves at `u_w`: `u(0) = u_w`.
    Velocity,
    /// The plate applies the shear stress `mu_w p_w`.
    Stress,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PressureProfile {
    Constant,
    Lithostatic,
}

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

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// CVODE, backward differentiation formulas (orders 1-5).
    Bdf,
    /// CVODE, Adams-Moulton (orders 1-12).
    Adams,
    /// IDA on the residual `y' - f(y) = 0` (or the quasi-static DAE).
    Ida,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinearSolverKind {
    Band,
    Dense,
    Klu,
    Gmres,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JacobianKind {
    Analytic,
    Dq,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NonlinearKind {
    Newton,
    FixedPoint,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PreconditionerKind {
    Band,
    None,
}

macro_rules! defaults {
    ($($f:ident: $v:expr),* $(,)?) => {
        $(fn $f() -> f64 { $v })*
    };
}
defaults! {
    d_rho: 2500.0, d_phi_solid: 0.6, d_g: 9.81,
    d_mu1: 0.342, d_mu2: 0.557, d_i0: 0.069, d_mu_inf: 0.05, d_alpha: 1.9, d_i1: 0.005, d_i_min: 1e-8,
    d_dl: 143e-6, d_rd: 2.0, d_chi: 0.0,
    d_a: 0.108, d_b: 0.3744, d_e: 2.0957,
    d_pw: 100.0, d_uw: 0.2, d_muw: 0.5, d_phi0: 0.5,
    d_rtol: 1e-8, d_atol: 1e-10,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    #[serde(default = "d_rho")]
    pub grain_density: f64,
    #[serde(default = "d_phi_solid")]
    pub solid_fraction: f64,
    #[serde(default = "d_g")]
    pub gravity: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rheology {
    #[serde(default = "d_law")]
    pub law: Law,
    #[serde(default = "d_mu1")]
    pub mu1: f64,
    #[serde(default = "d_mu2")]
    pub mu2: f64,
    #[serde(default = "d_i0")]
    pub i0: f64,
    #[serde(default = "d_mu_inf")]
    pub mu_inf: f64,
    #[serde(default = "d_alpha")]
    pub alpha: f64,
    #[serde(default = "d_i1")]
    pub i1: f64,
    /// Overrides the computed continuity constant (the paper prints 1.5647e4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a_reg: Option<f64>,
    /// Below this inertial number the law is continued linearly to 0 (docs/model.md §2).
    #[serde(default = "d_i_min")]
    pub i_min: f64,
    /// How: `smooth` (default) or `chord`.
    #[serde(default = "d_joint")]
    pub joint: Joint,
}
fn d_law() -> Law {
    Law::Regularised
}
fn d_joint() -> Joint {
    Joint::Smooth
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mixture {
    #[serde(default = "d_dl")]
    pub d_large: f64,
    #[serde(default = "d_rd")]
    pub size_ratio: f64,
    #[serde(default = "d_chi")]
    pub chi_mu: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segregation {
    #[serde(default = "d_a")]
    pub diffusion: f64,
    #[serde(default = "d_b")]
    pub b: f64,
    #[serde(default = "d_e")]
    pub e: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    #[serde(default = "d_wall")]
    pub condition: WallCondition,
    #[serde(default = "d_pw")]
    pub pressure: f64,
    #[serde(default = "d_uw")]
    pub velocity: f64,
    #[serde(default = "d_muw")]
    pub friction: f64,
}
fn d_wall() -> WallCondition {
    WallCondition::Velocity
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pressure {
    #[serde(default = "d_profile")]
    pub profile: PressureProfile,
}
fn d_profile() -> PressureProfile {
    PressureProfile::Constant
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Depth H in metres; default the paper's sheared-layer depth h (2.4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    #[serde(default = "d_kind")]
    pub kind: InitialKind,
    /// `phibar` for graded/inverse, `phi0` for mixed.
    #[serde(default = "d_phi0")]
    pub phi: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
}
fn d_kind() -> InitialKind {
    InitialKind::Graded
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    #[serde(default = "d_cells")]
    pub cells: i64,
}
fn d_cells() -> i64 {
    200
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    #[serde(default = "d_integrator")]
    pub integrator: Integrator,
    #[serde(default = "d_ls")]
    pub linear_solver: LinearSolverKind,
    #[serde(default = "d_jac")]
    pub jacobian: JacobianKind,
    #[serde(default = "d_nonlinear")]
    pub nonlinear: NonlinearKind,
    #[serde(default = "d_prec")]
    pub preconditioner: PreconditionerKind,
    #[serde(default = "d_rtol")]
    pub rtol: f64,
    #[serde(default = "d_atol")]
    pub atol: f64,
    /// Absolute tolerance of `u_hat` (default: `atol`, capped by the creep
    /// scale of `rheology.i_min`, see `solve::velocity_atol`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atol_u: Option<f64>,
    /// Absolute tolerance of `phi` (default: `atol`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atol_phi: Option<f64>,
    #[serde(default = "d_max_steps")]
    pub max_steps: i64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_order: Option<i64>,
    /// First step (in t_hat); default CVODE's own estimate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_step: Option<f64>,
    /// CVODE: at most this many steps between linear-solver setups
    /// (CVodeSetLSetupFrequency). Default 5, not SUNDIALS' 20: README,
    /// "Performance", "Fresh Jacobians".
    #[serde(default = "d_lsetup_frequency")]
    pub lsetup_frequency: i64,
    /// CVODE: at most this many steps between Jacobian evaluations
    /// (CVodeSetJacEvalFrequency). Default 1 (a fresh Jacobian at every
    /// setup), not SUNDIALS' 51: cells crossing the branch joint `I_1` of
    /// mu(I) change the Jacobian within a step.
    #[serde(default = "d_jac_eval_frequency")]
    pub jac_eval_frequency: i64,
    /// CVODE: a linear-solver setup when gamma (the step times the
    /// method's leading coefficient) has changed by more than this fraction
    /// since the last one (CVodeSetDeltaGammaMaxLSetup). Default 1.0, not
    /// SUNDIALS' 0.3: with a fresh Jacobian at every setup, fewer setups
    /// for step-size changes reached error 1e-6 in fewer steps and less
    /// time (README, "Performance", item 7).
    #[serde(default = "d_delta_gamma_max")]
    pub delta_gamma_max: f64,
    /// Safety factor of the nonlinear convergence test
    /// (CVodeSetNonlinConvCoef / IDASetNonlinConvCoef; SUNDIALS' defaults
    /// 0.1 and 0.33).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nonlin_conv_coef: Option<f64>,
    /// GMRES: the linear solve's tolerance as a fraction of the nonlinear
    /// one (CVodeSetEpsLin / IDASetEpsLin; SUNDIALS' default 0.05).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps_lin: Option<f64>,
}
fn d_lsetup_frequency() -> i64 {
    5
}
fn d_jac_eval_frequency() -> i64 {
    1
}
fn d_delta_gamma_max() -> f64 {
    1.0
}
fn d_integrator() -> Integrator {
    Integrator::Bdf
}
fn d_ls() -> LinearSolverKind {
    LinearSolverKind::Band
}
fn d_jac() -> JacobianKind {
    JacobianKind::Analytic
}
fn d_nonlinear() -> NonlinearKind {
    NonlinearKind::Newton
}
fn d_prec() -> PreconditionerKind {
    PreconditionerKind::Band
}
fn d_max_steps() -> i64 {
    500_000
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Output times in `t_hat = u_w t / H`.
    #[serde(default = "d_times")]
    pub times: Vec<f64>,
    /// Adds this many log-spaced times per decade between the first and the
    /// last of `times` (for smooth space–time charts); 0 adds none.
    #[serde(default)]
    pub per_decade: u32,
}

impl Output {
    /// `times` with `per_decade` log-spaced times per decade added between
    /// the first and the last (idempotent: applying it twice changes nothing).
    fn expanded(&self) -> Vec<f64> {
        let (Some(&first), Some(&last)) = (self.times.first(), self.times.last()) else { return self.times.clone() };
        if self.per_decade == 0 || first <= 0.0 || last <= first {
            return self.times.clone();
        }
        let mut all = self.times.clone();
        let (a, b) = (first.log10(), last.log10());
        let steps = ((b - a) * self.per_decade as f64).ceil() as usize;
        for k in 1..steps {
            let t = 10f64.powf(a + (b - a) * k as f64 / steps as f64);
            all.push(t);
        }
        all.sort_by(f64::total_cmp);
        all.dedup_by(|x, y| (*x - *y).abs() <= 1e-9 * y.abs());
        all
    }
}
fn d_times() -> Vec<f64> {
    vec![1.0, 10.0, 100.0, 1e3, 1e4, 1e5]
}

/// A whole case, as read (before the checks of [`Case::validate`]).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    #[serde(default = "d_name")]
    pub name: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    #[serde(default = "d_model")]
    pub model: ModelKind,
    #[serde(default = "empty")]
    pub material: Material,
    #[serde(default = "empty")]
    pub rheology: Rheology,
    #[serde(default = "empty")]
    pub mixture: Mixture,
    #[serde(default = "empty")]
    pub segregation: Segregation,
    #[serde(default = "empty")]
    pub wall: Wall,
    #[serde(default = "empty")]
    pub pressure: Pressure,
    #[serde(default)]
    pub domain: Domain,
    #[serde(default = "empty")]
    pub initial: Initial,
    #[serde(default = "empty")]
    pub grid: Grid,
    #[serde(default = "empty")]
    pub solver: Solver,
    #[serde(default = "empty")]
    pub output: Output,
}
fn d_name() -> String {
    "case".into()
}
fn d_model() -> ModelKind {
    ModelKind::Auto
}
/// The defaults of a section are those of an empty table.
fn empty<T: for<'de> Deserialize<'de>>() -> T {
    T::deserialize(toml::Value::Table(Default::default())).expect("every field has a default")
}

impl Default for Case {
    fn default() -> Self {
        empty()
    }
}

include!(concat!(env!("OUT_DIR"), "/builtin_cases.rs"));

/// Names of the built-in cases (compiled in from `data/cases/`), sorted.
pub fn builtin_cases() -> Vec<String> {
    BUILTIN_CASES.iter().map(|(n, _)| n.to_string()).collect()
}

/// The TOML text of a built-in case.
pub fn builtin_case_text(name: &str) -> Option<&'static str> {
    BUILTIN_CASES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Parses `KEY=VALUE` (a dotted key and a TOML value; a bare word is a string).
pub fn parse_set(s: &str) -> Result<(String, toml::Value), InputError> {
    let (k, v) = s.split_once('=').ok_or_else(|| InputError::new(s, "expected KEY=VALUE"))?;
    let k = k.trim().to_string();
    if k.is_empty() || k.split('.').any(|p| p.is_empty()) {
        return Err(InputError::new(s, "the key must be dotted words, like wall.pressure"));
    }
    let v = v.trim();
    let value = match toml::from_str::<toml::Table>(&format!("v = {v}")) {
        Ok(mut t) => t.remove("v").expect("parsed"),
        Err(_) => toml::Value::String(v.to_string()),
    };
    Ok((k, value))
}

fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), InputError> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().expect("non-empty key");
    let mut t = table;
    for p in parts {
        let entry = t.entry(p.to_string()).or_insert_with(|| toml::Value::Table(Default::default()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| InputError::new(key, format!("`{p}` is a value, not a section")))?;
    }
    t.insert(last.to_string(), value);
    Ok(())
}

impl Case {
    /// Reads a case from a TOML file or a built-in name, applies the `--set`
    /// overrides, and validates it.
    pub fn load(spec: &str, sets: &[(String, toml::Value)]) -> Result<Case, InputError> {
        let (text, origin, name, base) = if Path::new(spec).exists() {
            let path = PathBuf::from(spec);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| InputError::new("CASE", format!("cannot read {}: {e}", path.display())))?;
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            (std::borrow::Cow::Owned(text), path.display().to_string(), stem, base)
        } else if let Some(text) = builtin_case_text(spec) {
            (std::borrow::Cow::Borrowed(text), format!("the built-in case {spec}"), spec.to_string(), PathBuf::from("."))
        } else {
            return Err(InputError::new(
                "CASE",
                format!("`{spec}` is neither a file nor a built-in case (see `granstokes cases`)"),
            ));
        };
        let mut table: toml::Table =
            toml::from_str(&text).map_err(|e| InputError::new("CASE", format!("{origin} is not valid TOML: {e}")))?;
        if !table.contains_key("name") {
            table.insert("name".into(), toml::Value::String(name));
        }
        Self::from_table(table, sets, &base)
    }

    /// This case with `--set`-style overrides applied, validated again.
    pub fn with_sets(&self, sets: &[(String, toml::Value)]) -> Result<Case, InputError> {
        let table = toml::Table::try_from(self).map_err(|e| InputError::new("CASE", format!("cannot re-read the case: {e}")))?;
        Self::from_table(table, sets, Path::new("."))
    }

    /// Builds a case from a TOML table (an empty one gives the defaults).
    pub fn from_table(mut table: toml::Table, sets: &[(String, toml::Value)], base: &Path) -> Result<Case, InputError> {
        for (k, v) in sets {
            set_path(&mut table, k, v.clone())?;
        }
        let mut case: Case = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
            let path = e.path().to_string();
            // toml appends "in `section`" on a second line; the path says it.
            let msg = e.into_inner().to_string();
            let first = msg.lines().next().unwrap_or_default().to_string();
            InputError::new(if path == "." { "CASE".into() } else { path }, first)
        })?;
        if let Some(f) = &case.initial.file {
            if f.is_relative() && !f.exists() {
                case.initial.file = Some(base.join(f));
            }
        }
        if case.output.per_decade > 1000 {
            return Err(InputError::new("output.per_decade", format!("at most 1000, got {}", case.output.per_decade)));
        }
        case.validate()?;
        case.output.times = case.output.expanded();
        Ok(case)
    }

    /// The checks that types cannot express; each names the key.
    pub fn validate(&self) -> Result<(), InputError> {
        let pos = |k: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(InputError::new(k, format!("must be a positive number, got {v}")))
            }
        };
        pos("material.grain_density", self.material.grain_density)?;
        pos("material.gravity", self.material.gravity)?;
        let phi_s = self.material.solid_fraction;
        if !(phi_s > 0.0 && phi_s <= 1.0) {
            return Err(InputError::new("material.solid_fraction", format!("must satisfy 0 < Phi <= 1, got {phi_s}")));
        }
        let r = &self.rheology;
        for (k, v) in [("rheology.mu1", r.mu1), ("rheology.mu2", r.mu2), ("rheology.i0", r.i0), ("rheology.alpha", r.alpha), ("rheology.i1", r.i1), ("rheology.i_min", r.i_min)] {
            pos(k, v)?;
        }
        if r.mu_inf < 0.0 {
            return Err(InputError::new("rheology.mu_inf", format!("must be >= 0, got {}", r.mu_inf)));
        }
        if r.mu2 <= r.mu1 {
            return Err(InputError::new("rheology.mu2", format!("must exceed rheology.mu1 = {}, got {}", r.mu1, r.mu2)));
        }
        if r.law == Law::Regularised && r.i_min >= r.i1 {
            return Err(InputError::new("rheology.i_min", format!("must be below rheology.i1 = {}, got {}", r.i1, r.i_min)));
        }
        if let Some(a) = r.a_reg {
            if !(a > r.i1) {
                return Err(InputError::new("rheology.a_reg", format!("must exceed rheology.i1 = {}, got {a}", r.i1)));
            }
        }
        pos("mixture.d_large", self.mixture.d_large)?;
        if !(self.mixture.size_ratio >= 1.0 && self.mixture.size_ratio.is_finite()) {
            return Err(InputError::new("mixture.size_ratio", format!("must be >= 1 (d_large / d_small), got {}", self.mixture.size_ratio)));
        }
        if !(self.mixture.chi_mu < 1.0 && self.mixture.chi_mu > -1.0) {
            return Err(InputError::new("mixture.chi_mu", format!("must lie in (-1, 1), got {}", self.mixture.chi_mu)));
        }
        pos("segregation.diffusion", self.segregation.diffusion)?;
        if self.segregation.b < 0.0 {
            return Err(InputError::new("segregation.b", "must be >= 0"));
        }
        if self.segregation.e < 0.0 {
            return Err(InputError::new("segregation.e", "must be >= 0"));
        }
        pos("wall.pressure", self.wall.pressure)?;
        pos("wall.velocity", self.wall.velocity)?;
        pos("wall.friction", self.wall.friction)?;
        if self.wall.friction <= r.mu1 {
            return Err(InputError::new(
                "wall.friction",
                format!("must exceed rheology.mu1 = {} (otherwise no layer is sheared), got {}", r.mu1, self.wall.friction),
            ));
        }
        if let Some(d) = self.domain.depth {
            pos("domain.depth", d)?;
        }
        let phi = self.initial.phi;
        if !(0.0..=1.0).contains(&phi) {
            return Err(InputError::new("initial.phi", format!("must lie in [0, 1], got {phi}")));
        }
        if self.initial.kind == InitialKind::File {
            match &self.initial.file {
                None => return Err(InputError::new("initial.file", "initial.kind = \"file\" needs initial.file")),
                Some(f) if !f.exists() => {
                    return Err(InputError::new("initial.file", format!("{} does not exist", f.display())))
                }
                _ => {}
            }
        }
        if self.grid.cells < 4 {
            return Err(InputError::new("grid.cells", format!("must be at least 4, got {}", self.grid.cells)));
        }
        let s = &self.solver;
        if !(s.rtol > 0.0 && s.rtol < 1.0) {
            return Err(InputError::new("solver.rtol", format!("must satisfy 0 < rtol < 1, got {}", s.rtol)));
        }
        if !(s.atol > 0.0) {
            return Err(InputError::new("solver.atol", format!("must be > 0, got {}", s.atol)));
        }
        for (k, v) in [
            ("solver.atol_u", s.atol_u),
            ("solver.atol_phi", s.atol_phi),
            ("solver.nonlin_conv_coef", s.nonlin_conv_coef),
            ("solver.eps_lin", s.eps_lin),
            ("solver.init_step", s.init_step),
        ] {
            if let Some(v) = v {
                if !(v > 0.0) {
                    return Err(InputError::new(k, format!("must be > 0, got {v}")));
                }
            }
        }
        if s.max_steps < 1 {
            return Err(InputError::new("solver.max_steps", format!("must be >= 1, got {}", s.max_steps)));
        }
        if !(s.delta_gamma_max > 0.0 && s.delta_gamma_max.is_finite()) {
            return Err(InputError::new(
                "solver.delta_gamma_max",
                format!("must be a finite fraction > 0, got {}", s.delta_gamma_max),
            ));
        }
        for (k, v) in [("solver.lsetup_frequency", s.lsetup_frequency), ("solver.jac_eval_frequency", s.jac_eval_frequency)] {
            if v < 1 {
                return Err(InputError::new(k, format!("must be >= 1 (steps), got {v}")));
            }
        }
        if let Some(q) = s.max_order {
            let top = if s.integrator == Integrator::Adams { 12 } else { 5 };
            if !(1..=top).contains(&q) {
                return Err(InputError::new("solver.max_order", format!("must be 1..={top} for {:?}, got {q}", s.integrator)));
            }
        }
        if self.model == ModelKind::QuasiStatic && s.integrator != Integrator::Ida {
            return Err(InputError::new(
                "solver.integrator",
                "model = \"quasi-static\" is a differential-algebraic system: it needs solver.integrator = \"ida\"",
            ));
        }
        if s.integrator == Integrator::Ida && s.nonlinear == NonlinearKind::FixedPoint {
            return Err(InputError::new(
                "solver.nonlinear",
                "solver.nonlinear = \"fixed-point\" is a CVODE option; solver.integrator = \"ida\" uses Newton",
            ));
        }
        if s.integrator == Integrator::Ida && s.linear_solver == LinearSolverKind::Gmres && s.preconditioner == PreconditionerKind::Band {
            return Err(InputError::new(
                "solver.preconditioner",
                "the band preconditioner is CVODE's; with solver.integrator = \"ida\" and solver.linear_solver = \"gmres\" use solver.preconditioner = \"none\"",
            ));
        }
        if s.jacobian == JacobianKind::Analytic && s.linear_solver == LinearSolverKind::Gmres && s.nonlinear == NonlinearKind::Newton {
            return Err(InputError::new(
                "solver.jacobian",
                "solver.linear_solver = \"gmres\" is matrix-free (difference-quotient Jacobian-vector products): set solver.jacobian = \"dq\"",
            ));
        }
        if s.jacobian == JacobianKind::Dq && matches!(s.linear_solver, LinearSolverKind::Klu) {
            return Err(InputError::new(
                "solver.jacobian",
                "solver.jacobian = \"dq\" cannot be used with solver.linear_solver = \"klu\" (SUNDIALS has no difference-quotient sparse Jacobian)",
            ));
        }
        let t = &self.output.times;
        if t.is_empty() {
            return Err(InputError::new("output.times", "needs at least one time"));
        }
        if t[0] <= 0.0 {
            return Err(InputError::new("output.times", format!("must be positive, got {}", t[0])));
        }
        if let Some(w) = t.windows(2).find(|w| w[1] <= w[0]) {
            return Err(InputError::new("output.times", format!("must increase strictly, but {} is followed by {}", w[0], w[1])));
        }
        Ok(())
    }

    /// The model this case solves, with `auto` resolved.
    pub fn resolved_model(&self) -> ModelKind {
        match self.model {
            ModelKind::Auto => {
                let uniform = self.initial.kind == InitialKind::Mixed;
                let phi = self.initial.phi;
                if uniform && (phi == 0.0 || phi == 1.0 || self.mixture.size_ratio == 1.0) {
                    ModelKind::Momentum
                } else {
                    ModelKind::Coupled
                }
            }
            m => m,
        }
    }
}
