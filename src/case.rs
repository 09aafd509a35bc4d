//! The case file, the program's one entry point for input: its schema (the
//! sections of docs/model.md §1 with the paper's defaults, the model, the
//! initial state, the grid, the solver and the output times), the `--set`
//! overrides (applied to the same TOML tree before it is read, so a key
//! means the same in a file and on the command line), the checks that types
//! cannot express (each names its key), and the resolution of a validated
//! case into a typed [`Scene`]. Nothing below this module reads a case.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sundials_wrap::SolverOptions;

use crate::error::InputError;
use crate::fv::Model;
use crate::initial::{read_profile, InitialKind, InitialProfile};
use crate::params::{Domain, Material, Mixture, Params, Physical, Pressure, Segregation, Wall};
use crate::rheology::{Law, RheologyConstants};
use crate::scene::Scene;

/// The `model` key: one of the models of docs/model.md §3, or `auto`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// `coupled` unless the concentration provably never changes (uniform
    /// `phi` of 0 or 1, or `size_ratio = 1` with uniform `phi`): `momentum`.
    Auto,
    Coupled,
    Momentum,
    Segregation,
    QuasiStatic,
}

impl From<Model> for ModelKind {
    fn from(m: Model) -> Self {
        match m {
            Model::Coupled => ModelKind::Coupled,
            Model::Momentum => ModelKind::Momentum,
            Model::Segregation => ModelKind::Segregation,
            Model::QuasiStatic => ModelKind::QuasiStatic,
        }
    }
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
fn d_phi0() -> f64 {
    0.5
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

/// The `[solver]` section: sundials-wrap's [`SolverOptions`] and the two
/// absolute tolerances per field, which only this program knows.
/// (De)serialised by [`Case::from_table`] and `Serialize`, so that every
/// error still names its full key.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Solver {
    #[serde(flatten)]
    pub options: SolverOptions,
    /// Absolute tolerance of `u_hat` (default: `atol`, capped by the creep
    /// scale of `rheology.i_min`, see `solve::effective_atol`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub atol_u: Option<f64>,
    /// Absolute tolerance of `phi` (default: `atol`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub atol_phi: Option<f64>,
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
    pub rheology: RheologyConstants,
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
    /// Read by [`Case::from_table`] (see [`Solver`]).
    #[serde(skip_deserializing)]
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
        Case::from_table(toml::Table::new(), &[], Path::new(".")).expect("the defaults are valid")
    }
}

/// Deserialises `value` as `T`; an error names the full dotted key below
/// `prefix` (empty at the top).
fn deserialize_at<T: for<'de> Deserialize<'de>>(value: toml::Value, prefix: &str) -> Result<T, InputError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        // toml appends "in `section`" on a second line; the key says it.
        let msg = e.into_inner().to_string();
        let first = msg.lines().next().unwrap_or_default().to_string();
        let key = match (prefix, path.as_str()) {
            ("", ".") => "CASE".to_string(),
            ("", p) => p.to_string(),
            (pre, ".") => pre.to_string(),
            (pre, p) => format!("{pre}.{p}"),
        };
        InputError::new(key, first)
    })
}

/// Takes the `[solver]` section out of a case's table and reads it.
fn read_solver(table: &mut toml::Table) -> Result<Solver, InputError> {
    let mut t = match table.remove("solver") {
        None => toml::Table::new(),
        Some(toml::Value::Table(t)) => t,
        Some(v) => return Err(InputError::new("solver", format!("must be a section, got {v}"))),
    };
    let mut field = |k: &str| -> Result<Option<f64>, InputError> {
        t.remove(k).map(|v| deserialize_at::<f64>(v, &format!("solver.{k}"))).transpose()
    };
    let (atol_u, atol_phi) = (field("atol_u")?, field("atol_phi")?);
    let options = deserialize_at(toml::Value::Table(t), "solver").map_err(|mut e: InputError| {
        if e.reason.starts_with("unknown field") {
            e.reason.push_str(", `atol_u`, `atol_phi`");
        }
        e
    })?;
    Ok(Solver { options, atol_u, atol_phi })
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

    /// Builds a case from a TOML table (an empty one gives the defaults),
    /// with the overrides applied, and validates it.
    pub fn from_table(mut table: toml::Table, sets: &[(String, toml::Value)], base: &Path) -> Result<Case, InputError> {
        for (k, v) in sets {
            set_path(&mut table, k, v.clone())?;
        }
        let solver = read_solver(&mut table)?;
        let mut case: Case = deserialize_at(toml::Value::Table(table), "")?;
        case.solver = solver;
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
        for (k, v) in [("solver.atol_u", self.solver.atol_u), ("solver.atol_phi", self.solver.atol_phi)] {
            if let Some(v) = v {
                if !(v > 0.0) {
                    return Err(InputError::new(k, format!("must be > 0, got {v}")));
                }
            }
        }
        self.solver
            .options
            .validate(self.resolved_model() == Model::QuasiStatic)
            .map_err(|e| InputError::from_solver_option(&e))?;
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
    pub fn resolved_model(&self) -> Model {
        match self.model {
            ModelKind::Auto => {
                let uniform = self.initial.kind == InitialKind::Mixed;
                let phi = self.initial.phi;
                if uniform && (phi == 0.0 || phi == 1.0 || self.mixture.size_ratio == 1.0) {
                    Model::Momentum
                } else {
                    Model::Coupled
                }
            }
            ModelKind::Coupled => Model::Coupled,
            ModelKind::Momentum => Model::Momentum,
            ModelKind::Segregation => Model::Segregation,
            ModelKind::QuasiStatic => Model::QuasiStatic,
        }
    }

    /// The resolved physical parameters.
    pub fn params(&self) -> Params {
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

    /// The initial concentration (a file's profile is read here).
    pub fn initial_profile(&self) -> Result<InitialProfile, InputError> {
        Ok(match self.initial.kind {
            InitialKind::File => {
                let path = self.initial.file.as_ref().ok_or_else(|| InputError::new("initial.file", "missing"))?;
                let (z_hat, phi) = read_profile(path)?;
                InitialProfile::Table { z_hat, phi }
            }
            kind => InitialProfile::Step { kind, phi: self.initial.phi },
        })
    }

    /// This validated case as the typed values the program runs on.
    pub fn scene(&self) -> Result<Scene, InputError> {
        Ok(Scene {
            name: self.name.clone(),
            params: self.params(),
            model: self.resolved_model(),
            initial: self.initial_profile()?,
            cells: self.grid.cells as usize,
            solver: self.solver.options.clone(),
            atol_u: self.solver.atol_u,
            atol_phi: self.solver.atol_phi,
            times: self.output.times.clone(),
        })
    }
}
