//! `granstokes._native`: the Python package's native half. Cases go in as
//! a built-in name or a path (`spec`) or as the JSON of a case table, with
//! `--set`-style overrides as the JSON of `{dotted key: value}`; results come
//! back as dicts of plain values, the arrays as little-endian `f64` bytes
//! (`numpy.frombuffer`), and errors as an `"error"` entry that the Python
//! half (`granstokes/__init__.py`) raises as `InputError`, `SolverError` or
//! `KeyboardInterrupt`. Every solve runs with the GIL released.

use std::path::Path;

use granstokes::io::Case;
use granstokes::integration::{Failure, InputError, RunError};
use granstokes::integration::Scene;
use granstokes::integration::{Problem, Report, Watching};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use rayon::prelude::*;

mod sigint;

/// A case to resolve: a name or path, or a case table (JSON), with overrides (JSON object).
#[derive(Clone, Debug)]
struct Spec {
    spec: Option<String>,
    table: Option<String>,
    sets: String,
}

fn json_to_toml(v: serde_json::Value, key: &str) -> Result<toml::Value, InputError> {
    serde_json::from_value::<toml::Value>(v).map_err(|e| InputError::new(key, format!("cannot be a TOML value: {e}")))
}

impl Spec {
    fn case(&self) -> Result<Case, InputError> {
        let sets: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(&self.sets).map_err(|e| InputError::new("set", format!("expected {{dotted key: value}}: {e}")))?;
        let mut pairs = Vec::new();
        for (k, v) in sets {
            if v.is_null() {
                return Err(InputError::new(k, "None is not a value; leave the key out for its default"));
            }
            let t = json_to_toml(v, &k)?;
            pairs.push((k, t));
        }
        match (&self.spec, &self.table) {
            (Some(spec), _) => Case::load(spec, &pairs),
            (None, Some(table)) => {
                let v: serde_json::Value = serde_json::from_str(table).map_err(|e| InputError::new("case", format!("not a case table: {e}")))?;
                let mut t = match json_to_toml(v, "case")? {
                    toml::Value::Table(t) => t,
                    _ => return Err(InputError::new("case", "a case is a dict of sections")),
                };
                t.entry("name").or_insert_with(|| toml::Value::String("python".into()));
                Case::from_table(t, &pairs, Path::new("."))
            }
            (None, None) => Err(InputError::new("case", "give a built-in name, a path or a dict")),
        }
    }

    fn scene(&self) -> Result<(Case, Scene), InputError> {
        let c = self.case()?;
        let s = c.scene()?;
        Ok((c, s))
    }
}

/// The result dict of bad input: `{"error": {kind, key, reason, message}}`.
fn input_error(py: Python<'_>, e: &InputError) -> PyResult<PyObject> {
    let err = PyDict::new(py);
    err.set_item("kind", "input")?;
    err.set_item("key", &e.key)?;
    err.set_item("reason", &e.reason)?;
    err.set_item("message", e.to_string())?;
    let d = PyDict::new(py);
    d.set_item("error", err)?;
    Ok(d.into_any().unbind())
}

fn bytes(py: Python<'_>, v: &[f64]) -> PyObject {
    let mut b = Vec::with_capacity(v.len() * 8);
    for x in v {
        b.extend_from_slice(&x.to_le_bytes());
    }
    PyBytes::new(py, &b).into_any().unbind()
}

/// What one solve produced (built without the GIL).
struct Solved {
    case: Case,
    problem: Problem,
    report: Report,
}

fn solve(spec: &Spec) -> Result<Solved, RunError> {
    let (case, scene) = spec.scene()?;
    case.check_profile_size()?;
    solve_scene(case, &scene)
}

fn solve_scene(case: Case, scene: &Scene) -> Result<Solved, RunError> {
    let problem = Problem::new(scene);
    let report = granstokes::integration::run(&problem, &mut Watching(sigint::watch()))?;
    Ok(Solved { case, problem, report })
}

/// A result dict: the arrays (rows are output times, columns cells), the
/// status, the statistics, the resolved case, and an `"error"` entry when
/// the run failed (with what was computed up to the failure).
fn run_dict(py: Python<'_>, r: Result<Solved, RunError>) -> PyResult<PyObject> {
    let d = PyDict::new(py);
    let s = match r {
        Ok(s) => s,
        Err(RunError::Input(e)) => return input_error(py, &e),
        Err(e) => {
            let err = PyDict::new(py);
            err.set_item("kind", "solver")?;
            err.set_item("flag", py.None())?;
            err.set_item("t_hat", 0.0)?;
            err.set_item("message", e.to_string())?;
            d.set_item("error", err)?;
            return Ok(d.into_any().unbind());
        }
    };
    let disc = &s.problem.disc;
    let n = disc.n;
    let outcome = &s.report.outcome;
    let snaps = &outcome.snapshots;
    let t_hat: Vec<f64> = snaps.iter().map(|x| x.t_hat).collect();
    let mut u = Vec::with_capacity(snaps.len() * n);
    let mut phi = Vec::with_capacity(snaps.len() * n);
    for x in snaps {
        u.extend((0..n).map(|i| disc.u(&x.y, i)));
        phi.extend((0..n).map(|i| disc.phi(&x.y, i)));
    }
    let z_hat: Vec<f64> = (0..n).map(|i| disc.z(i) / disc.p.depth).collect();
    d.set_item("t_hat", bytes(py, &t_hat))?;
    d.set_item("z_hat", bytes(py, &z_hat))?;
    d.set_item("u_hat", bytes(py, &u))?;
    d.set_item("phi", bytes(py, &phi))?;
    d.set_item("cells", n)?;
    d.set_item("depth", disc.p.depth)?;
    d.set_item("u_w", disc.p.u_w)?;
    d.set_item("status", if outcome.ok() { "ok" } else { "failed" })?;
    let stats = serde_json::json!({
        "solver": outcome.stats,
        "ran": s.report.ran,
        "recoveries": outcome.recoveries,
        "setup_seconds": outcome.setup_seconds,
        "integrate_seconds": outcome.integrate_seconds,
        "t_hat_reached": outcome.t_hat_reached,
        "warnings": s.report.warnings,
    });
    d.set_item("stats", stats.to_string())?;
    let mut resolved = s.case.clone();
    resolved.model = s.problem.scene.model.into();
    d.set_item("case", serde_json::to_string(&resolved).map_err(to_py)?)?;
    if let Some(f) = &outcome.error {
        let err = PyDict::new(py);
        err.set_item("kind", if matches!(f, Failure::Interrupted { .. }) { "interrupted" } else { "solver" })?;
        err.set_item("flag", f.flag_name())?;
        err.set_item("t_hat", outcome.t_hat_reached)?;
        err.set_item("message", f.to_string())?;
        err.set_item("failed_at", outcome.failed_at.as_ref().map(|a| serde_json::to_string(a).unwrap_or_default()))?;
        d.set_item("error", err)?;
    }
    Ok(d.into_any().unbind())
}

fn to_py(e: impl std::fmt::Display) -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err(e.to_string())
}

/// The names of the built-in cases.
#[pyfunction]
fn cases() -> Vec<String> {
    granstokes::io::builtin_cases()
}

/// The resolved case (JSON), or an error dict.
#[pyfunction]
#[pyo3(signature = (spec, table, sets))]
fn case(py: Python<'_>, spec: Option<String>, table: Option<String>, sets: String) -> PyResult<PyObject> {
    match (Spec { spec, table, sets }).case() {
        Ok(c) => Ok(serde_json::to_string(&c).map_err(to_py)?.into_pyobject(py)?.into_any().unbind()),
        Err(e) => input_error(py, &e),
    }
}

/// Integrates one case in time (the GIL released).
#[pyfunction]
#[pyo3(signature = (spec, table, sets))]
fn run(py: Python<'_>, spec: Option<String>, table: Option<String>, sets: String) -> PyResult<PyObject> {
    let s = Spec { spec, table, sets };
    let guard = sigint::Guard::new();
    let r = py.allow_threads(|| solve(&s));
    drop(guard);
    run_dict(py, r)
}

/// Integrates many cases in parallel on `jobs` threads (default: all
/// cores), in the order given (the GIL released). Every case is resolved
/// first: a bad one returns its input error before any solve starts.
/// Otherwise every item's result dict comes back, a failed run's with its
/// error entry, so that one failure loses no other item's run.
#[pyfunction]
#[pyo3(signature = (items, jobs=None))]
fn run_many(py: Python<'_>, items: Vec<(Option<String>, Option<String>, String)>, jobs: Option<usize>) -> PyResult<Vec<PyObject>> {
    let specs: Vec<Spec> = items.into_iter().map(|(spec, table, sets)| Spec { spec, table, sets }).collect();
    if jobs == Some(0) {
        return Err(pyo3::exceptions::PyValueError::new_err("jobs must be at least 1"));
    }
    let mut resolved = Vec::with_capacity(specs.len());
    for (k, spec) in specs.iter().enumerate() {
        match spec.scene().and_then(|(c, s)| c.check_profile_size().map(|()| (c, s))) {
            Ok(x) => resolved.push(x),
            Err(e) => {
                let e = InputError::new(e.key.clone(), format!("{} (item {k})", e.reason));
                return Ok(vec![input_error(py, &e)?]);
            }
        }
    }
    let jobs = granstokes::integration::effective_jobs(jobs, resolved.len());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build().map_err(to_py)?;
    let guard = sigint::Guard::new();
    let results: Vec<Result<Solved, RunError>> = py.allow_threads(|| pool.install(|| resolved.into_par_iter().map(|(c, s)| solve_scene(c, &s)).collect()));
    drop(guard);
    results.into_iter().map(|r| run_dict(py, r)).collect()
}

/// The exact steady state of docs/model.md §4 on the case's grid.
#[pyfunction]
#[pyo3(signature = (spec, table, sets))]
fn steady(py: Python<'_>, spec: Option<String>, table: Option<String>, sets: String) -> PyResult<PyObject> {
    let (case, scene) = match (Spec { spec, table, sets }).scene() {
        Ok(x) => x,
        Err(e) => return input_error(py, &e),
    };
    let d = PyDict::new(py);
    let s = match py.allow_threads(|| granstokes::integration::steady_state(&scene).finite()) {
        Ok(s) => s,
        Err(e) => {
            let err = PyDict::new(py);
            err.set_item("kind", "solver")?;
            err.set_item("flag", "NON_FINITE")?;
            err.set_item("t_hat", f64::INFINITY)?;
            err.set_item("message", e.to_string())?;
            d.set_item("error", err)?;
            return Ok(d.into_any().unbind());
        }
    };
    let p = &scene.params;
    let hat = |v: &[f64], k: f64| v.iter().map(|x| x / k).collect::<Vec<f64>>();
    d.set_item("z_hat", bytes(py, &hat(&s.z, p.depth)))?;
    d.set_item("z", bytes(py, &s.z))?;
    d.set_item("phi", bytes(py, &s.phi))?;
    d.set_item("u_hat", bytes(py, &hat(&s.u, p.u_w)))?;
    d.set_item("u_hat_paper34", bytes(py, &hat(&s.u_paper34, p.u_w)))?;
    d.set_item("wall_friction", s.mu_c)?;
    d.set_item("case", serde_json::to_string(&case).map_err(to_py)?)?;
    Ok(d.into_any().unbind())
}

/// The time scales and numbers of docs/model.md §5 (JSON).
#[pyfunction]
#[pyo3(signature = (spec, table, sets))]
fn scales(py: Python<'_>, spec: Option<String>, table: Option<String>, sets: String) -> PyResult<PyObject> {
    match (Spec { spec, table, sets }).scene() {
        Ok((_, scene)) => {
            let sc = granstokes::physics::Scales::new(&scene.params, scene.phibar());
            Ok(serde_json::to_string(&sc).map_err(to_py)?.into_pyobject(py)?.into_any().unbind())
        }
        Err(e) => input_error(py, &e),
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(cases, m)?)?;
    m.add_function(wrap_pyfunction!(case, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(run_many, m)?)?;
    m.add_function(wrap_pyfunction!(steady, m)?)?;
    m.add_function(wrap_pyfunction!(scales, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
