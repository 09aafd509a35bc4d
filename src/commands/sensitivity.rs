//! `granstokes sensitivity`: how a case's solution moves with its
//! parameters. CVODES or IDAS integrates the forward sensitivities
//! `d y / d p_i` beside the state (docs/numerics.md, "Sensitivities";
//! `integration::SensProblem`), and the command writes, at each output
//! time, the derivatives of the profiles (`sensitivity.csv`: `t_hat, z_hat,
//! parameter, d_u_hat, d_phi_s`, per unit of the parameter at fixed `t_hat`
//! and `z_hat`), of the centre of mass of phi, the wall friction, the wall
//! cell's velocity and the mean of phi (`sensitivity-history.csv`), the
//! record `run.json` (the parameters with their values, scales and
//! difference steps) and a space–time chart of `d phi / d p` per
//! parameter.

use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::Arc;
use std::time::Instant;

use serde::Serialize;

use super::{default_out_dir, print_written, CaseArgs};
use crate::integration::{simulate_sensitive, Field, InputError, Outcome, Parameter, Ran, RunError, SensProblem, Snapshot, Watch};
use crate::io::{save, write_json, Axis, Case, Corner, Fill, GridChart, LineChart, OutputDir, Panel, RowStream, Series, Style, H, W};
use crate::physics::Discretisation;

/// `granstokes sensitivity`'s options.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    /// The parameters: numeric case keys that enter the equations, comma
    /// separated (e.g. `mixture.chi_mu,segregation.diffusion,initial.phi`).
    #[arg(long, value_name = "KEY,KEY,...")]
    pub params: String,
    /// Leave the sensitivities out of the integrator's error test (they are
    /// then as accurate as the steps the state alone needs make them).
    #[arg(long)]
    pub no_error_control: bool,
    /// Output directory (default out/<case name>/sensitivity).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The files `sensitivity` writes.
const FILES: &[&str] = &["sensitivity.csv", "sensitivity-history.csv", "run.json"];

/// One row of `sensitivity.csv`.
#[derive(Serialize)]
pub struct ProfileRow<'a> {
    pub t_hat: f64,
    pub z_hat: f64,
    pub parameter: &'a str,
    pub d_u_hat: f64,
    pub d_phi_s: f64,
}

/// One row of `sensitivity-history.csv`: the derivatives of the outputs of
/// `history.csv` with respect to one parameter at one output time (NaN
/// where the model has no such output).
#[derive(Clone, Debug, Serialize)]
pub struct HistoryRow {
    pub t_hat: f64,
    pub parameter: String,
    pub d_phi_mean: f64,
    pub d_phi_com_z_hat: f64,
    pub d_wall_friction: f64,
    pub d_u_hat_wall_cell: f64,
}

/// The parameters named in `list`, checked: at least one, no repeats.
pub fn parse_params(list: &str) -> Result<Vec<String>, InputError> {
    let keys: Vec<String> = list.split(',').map(|k| k.trim().to_string()).filter(|k| !k.is_empty()).collect();
    if keys.is_empty() {
        return Err(InputError::new("--params", "names no key: give numeric case keys, comma separated (e.g. mixture.chi_mu,segregation.diffusion)"));
    }
    for (i, k) in keys.iter().enumerate() {
        if keys[..i].contains(k) {
            return Err(InputError::new("--params", format!("names {k} twice")));
        }
    }
    Ok(keys)
}

/// The sensitivity problem of `case` for `keys`: refused where the
/// integrator has no sensitivities or a key is not a parameter of the
/// equations the case solves.
pub fn problem(case: &Case, keys: &[String]) -> Result<SensProblem, InputError> {
    let integrator = case.solver.options.integrator;
    if !matches!(integrator, sundials_wrap::Integrator::Bdf | sundials_wrap::Integrator::Adams | sundials_wrap::Integrator::Ida) {
        return Err(InputError::new(
            "solver.integrator",
            format!("{} integrates no sensitivities: use bdf or adams (CVODES) or ida (IDAS)", integrator.word()),
        ));
    }
    let perturbations = keys.iter().map(|k| case.perturbation(k)).collect::<Result<Vec<_>, _>>()?;
    SensProblem::new(&case.scene()?, perturbations)
}

/// The derivatives of the profiles with respect to parameter `i` at a
/// snapshot: `(d_u_hat, d_phi_s)` per cell.
pub fn profile_derivatives(sp: &SensProblem, i: usize, y: &[f64], s: &[f64]) -> (Vec<f64>, Vec<f64>) {
    (sp.cell_derivatives(i, y, s, Field::U), sp.cell_derivatives(i, y, s, Field::Phi))
}

/// The derivatives of the history's outputs with respect to parameter `i`.
pub fn history_derivatives(sp: &SensProblem, i: usize, snap: &Snapshot, s: &[f64]) -> HistoryRow {
    let y = &snap.y;
    let (du, dphi) = profile_derivatives(sp, i, y, s);
    let n = dphi.len() as f64;
    let com = |d: &Discretisation, y: &[f64]| {
        let phis: Vec<f64> = (0..d.n).map(|c| d.phi(y, c)).collect();
        let total: f64 = phis.iter().sum();
        phis.iter().enumerate().map(|(c, p)| p * (c as f64 + 0.5) / d.n as f64).sum::<f64>() / total
    };
    let has_u = sp.problem.disc.model != crate::physics::Model::Segregation;
    HistoryRow {
        t_hat: snap.t_hat,
        parameter: sp.params[i].key.clone(),
        d_phi_mean: dphi.iter().sum::<f64>() / n,
        d_phi_com_z_hat: sp.derivative(i, y, s, com),
        d_wall_friction: if has_u { sp.derivative(i, y, s, |d, y| d.wall_friction(y)) } else { f64::NAN },
        d_u_hat_wall_cell: if has_u { du[0] } else { f64::NAN },
    }
}

#[derive(Serialize)]
struct Record<'a> {
    granstokes_version: &'static str,
    case: &'a Case,
    parameters: &'a [Parameter],
    /// How the derivatives are formed (docs/numerics.md, "Sensitivities").
    method: &'static str,
    solver: &'a Ran,
    status: &'static str,
    t_hat_reached: f64,
    failure: Option<crate::integration::FailureRecord>,
    recoveries: Vec<crate::integration::Recovery>,
    stats: Option<&'a sundials_wrap::Stats>,
    wall_time_s: f64,
    history: &'a [HistoryRow],
}

const METHOD: &str = "forward sensitivities (CVODES/IDAS, staggered, error control on); J s from the analytic Jacobian, df/dp and dy0/dp by central differences of the model at p ± 6e-6 scale";

/// Runs the command.
pub fn execute(args: &Args) -> Result<(), RunError> {
    let case = args.case.load()?;
    let keys = parse_params(&args.params)?;
    let mut sp = problem(&case, &keys)?;
    sp.error_control = !args.no_error_control;
    let sp = Rc::new(sp);
    let dir = args.out.clone().unwrap_or_else(|| default_out_dir(&case).join("sensitivity"));
    let chart_names = chart_files(&keys);
    let files: Vec<&str> = FILES.iter().copied().chain(chart_names.iter().map(String::as_str)).collect();
    let _claimed = OutputDir::claim(&dir, &files)?;
    crate::say!(
        "granstokes sensitivity {}: {} cells, model {:?}, method {}, rtol {:e}; parameters {}",
        case.name,
        case.grid.cells,
        sp.problem.scene.model,
        case.solver.options.method().name(),
        case.solver.options.rtol,
        sp.params.iter().map(|p| format!("{} = {}", p.key, p.value)).collect::<Vec<_>>().join(", ")
    );
    crate::commands::interrupt::install()?;
    let started = Instant::now();
    let ran = Ran::of(&sp.problem);
    let mut resolved = case.clone();
    resolved.model = sp.problem.scene.model.into();
    let mut record = Record {
        granstokes_version: env!("CARGO_PKG_VERSION"),
        case: &resolved,
        parameters: &sp.params,
        method: METHOD,
        solver: &ran,
        status: "running",
        t_hat_reached: 0.0,
        failure: None,
        recoveries: Vec::new(),
        stats: None,
        wall_time_s: 0.0,
        history: &[],
    };
    write_json(&dir.join("run.json"), &record)?;
    let mut written = Written::create(&dir)?;
    let outcome = {
        let watch: Arc<dyn Watch> = super::signals();
        simulate_sensitive(&sp, watch, &mut |snap| written.write(&sp, snap))?
    };
    record.status = match &outcome.error {
        None => "ok",
        Some(crate::integration::Failure::Interrupted { .. }) => "interrupted",
        Some(_) => "failed",
    };
    record.t_hat_reached = outcome.t_hat_reached;
    record.failure = outcome.error.as_ref().map(|e| e.record());
    record.recoveries = outcome.recoveries.clone();
    record.stats = Some(&outcome.stats);
    record.wall_time_s = started.elapsed().as_secs_f64();
    record.history = &written.history;
    write_json(&dir.join("run.json"), &record)?;
    print_summary(&written.history, &outcome);
    if let Some(e) = &outcome.error {
        crate::say!("kept the output written so far in {} (run.json has status \"{}\")", dir.display(), record.status);
        return Err(RunError::Solver { t_hat: outcome.t_hat_reached, source: e.clone() });
    }
    crate::say!("wrote {}/{{sensitivity.csv,sensitivity-history.csv,run.json}}", dir.display());
    let mut drawn = history_chart(&dir, &sp, &written.history)?;
    drawn.extend(charts(&dir, &sp, &written.phi)?);
    print_written(&drawn);
    Ok(())
}

/// The chart files: the history's derivatives, and one space–time map
/// per parameter.
fn chart_files(keys: &[String]) -> Vec<String> {
    let mut files = vec!["sensitivity-history.svg".to_string(), "sensitivity-history.png".to_string()];
    files.extend(keys.iter().flat_map(|k| ["svg", "png"].map(|e| format!("sensitivity-{}.{e}", file_word(k)))));
    files
}

/// The derivatives of the centre of mass of phi and of the wall friction
/// against t_hat (log axis), a line per parameter: how the paper's two
/// summary outputs move with each parameter over time.
fn history_chart(dir: &Path, sp: &SensProblem, history: &[HistoryRow]) -> Result<Vec<PathBuf>, RunError> {
    let mut panels = Vec::new();
    let outputs: [(&str, fn(&HistoryRow) -> f64); 2] = [("∂(centre of mass of φ_s, ẑ)/∂p", |h| h.d_phi_com_z_hat), ("∂(wall friction μ_w)/∂p", |h| h.d_wall_friction)];
    for (label, get) in outputs {
        let series: Vec<Series> = sp
            .params
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let pts = history.iter().filter(|h| h.parameter == p.key && h.t_hat > 0.0 && get(h).is_finite()).map(|h| (h.t_hat, get(h))).collect();
                Series::new(&format!("p = {} ({})", p.key, p.value), pts, Style::LineMarkers, Some(k))
            })
            .filter(|s| !s.points.is_empty())
            .collect();
        if !series.is_empty() {
            panels.push(Panel::Line(LineChart::new(&format!("{}: {label}", sp.problem.scene.name), Axis::log("t_hat = u_w t / H"), Axis::lin(label), series).legend(Corner::UpperLeft)));
        }
    }
    if panels.is_empty() {
        return Ok(Vec::new());
    }
    Ok(save(&dir.join("sensitivity-history"), &panels, W, H)?)
}

/// A key as a file name's word (`mixture.chi_mu`: `mixture-chi_mu`).
fn file_word(key: &str) -> String {
    key.replace('.', "-")
}

/// The rows written as the run goes, and what the charts need.
struct Written {
    profiles: RowStream,
    histories: RowStream,
    history: Vec<HistoryRow>,
    /// Per output time: `t_hat` and `d phi / d p_i` per parameter and cell.
    phi: Vec<(f64, Vec<Vec<f64>>)>,
}

impl Written {
    fn create(dir: &Path) -> Result<Self, RunError> {
        Ok(Written {
            profiles: RowStream::open(&dir.join("sensitivity.csv"), true, false)?,
            histories: RowStream::open(&dir.join("sensitivity-history.csv"), true, false)?,
            history: Vec::new(),
            phi: Vec::new(),
        })
    }

    fn write(&mut self, sp: &SensProblem, snap: &Snapshot) -> Result<(), RunError> {
        let Some(sens) = snap.sens.as_ref() else { return Ok(()) };
        let n = sp.problem.disc.n;
        let mut phis = Vec::new();
        for (i, s) in sens.iter().enumerate() {
            let (du, dphi) = profile_derivatives(sp, i, &snap.y, s);
            let key = &sp.params[i].key;
            self.profiles.write_all((0..n).map(|c| ProfileRow { t_hat: snap.t_hat, z_hat: (c as f64 + 0.5) / n as f64, parameter: key, d_u_hat: du[c], d_phi_s: dphi[c] }))?;
            let h = history_derivatives(sp, i, snap, s);
            self.histories.write(&h)?;
            self.history.push(h);
            phis.push(dphi);
        }
        self.phi.push((snap.t_hat, phis));
        Ok(())
    }
}

/// The derivatives of the last output time, one line per parameter.
fn print_summary(history: &[HistoryRow], outcome: &Outcome) {
    let Some(last) = history.last().map(|h| h.t_hat) else { return };
    crate::say!("{:>28} {:>10} {:>13} {:>13} {:>13} {:>13}", "parameter", "t_hat", "d phi mean", "d phi com", "d wall mu", "d u_hat(0)");
    for h in history.iter().filter(|h| h.t_hat == last) {
        crate::say!(
            "{:>28} {:>10.3e} {:>13.4e} {:>13.5e} {:>13.5e} {:>13.5e}",
            h.parameter,
            h.t_hat,
            h.d_phi_mean,
            h.d_phi_com_z_hat,
            h.d_wall_friction,
            h.d_u_hat_wall_cell
        );
    }
    let s = &outcome.stats;
    crate::say!(
        "steps {}, rhs {}, sensitivity rhs {}, Jacobians {}, setups {} (+{} for the sensitivities), error-test failures {} (sensitivities {}), {:.3} s",
        s.steps,
        s.rhs_evals,
        s.sens_rhs_evals,
        s.jac_evals,
        s.lin_setups,
        s.sens_lin_setups,
        s.err_test_fails,
        s.sens_err_test_fails,
        outcome.integrate_seconds
    );
}

/// A space–time map of `d phi / d p` per parameter (t_hat > 0, log axis).
fn charts(dir: &Path, sp: &SensProblem, phi: &[(f64, Vec<Vec<f64>>)]) -> Result<Vec<PathBuf>, RunError> {
    let later: Vec<&(f64, Vec<Vec<f64>>)> = phi.iter().filter(|p| p.0 > 0.0).collect();
    let mut written = Vec::new();
    if later.is_empty() || sp.problem.disc.model == crate::physics::Model::Momentum {
        return Ok(written);
    }
    let n = sp.problem.disc.n;
    let zs: Vec<f64> = (0..n).map(|c| (c as f64 + 0.5) / n as f64).collect();
    let ts: Vec<f64> = later.iter().map(|p| p.0).collect();
    for (i, p) in sp.params.iter().enumerate() {
        let mut values = vec![f64::NAN; n * ts.len()];
        for (k, (_, per)) in later.iter().enumerate() {
            for (c, v) in per[i].iter().enumerate() {
                values[c * ts.len() + k] = *v;
            }
        }
        let g = GridChart {
            title: format!("{}: ∂φ_s/∂({}) at {} = {}", sp.problem.scene.name, p.key, p.key, p.value),
            x: Axis::log("t_hat = u_w t / H"),
            y: Axis::lin("depth ẑ = z/H (plate at 0)").range(0.0, 1.0).inverted(),
            xs: ts.clone(),
            ys: zs.clone(),
            fill: Fill::Values { values, log: false, label: format!("∂φ_s/∂{}", p.key) },
            overlays: vec![],
        };
        written.extend(save(&dir.join(format!("sensitivity-{}", file_word(&p.key))), &[Panel::Grid(g)], W + 160, H)?);
    }
    Ok(written)
}

/// A sensitivity run's results in memory (Python's `sensitivity`): per
/// output time the profiles and, per parameter, their derivatives.
pub struct Computed {
    pub params: Vec<Parameter>,
    pub t_hat: Vec<f64>,
    pub z_hat: Vec<f64>,
    /// `[time][cell]`.
    pub u_hat: Vec<Vec<f64>>,
    pub phi: Vec<Vec<f64>>,
    /// `[time][parameter][cell]`.
    pub d_u_hat: Vec<Vec<Vec<f64>>>,
    pub d_phi: Vec<Vec<Vec<f64>>>,
    pub history: Vec<HistoryRow>,
    pub outcome: Outcome,
}

/// Runs the sensitivities of `keys` for `case` and keeps every output
/// time's profiles and derivatives.
pub fn compute(case: &Case, keys: &[String], error_control: bool, watch: Arc<dyn Watch>) -> Result<Computed, RunError> {
    let mut sp = problem(case, keys)?;
    sp.error_control = error_control;
    let sp = Rc::new(sp);
    let d = &sp.problem.disc;
    let mut c = Computed {
        params: sp.params.clone(),
        t_hat: Vec::new(),
        z_hat: (0..d.n).map(|i| (i as f64 + 0.5) / d.n as f64).collect(),
        u_hat: Vec::new(),
        phi: Vec::new(),
        d_u_hat: Vec::new(),
        d_phi: Vec::new(),
        history: Vec::new(),
        outcome: Outcome { snapshots: Vec::new(), stats: Default::default(), error: None, failed_at: None, recoveries: Vec::new(), t_hat_reached: 0.0, setup_seconds: 0.0, integrate_seconds: 0.0 },
    };
    let outcome = simulate_sensitive(&sp, watch, &mut |snap| {
        let Some(sens) = snap.sens.as_ref() else { return Ok(()) };
        c.t_hat.push(snap.t_hat);
        c.u_hat.push((0..d.n).map(|i| d.u(&snap.y, i)).collect());
        c.phi.push((0..d.n).map(|i| d.phi(&snap.y, i)).collect());
        let (mut du, mut dphi) = (Vec::new(), Vec::new());
        for (i, s) in sens.iter().enumerate() {
            let (a, b) = profile_derivatives(&sp, i, &snap.y, s);
            du.push(a);
            dphi.push(b);
            c.history.push(history_derivatives(&sp, i, snap, s));
        }
        c.d_u_hat.push(du);
        c.d_phi.push(dphi);
        Ok(())
    })?;
    c.outcome = outcome;
    Ok(c)
}
