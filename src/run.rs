//! The commands' work, independent of the command line: `run` (integrate a
//! case and write its files) and `steady` (the exact steady state and the
//! transient "rhomboid" of docs/model.md §4, by quadrature).

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::analytic::{steady_velocity, FrictionForm, SteadyConcentration};
use crate::case::Case;
use crate::error::RunError;
use crate::fv::Model;
use crate::initial::{InitialKind, InitialProfile};
use crate::output::{write_columns, write_json, HistoryWriter, ProfileWriter, Summary};
use crate::scales::Scales;
use crate::scene::Scene;
use crate::solve::{simulate, Outcome, Problem};

/// Default output directory of a case: `out/<name>`.
pub fn default_out_dir(case: &Case) -> PathBuf {
    PathBuf::from("out").join(&case.name)
}

#[derive(Serialize)]
struct SolverRecord<'a> {
    options: &'a crate::case::Solver,
    model: Model,
    unknowns: usize,
    bandwidths: (usize, usize),
    /// The absolute tolerances used for u_hat and phi (see solve::effective_atol).
    atol_u: f64,
    atol_phi: f64,
    sundials_version: String,
}

#[derive(Serialize)]
struct FailureRecord {
    function: String,
    flag: Option<i32>,
    flag_name: Option<String>,
    message: String,
}

#[derive(Serialize)]
struct WallTime {
    setup: f64,
    integration: f64,
    total: f64,
}

#[derive(Serialize)]
struct RunRecord<'a> {
    granstokes_version: &'static str,
    case: &'a Case,
    derived: Derived,
    solver: SolverRecord<'a>,
    status: &'static str,
    t_hat_reached: f64,
    failure: Option<FailureRecord>,
    stats: &'a sundials_wrap::Stats,
    wall_time_s: WallTime,
    history: Vec<Summary>,
}

#[derive(Serialize)]
struct Derived {
    h: f64,
    depth: f64,
    a_reg: f64,
    cells: usize,
}

/// What `run` reports back.
pub struct RunReport {
    pub outcome: Outcome,
    pub problem: Problem,
    pub out_dir: PathBuf,
    pub history: Vec<Summary>,
}

/// Integrates a case, writing `profiles.csv`, `history.csv` and `run.json`
/// into `out_dir`. A solver failure still writes everything computed up to
/// it (and `status = "failed"` in run.json) before returning the error.
pub fn run_case(case: &Case, out_dir: &Path) -> Result<RunReport, RunError> {
    let started = Instant::now();
    let problem = Problem::new(&case.scene()?);
    std::fs::create_dir_all(out_dir)?;
    let mut profiles = ProfileWriter::create(out_dir)?;
    let mut history = HistoryWriter::create(out_dir)?;
    let mut summaries = Vec::new();
    let outcome = simulate(&problem, &mut |s| {
        profiles.write(&problem.disc, s)?;
        let sum = Summary::of(&problem.disc, s);
        history.write(&sum)?;
        summaries.push(sum);
        Ok(())
    })?;
    let mut resolved = case.clone();
    resolved.model = problem.scene.model.into();
    let failure = outcome.error.as_ref().map(|e| FailureRecord {
        function: match e {
            sundials_wrap::Error::Sundials { func, .. } | sundials_wrap::Error::CallbackPanic { func, .. } => func.to_string(),
            _ => String::new(),
        },
        flag: e.flag(),
        flag_name: e.flag_name().map(str::to_string),
        message: e.to_string(),
    });
    let (atol_u, atol_phi) = crate::solve::effective_atol(&problem.disc, &problem.scene);
    let record = RunRecord {
        granstokes_version: env!("CARGO_PKG_VERSION"),
        case: &resolved,
        derived: Derived { h: problem.disc.p.h, depth: problem.disc.p.depth, a_reg: problem.disc.p.rheology.a_reg, cells: problem.disc.n },
        solver: SolverRecord {
            options: &case.solver,
            model: problem.scene.model,
            unknowns: problem.disc.len(),
            bandwidths: problem.disc.bandwidths(),
            atol_u,
            atol_phi,
            sundials_version: sundials_wrap::library_version(),
        },
        status: if outcome.ok() { "ok" } else { "failed" },
        t_hat_reached: outcome.t_hat_reached,
        failure,
        stats: &outcome.stats,
        wall_time_s: WallTime {
            setup: outcome.setup_seconds,
            integration: outcome.integrate_seconds,
            total: started.elapsed().as_secs_f64(),
        },
        history: summaries.clone(),
    };
    write_json(&out_dir.join("run.json"), &record)?;
    if let Some(e) = &outcome.error {
        return Err(RunError::Solver { t_hat: outcome.t_hat_reached, source: e.clone() });
    }
    Ok(RunReport { outcome, problem, out_dir: out_dir.to_path_buf(), history: summaries })
}

/// The exact steady state on the case's grid (cell centres).
pub struct Steady {
    pub z: Vec<f64>,
    pub phi: Vec<f64>,
    /// `u` (m/s), exact friction form.
    pub u: Vec<f64>,
    /// `u` with the paper's (3.4) friction form.
    pub u_paper34: Vec<f64>,
    pub mu_c: f64,
}

/// docs/model.md §4.1–4.2 at the centres of the scene's cells.
pub fn steady_state(scene: &Scene) -> Steady {
    let p = &scene.params;
    let n = scene.cells;
    let z: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * p.depth / n as f64).collect();
    let frozen = scene.model == Model::Momentum;
    let sc = SteadyConcentration::new(p, scene.phibar());
    let depth = p.depth;
    let phi_fn = |zz: f64| if frozen { scene.initial.at(zz / depth) } else { sc.phi(zz) };
    let breaks: Vec<f64> = if frozen { scene.initial.breaks().iter().map(|b| b * depth).collect() } else { vec![] };
    let phi: Vec<f64> = z.iter().map(|&zz| phi_fn(zz)).collect();
    let exact = steady_velocity(p, &phi_fn, FrictionForm::Exact, &z, &breaks);
    let paper = steady_velocity(p, &phi_fn, FrictionForm::Paper34, &z, &breaks);
    Steady { z, phi, u: exact.u, u_paper34: paper.u, mu_c: exact.mu_c }
}

/// The transient ("rhomboid") velocity of figure 6a: §4.2 with the graded
/// and the inverse step profiles of the scene's mean, at depths `z`.
pub fn rhomboid(scene: &Scene, z: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let p = &scene.params;
    let phibar = match scene.initial {
        InitialProfile::Step { phi, .. } => phi,
        InitialProfile::Table { .. } => scene.phibar(),
    };
    let depth = p.depth;
    let one = |kind: InitialKind| {
        let step = InitialProfile::Step { kind, phi: phibar };
        let f = |zz: f64| step.at(zz / depth);
        let breaks: Vec<f64> = step.breaks().iter().map(|b| b * depth).collect();
        steady_velocity(p, &f, FrictionForm::Exact, z, &breaks).u
    };
    (one(InitialKind::Graded), one(InitialKind::Inverse))
}

/// `granstokes steady`: writes steady.csv, rhomboid.csv and scales.json.
pub fn write_steady(scene: &Scene, out_dir: &Path) -> Result<Steady, RunError> {
    std::fs::create_dir_all(out_dir)?;
    let p = &scene.params;
    let s = steady_state(scene);
    let zh: Vec<f64> = s.z.iter().map(|z| z / p.depth).collect();
    let uh: Vec<f64> = s.u.iter().map(|u| u / p.u_w).collect();
    let uh34: Vec<f64> = s.u_paper34.iter().map(|u| u / p.u_w).collect();
    let u34: Vec<f64> = s.u_paper34.clone();
    write_columns(
        &out_dir.join("steady.csv"),
        &["z_hat", "z", "phi_s", "u_hat", "u", "u_hat_paper34", "u_paper34"],
        &[&zh, &s.z, &s.phi, &uh, &s.u, &uh34, &u34],
    )?;
    let (g, inv) = rhomboid(scene, &s.z);
    let gh: Vec<f64> = g.iter().map(|u| u / p.u_w).collect();
    let ih: Vec<f64> = inv.iter().map(|u| u / p.u_w).collect();
    write_columns(
        &out_dir.join("rhomboid.csv"),
        &["z_hat", "z", "u_hat_graded", "u_hat_inverse", "u_hat_steady"],
        &[&zh, &s.z, &gh, &ih, &uh],
    )?;
    write_json(&out_dir.join("scales.json"), &Scales::new(p, scene.phibar()))?;
    Ok(s)
}

/// Max-norm errors `(phi, u_hat)` of the final state of a run against the
/// exact steady state of docs/model.md §4 at the cell centres.
pub fn steady_errors(scene: &Scene) -> Result<(f64, f64, Outcome, Problem), RunError> {
    let problem = Problem::new(scene);
    let outcome = crate::solve::simulate_quiet(&problem)?;
    if let Some(e) = &outcome.error {
        return Err(RunError::Solver { t_hat: outcome.t_hat_reached, source: e.clone() });
    }
    let (ep, eu) = steady_distance(&problem, &outcome.last().y);
    Ok((ep, eu, outcome, problem))
}

/// Max-norm distances `(phi, u_hat)` of the state `y` of `problem` from the
/// exact steady state of docs/model.md §4 at the cell centres.
pub fn steady_distance(problem: &Problem, y: &[f64]) -> (f64, f64) {
    let exact = steady_state(&problem.scene);
    let d = &problem.disc;
    let (mut ep, mut eu) = (0.0f64, 0.0f64);
    for i in 0..d.n {
        ep = ep.max((d.phi(y, i) - exact.phi[i]).abs());
        eu = eu.max((d.u(y, i) - exact.u[i] / d.p.u_w).abs());
    }
    (ep, eu)
}

/// One row of `granstokes convergence`.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct ConvergenceRow {
    pub cells: usize,
    pub error_phi: f64,
    pub error_u_hat: f64,
    /// Observed orders against the previous (coarser) grid; NaN on the first.
    pub order_phi: f64,
    pub order_u_hat: f64,
    pub steps: i64,
    pub wall_seconds: f64,
}

/// `granstokes convergence`: the error against the exact steady state as
/// the grid doubles from `from` to `to` cells, with the observed orders.
/// Each run goes to `t_hat = max(last output time, 20 t_D)`, long after the
/// slowest time scale. Writes `convergence.csv`.
pub fn convergence(scene: &Scene, from: usize, to: usize, out_dir: &Path) -> Result<Vec<ConvergenceRow>, RunError> {
    if from < 4 || to < from {
        return Err(crate::error::InputError::new("--cells", format!("needs 4 <= FROM <= TO, got {from}..{to}")).into());
    }
    let p = &scene.params;
    let t_d_hat = Scales::new(p, scene.phibar()).t_d * p.u_w / p.depth;
    let t_end = scene.times.last().copied().unwrap_or(1e5).max(20.0 * t_d_hat);
    let mut rows: Vec<ConvergenceRow> = Vec::new();
    let mut n = from;
    while n <= to {
        let c = Scene { cells: n, times: vec![t_end], ..scene.clone() };
        let (ep, eu, o, _) = steady_errors(&c)?;
        let (op, ou) = match rows.last() {
            Some(prev) => ((prev.error_phi / ep).log2(), (prev.error_u_hat / eu).log2()),
            None => (f64::NAN, f64::NAN),
        };
        rows.push(ConvergenceRow { cells: n, error_phi: ep, error_u_hat: eu, order_phi: op, order_u_hat: ou, steps: o.stats.steps, wall_seconds: o.integrate_seconds });
        n *= 2;
    }
    std::fs::create_dir_all(out_dir)?;
    crate::output::write_rows(&out_dir.join("convergence.csv"), &rows, true)?;
    crate::plot::convergence_chart(out_dir, &rows)?;
    Ok(rows)
}

/// `granstokes scales --grid`: the scales of docs/model.md §5 over one or two
/// case keys (the maps of the paper's figure 7). Writes `scales-map.csv`
/// and the `sc-map` and `pe_sr-map` charts. A point the case's checks refuse
/// is an input error naming the key.
pub fn scales_map(case: &Case, axes: &[crate::batch::GridAxis], out_dir: &Path) -> Result<usize, RunError> {
    if axes.is_empty() || axes.len() > 2 {
        return Err(crate::error::InputError::new("--grid", "give one or two axes").into());
    }
    std::fs::create_dir_all(out_dir)?;
    let mut w = csv::Writer::from_path(out_dir.join("scales-map.csv"))?;
    let ys: Vec<f64> = axes.get(1).map(|a| a.values.clone()).unwrap_or_else(|| vec![f64::NAN]);
    let key_y = axes.get(1).map(|a| a.key.clone()).unwrap_or_default();
    let mut points = 0;
    for &y in &ys {
        for &x in &axes[0].values {
            let mut sets = vec![axes[0].set(x)];
            if let Some(a) = axes.get(1) {
                sets.push(a.set(y));
            }
            let c = case.with_sets(&sets)?;
            // The columns are the fields of `Scales` (as in scales.json), after the point.
            let c = c.scene()?;
            let value = serde_json::to_value(Scales::new(&c.params, c.phibar()))?;
            let fields = value.as_object().expect("Scales serialises as an object");
            if points == 0 {
                w.write_record(["key_x", "x", "key_y", "y"].into_iter().map(String::from).chain(fields.keys().cloned()))?;
            }
            let point = [axes[0].key.clone(), x.to_string(), key_y.clone(), y.to_string()];
            w.write_record(point.into_iter().chain(fields.values().map(|v| v.as_f64().map_or_else(|| v.to_string(), |f| f.to_string()))))?;
            points += 1;
        }
    }
    w.flush()?;
    crate::plot::scales_charts(out_dir)?;
    Ok(points)
}
