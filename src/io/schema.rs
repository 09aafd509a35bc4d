//! The case's schema: its sections as typed values, with the paper's
//! defaults (docs/model.md §1), the model (§3), the initial state, the
//! grid, the solver and the output times; the numbers of a key as read
//! (`Number`) and their ranges (`Range`). Reading a case (`case`) and
//! checking it (`keys`) work on these types.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use sundials_wrap::SolverOptions;

use crate::integration::InputError;
use crate::physics::{Domain, Material, Mixture, Model, Params, Physical, Pressure, Segregation, Wall};
use crate::physics::{InitialKind, RheologyConstants};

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
    pub(crate) fn expanded(&self) -> Vec<f64> {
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
pub(crate) fn empty<T: for<'de> Deserialize<'de>>() -> T {
    T::deserialize(toml::Value::Table(Default::default())).expect("every field has a default")
}

/// The admissible range of a numeric key: the model's and double
/// precision's (docs/cases.md says why each bound is where it is).
#[derive(Clone, Copy, Debug)]
pub enum Range {
    /// `lo < v <= hi`.
    Above(f64, f64),
    /// `lo <= v <= hi`.
    Within(f64, f64),
    /// `-1 < v < 1`.
    UnitOpen,
    /// An integer `lo <= v <= hi`.
    Integer(i64, i64),
}

/// A number as an error message shows it: whole numbers in full, others
/// in their shortest form, with an exponent when very large or small.
pub fn show(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A key's number as read: a whole number stays whole in messages.
#[derive(Clone, Copy, Debug)]
pub enum Number {
    Int(i64),
    Float(f64),
}

impl Number {
    /// The number as a float.
    pub fn value(self) -> f64 {
        match self {
            Number::Int(i) => i as f64,
            Number::Float(v) => v,
        }
    }
    /// The number as a whole number (a float rounded).
    pub fn whole(self) -> i64 {
        match self {
            Number::Int(i) => i,
            Number::Float(v) => v.round() as i64,
        }
    }
    fn shown(self) -> String {
        match self {
            Number::Int(i) => i.to_string(),
            Number::Float(v) => show(v),
        }
    }
}

impl Range {
    pub(crate) fn check(self, key: &str, n: Number) -> Result<(), InputError> {
        let v = n.value();
        let (ok, what) = match self {
            Range::Above(lo, hi) => (v > lo && v <= hi, format!("must satisfy {} < {key} <= {}", show(lo), show(hi))),
            Range::Within(lo, hi) => (v >= lo && v <= hi, format!("must lie in [{}, {}]", show(lo), show(hi))),
            Range::UnitOpen => (v > -1.0 && v < 1.0, "must lie in (-1, 1)".to_string()),
            Range::Integer(lo, hi) => {
                let ok = match n {
                    Number::Int(i) => i >= lo && i <= hi,
                    Number::Float(_) => v >= lo as f64 && v <= hi as f64,
                };
                let what = if v < lo as f64 { format!("must be at least {lo}") } else { format!("must be at most {hi}") };
                (ok, what)
            }
        };
        if ok {
            Ok(())
        } else {
            Err(InputError::new(key, format!("{what}, got {}", n.shown())))
        }
    }
}

/// The first line of `s`, at most `max` characters (then `…`): what an
/// error message quotes of an input.
pub fn clip(s: &str, max: usize) -> String {
    let line = s.lines().next().unwrap_or_default();
    if line.chars().count() <= max && !s.trim_end().contains('\n') {
        line.to_string()
    } else {
        format!("{}…", line.chars().take(max).collect::<String>())
    }
}

impl Case {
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

}
