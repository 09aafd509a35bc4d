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

use crate::error::{InputError, SOLVER_FIELDS};
use crate::fv::Model;
use crate::initial::{read_profile, InitialKind, InitialProfile};
use crate::params::{Domain, Material, Mixture, Params, Physical, Pressure, Segregation, Wall, WallCondition};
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
    let options = deserialize_reporting_unknown(t, "solver").map_err(|mut e: InputError| {
        if e.reason.starts_with("unknown field") {
            e.reason.push_str(", `atol_u`, `atol_phi`");
        }
        e
    })?;
    Ok(Solver { options, atol_u, atol_phi })
}

/// The admissible range of a numeric key.
#[derive(Clone, Copy, Debug)]
pub enum Range {
    /// `0 < v`, finite.
    Positive,
    /// `0 <= v`, finite.
    NonNegative,
    /// `0 <= v <= 1`.
    Unit,
    /// `0 < v <= 1`.
    UnitOpenBelow,
    /// `-1 < v < 1`.
    UnitOpen,
    /// `1 <= v`, finite.
    AtLeastOne,
    /// An integer `lo <= v <= hi`.
    Integer(i64, i64),
}

impl Range {
    fn check(self, key: &str, v: f64) -> Result<(), InputError> {
        let (ok, what) = match self {
            Range::Positive => (v > 0.0 && v.is_finite(), "must be a positive number".to_string()),
            Range::NonNegative => (v >= 0.0 && v.is_finite(), "must be >= 0 and finite".to_string()),
            Range::Unit => ((0.0..=1.0).contains(&v), "must lie in [0, 1]".to_string()),
            Range::UnitOpenBelow => (v > 0.0 && v <= 1.0, "must satisfy 0 < Phi <= 1".to_string()),
            Range::UnitOpen => (v > -1.0 && v < 1.0, "must lie in (-1, 1)".to_string()),
            Range::AtLeastOne => (v >= 1.0 && v.is_finite(), "must be >= 1 (d_large / d_small)".to_string()),
            Range::Integer(lo, hi) => {
                let what = if v < lo as f64 { format!("must be at least {lo}") } else { format!("must be at most {hi}") };
                (v >= lo as f64 && v <= hi as f64, what)
            }
        };
        if ok {
            Ok(())
        } else {
            Err(InputError::new(key, format!("{what}, got {v}")))
        }
    }
}

/// Every numeric key of a case outside `[solver]` with its range (the
/// solver's are checked by `SolverOptions::validate`, `solver.atol_u` and
/// `solver.atol_phi` here). docs/cases.md lists the same table.
pub const NUMERIC_RANGES: &[(&str, Range)] = &[
    ("material.grain_density", Range::Positive),
    ("material.solid_fraction", Range::UnitOpenBelow),
    ("material.gravity", Range::Positive),
    ("rheology.mu1", Range::Positive),
    ("rheology.mu2", Range::Positive),
    ("rheology.i0", Range::Positive),
    ("rheology.mu_inf", Range::NonNegative),
    ("rheology.alpha", Range::Positive),
    ("rheology.i1", Range::Positive),
    ("rheology.a_reg", Range::Positive),
    ("rheology.i_min", Range::Positive),
    ("rheology.blend", Range::NonNegative),
    ("mixture.d_large", Range::Positive),
    ("mixture.size_ratio", Range::AtLeastOne),
    ("mixture.chi_mu", Range::UnitOpen),
    ("segregation.diffusion", Range::Positive),
    ("segregation.b", Range::NonNegative),
    ("segregation.e", Range::NonNegative),
    ("wall.pressure", Range::Positive),
    ("wall.velocity", Range::Positive),
    ("wall.friction", Range::Positive),
    ("domain.depth", Range::Positive),
    ("initial.phi", Range::Unit),
    ("grid.cells", Range::Integer(4, MAX_CELLS)),
    ("solver.atol_u", Range::Positive),
    ("solver.atol_phi", Range::Positive),
    ("output.per_decade", Range::Integer(0, 1000)),
];

/// The largest grid (`grid.cells`).
pub const MAX_CELLS: i64 = 1_000_000;

/// The most `profiles.csv` a run may write, in bytes.
pub const MAX_PROFILE_BYTES: u64 = 1_000_000_000;

/// About how large `profiles.csv` grows: a row of ten numbers (about 17
/// characters each) per cell, at the initial state and each output time.
fn estimated_profile_bytes(cells: u64, times: u64) -> u64 {
    cells.saturating_mul(times + 1).saturating_mul(170)
}

/// The value of a dotted key in a case's TOML tree (`None` when unset or unknown).
pub fn value_at<'a>(tree: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(tree, |v, part| v.as_table()?.get(part))
}

/// A case's name is a directory name under `out/`: a plain file name.
fn check_name(name: &str) -> Result<(), InputError> {
    let plain = !name.is_empty()
        && name != "."
        && name != ".."
        && name.len() <= 100
        && name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if plain {
        Ok(())
    } else {
        Err(InputError::new("name", format!("must be a plain file name (letters, digits, `-`, `_`, `.`; not `.` or `..`), got `{name}`")))
    }
}

/// Deserialises a case, reporting every unknown key at once (serde stops
/// at the first: each is removed and the table read again).
/// `prefix` is the table's own key (empty at the top).
fn deserialize_reporting_unknown<T: for<'de> Deserialize<'de>>(mut table: toml::Table, prefix: &str) -> Result<T, InputError> {
    let mut first: Option<InputError> = None;
    let mut keys: Vec<String> = Vec::new();
    loop {
        let e = match deserialize_at::<T>(toml::Value::Table(table.clone()), prefix) {
            Ok(case) => match first {
                None => return Ok(case),
                Some(f) if keys.len() == 1 => return Err(f),
                Some(f) => {
                    let listed = keys.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
                    return Err(InputError::new(keys.join(", "), format!("unknown fields {listed}; the first: {}", f.reason)));
                }
            },
            Err(e) => e,
        };
        if !e.reason.starts_with("unknown field") || keys.len() >= 100 {
            return Err(first.unwrap_or(e));
        }
        let own = if prefix.is_empty() { e.key.as_str() } else { e.key.strip_prefix(prefix).and_then(|k| k.strip_prefix('.')).unwrap_or("") };
        let parts: Vec<&str> = own.split('.').collect();
        let (last, sections) = parts.split_last().expect("a key");
        let section = sections.iter().try_fold(&mut table, |t, p| t.get_mut(*p).and_then(toml::Value::as_table_mut));
        if section.and_then(|t| t.remove(*last)).is_none() {
            return Err(first.unwrap_or(e));
        }
        keys.push(e.key.clone());
        first.get_or_insert(e);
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

    /// Builds a case from a TOML table (an empty one gives the defaults),
    /// with the overrides applied, and validates it.
    pub fn from_table(mut table: toml::Table, sets: &[(String, toml::Value)], base: &Path) -> Result<Case, InputError> {
        for (k, v) in sets {
            set_path(&mut table, k, v.clone())?;
        }
        let solver = read_solver(&mut table);
        let case = deserialize_reporting_unknown::<Case>(table, "");
        let (solver, mut case) = match (solver, case) {
            (Ok(s), Ok(c)) => (s, c),
            // Unknown keys in and outside [solver]: all of them, at once.
            (Err(a), Err(b)) if a.reason.starts_with("unknown field") && b.reason.starts_with("unknown field") => {
                return Err(InputError::new(format!("{}, {}", b.key, a.key), format!("{}; {}", b.reason, a.reason)))
            }
            (Err(e), _) | (_, Err(e)) => return Err(e),
        };
        check_name(&case.name)?;
        case.solver = solver;
        // A relative profile path is the working directory's, else the case file's directory's.
        if let (InitialKind::File, Some(f)) = (case.initial.kind, &case.initial.file) {
            if f.is_relative() && !f.exists() {
                let beside = base.join(f);
                if !beside.exists() {
                    let tried = if base.as_os_str().is_empty() || base == Path::new(".") {
                        format!("{} does not exist", f.display())
                    } else {
                        format!("neither {} (from the working directory) nor {} (beside the case file) exists", f.display(), beside.display())
                    };
                    return Err(InputError::new("initial.file", tried));
                }
                case.initial.file = Some(beside);
            }
        }
        case.validate()?;
        case.output.times = case.output.expanded();
        Ok(case)
    }

    /// The checks that types cannot express; each names the key. The
    /// numeric keys' ranges are the table [`NUMERIC_RANGES`]; the rules
    /// between keys follow it.
    pub fn validate(&self) -> Result<(), InputError> {
        let tree = toml::Value::try_from(self).map_err(|e| InputError::new("CASE", format!("cannot re-read the case: {e}")))?;
        for (key, range) in NUMERIC_RANGES {
            let number = match value_at(&tree, key) {
                Some(toml::Value::Float(v)) => *v,
                Some(toml::Value::Integer(v)) => *v as f64,
                _ => continue,
            };
            range.check(key, number)?;
        }
        let r = &self.rheology;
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
        if self.wall.friction <= r.mu1 {
            return Err(InputError::new(
                "wall.friction",
                format!("must exceed rheology.mu1 = {} (otherwise no layer is sheared), got {}", r.mu1, self.wall.friction),
            ));
        }
        // Without mu_inf the law saturates at mu2 as I grows: a plate that
        // applies a friction of mu2 or more accelerates without bound.
        let saturates = r.law == Law::Jop || r.mu_inf == 0.0;
        if saturates && self.wall.condition == WallCondition::Stress && self.wall.friction >= r.mu2 {
            return Err(InputError::new(
                "wall.friction",
                format!(
                    "with wall.condition = \"stress\", must be below rheology.mu2 = {} (the most that {} can carry; the layer would accelerate without bound), got {}",
                    r.mu2,
                    if r.law == Law::Jop { "Jop's law" } else { "the law with mu_inf = 0" },
                    self.wall.friction
                ),
            ));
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
        self.solver
            .options
            .validate_in(&SOLVER_FIELDS, (self.resolved_model() == Model::QuasiStatic).then_some(crate::scene::QUASI_STATIC))
            .map_err(InputError::from_solver_option)?;
        let t = &self.output.times;
        if t.is_empty() {
            return Err(InputError::new("output.times", "needs at least one time"));
        }
        if let Some(v) = t.iter().find(|v| !(**v > 0.0 && v.is_finite())) {
            return Err(InputError::new("output.times", format!("must be positive and finite, got {v}")));
        }
        if let Some(w) = t.windows(2).find(|w| w[1] <= w[0]) {
            return Err(InputError::new("output.times", format!("must increase strictly, but {} is followed by {}", w[0], w[1])));
        }
        let times = self.output.expanded().len();
        let bytes = estimated_profile_bytes(self.grid.cells.max(0) as u64, times as u64);
        if bytes > MAX_PROFILE_BYTES {
            return Err(InputError::new(
                "grid.cells",
                format!(
                    "{} cells at {} output times would write about {:.1} GB of profiles.csv (at most {:.0} GB): use fewer cells or output times",
                    self.grid.cells,
                    times,
                    bytes as f64 / 1e9,
                    MAX_PROFILE_BYTES as f64 / 1e9
                ),
            ));
        }
        Ok(())
    }

    /// The value of a dotted key (`None` when unset or unknown).
    pub fn value(&self, key: &str) -> Option<toml::Value> {
        value_at(&toml::Value::try_from(self).ok()?, key).cloned()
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
