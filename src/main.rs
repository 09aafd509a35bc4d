//! The `granstokes` command line: raw arguments (clap) → a validated case →
//! the command's work (src/run.rs) → files and a summary. Progress and
//! summaries go to stderr, data to files (or stdout for `scales`, `cases`).
//! Exit codes: 0 ok, 1 solver or output failure, 2 bad input.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use granstokes::batch::{parse_tolerances, GridAxis, Shard};
use granstokes::case::{builtin_cases, parse_set, Case};
use granstokes::stability::StabilityOptions;
use granstokes::sweep::{parse_methods, SweepOptions};
use granstokes::error::{InputError, RunError};
use granstokes::run::{default_out_dir, run_case, write_steady};
use granstokes::scales::Scales;

#[derive(Parser)]
#[command(name = "granstokes", version, about = "Sheared bidisperse granular layer (the granular Stokes' first problem): \
mu(I) rheology and size segregation, solved with SUNDIALS (Trewhela, J. Fluid Mech. 2024)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct CaseArgs {
    /// A case file (TOML) or the name of a built-in case (see `granstokes cases`).
    case: String,
    /// Override a case key: a dotted key and a TOML value, e.g.
    /// `--set wall.pressure=300`, `--set output.times=[1.0,10.0]`,
    /// `--set wall.condition=stress` (a bare word is a string). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

#[derive(Subcommand)]
enum Command {
    /// Integrate a case in time; writes profiles.csv, history.csv, run.json.
    Run {
        #[command(flatten)]
        case: CaseArgs,
        /// Output directory (default out/<case name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write the exact steady state and draw the charts (as `plot`).
        #[arg(long)]
        plot: bool,
    },
    /// The exact steady state by quadrature (docs/model.md §4), no time stepping;
    /// writes steady.csv (with the paper's (3.4) variant as u_hat_paper34),
    /// rhomboid.csv and scales.json.
    Steady {
        #[command(flatten)]
        case: CaseArgs,
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print the time scales and numbers of docs/model.md §5 (h, A_reg, t_gamma,
    /// t_nu, t_f, t_D, Sc, Pe_sr); with --grid, map Sc and Pe_sr over one or
    /// two case keys (figure 7) into scales-map.csv and charts.
    Scales {
        #[command(flatten)]
        case: CaseArgs,
        #[arg(long, value_enum, default_value_t = Format::Table)]
        format: Format,
        /// An axis KEY=FROM..TO:COUNT[:log], e.g. wall.friction=0.4..1.2:33 (up to two).
        #[arg(long = "grid", value_name = "KEY=FROM..TO:COUNT")]
        grids: Vec<String>,
        /// Output directory of a map (default out/<case name>/scales).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Work against precision: every method at every tolerance, errors
    /// against a reference at rtol 1e-12 (checked with IDA), wall time and
    /// counters; writes sweep.csv, sweep.json and the work-precision chart.
    Sweep {
        #[command(flatten)]
        case: CaseArgs,
        /// Comma-separated methods: words bdf|adams|ida, band|dense|klu|gmres|fixedpoint,
        /// dq, noprec (e.g. bdf-band,bdf-klu,ida-band,bdf-gmres-noprec), or `default`
        /// (bdf-band,bdf-klu,bdf-dense,bdf-gmres,ida-band,adams-band).
        #[arg(long, default_value = "default")]
        methods: String,
        /// Relative tolerances FROM..TO (one per decade) or FROM..TO:COUNT.
        #[arg(long, default_value = "1e-3..1e-10", allow_hyphen_values = true)]
        rtol: String,
        /// solver.atol = FACTOR × rtol at each tolerance.
        #[arg(long, default_value = "1e-2")]
        atol_factor: f64,
        /// Tolerance of the reference (BDF + band), checked against IDA + band.
        #[arg(long, default_value = "1e-12")]
        reference_rtol: f64,
        /// Timed runs per point after one warm-up; the minimum is reported.
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        #[command(flatten)]
        batch: BatchArgs,
        /// Output directory (default out/<case name>/sweep).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Where methods fail: outcome of each method over a grid of one or two
    /// case keys; writes stability.csv and a chart per method.
    Stability {
        #[command(flatten)]
        case: CaseArgs,
        /// An axis KEY=FROM..TO:COUNT[:log], e.g. mixture.chi_mu=-0.1..0.1:11 (one or two).
        #[arg(long = "grid", value_name = "KEY=FROM..TO:COUNT", required = true)]
        grids: Vec<String>,
        /// Comma-separated methods (see `sweep --help`).
        #[arg(long, default_value = "bdf-band")]
        methods: String,
        #[command(flatten)]
        batch: BatchArgs,
        /// Output directory (default out/<case name>/stability).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Draw the charts (SVG and PNG) of a directory written by run, steady,
    /// convergence, sweep, stability or scales --grid.
    Plot {
        /// The directory.
        dir: PathBuf,
    },
    /// The error against the exact steady state (docs/model.md §4) as the grid
    /// doubles, with the observed orders; writes convergence.csv.
    Convergence {
        #[command(flatten)]
        case: CaseArgs,
        /// Grid sizes FROM..TO, doubling (e.g. 25..800).
        #[arg(long, default_value = "25..400", value_name = "FROM..TO")]
        cells: String,
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List the built-in cases (data/cases/).
    Cases,
}

#[derive(clap::Args)]
struct BatchArgs {
    /// solver.max_steps of each run (CVODE/IDA steps per output interval):
    /// a run that needs more reports TOO_MUCH_WORK instead of running on.
    #[arg(long, default_value_t = 50_000)]
    max_steps: i64,
    /// Parallel runs (default: all cores). Timings are cleanest with 1.
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only part i of n (e.g. 2/8) of the list of runs; the parts' CSV
    /// files, concatenated in order, are the whole (only part 1 has the header).
    #[arg(long, value_name = "i/n")]
    shard: Option<String>,
}

impl BatchArgs {
    fn shard(&self) -> Result<Shard, InputError> {
        self.shard.as_deref().map(Shard::parse).transpose().map(|s| s.unwrap_or(Shard::WHOLE))
    }
    fn check(&self) -> Result<(), InputError> {
        if self.max_steps < 1 {
            return Err(InputError::new("--max-steps", "must be at least 1"));
        }
        if self.jobs == Some(0) {
            return Err(InputError::new("--jobs", "must be at least 1"));
        }
        Ok(())
    }
}

fn print_written(files: &[PathBuf]) {
    if !files.is_empty() {
        let names: Vec<String> = files.iter().filter_map(|f| f.file_name()).map(|f| f.to_string_lossy().into_owned()).collect();
        eprintln!("charts: {}", names.join(", "));
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum Format {
    Table,
    Json,
}

/// Writes data to stdout; a closed pipe (`granstokes cases | head`) ends the
/// program quietly instead of panicking.
fn emit(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("granstokes: error: writing to stdout: {e}");
        std::process::exit(1);
    }
}

fn load(args: &CaseArgs) -> Result<Case, InputError> {
    let sets = args.sets.iter().map(|s| parse_set(s)).collect::<Result<Vec<_>, _>>()?;
    Case::load(&args.case, &sets)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let mut msg = format!("granstokes: error: {e}");
            let mut src = std::error::Error::source(&e);
            while let Some(s) = src {
                if !msg.contains(&s.to_string()) {
                    msg.push_str(&format!("\n  caused by: {s}"));
                }
                src = s.source();
            }
            eprintln!("{msg}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn dispatch(cmd: Command) -> Result<(), RunError> {
    match cmd {
        Command::Run { case, out, plot } => {
            let case = load(&case)?;
            let dir = out.unwrap_or_else(|| default_out_dir(&case));
            eprintln!(
                "granstokes run {}: {} cells, model {:?}, {:?} + {:?} ({:?} Jacobian), rtol {:e}, atol {:e}",
                case.name, case.grid.cells, case.resolved_model(), case.solver.options.integrator, case.solver.options.linear_solver,
                case.solver.options.jacobian, case.solver.options.rtol, case.solver.options.atol
            );
            let result = run_case(&case, &dir);
            match &result {
                Ok(rep) => {
                    print_history(&rep.history);
                    print_stats(&rep.outcome.stats, rep.outcome.setup_seconds, rep.outcome.integrate_seconds);
                    eprintln!("wrote {}/{{profiles.csv,history.csv,run.json}}", dir.display());
                }
                Err(RunError::Solver { .. }) => {
                    eprintln!("kept the output written so far in {} (run.json has status \"failed\")", dir.display());
                }
                Err(_) => {}
            }
            if plot && matches!(result, Ok(_) | Err(RunError::Solver { .. })) {
                let scene = case.scene()?;
                print_steady(&scene, &write_steady(&scene, &dir)?);
                print_written(&granstokes::plot::plot_dir(&dir)?);
            }
            result.map(drop)
        }
        Command::Steady { case, out } => {
            let case = load(&case)?;
            let dir = out.unwrap_or_else(|| default_out_dir(&case));
            let scene = case.scene()?;
            print_steady(&scene, &write_steady(&scene, &dir)?);
            eprintln!("wrote {}/{{steady.csv,rhomboid.csv,scales.json}}", dir.display());
            Ok(())
        }
        Command::Scales { case, format, grids, out } => {
            let case = load(&case)?;
            if !grids.is_empty() {
                let axes = grids.iter().map(|g| GridAxis::parse(g, &case, "--grid")).collect::<Result<Vec<_>, _>>()?;
                let dir = out.unwrap_or_else(|| default_out_dir(&case).join("scales"));
                let points = granstokes::run::scales_map(&case, &axes, &dir)?;
                eprintln!("{points} points; wrote {}/scales-map.csv and sc-map, pe_sr-map (.svg, .png)", dir.display());
                return Ok(());
            }
            let scene = case.scene()?;
            let s = Scales::new(&scene.params, scene.phibar());
            match format {
                Format::Table => emit(&s.table()),
                Format::Json => emit(&format!("{}\n", serde_json::to_string_pretty(&s)?)),
            }
            Ok(())
        }
        Command::Convergence { case, cells, out } => {
            let case = load(&case)?;
            let (from, to) = cells
                .split_once("..")
                .and_then(|(a, b)| Some((a.trim().parse::<usize>().ok()?, b.trim().parse::<usize>().ok()?)))
                .ok_or_else(|| InputError::new("--cells", format!("expected FROM..TO, got `{cells}`")))?;
            let dir = out.unwrap_or_else(|| default_out_dir(&case));
            let rows = granstokes::run::convergence(&case.scene()?, from, to, &dir)?;
            eprintln!("{:>7} {:>12} {:>8} {:>12} {:>8} {:>8}", "cells", "error phi", "order", "error u_hat", "order", "steps");
            for r in &rows {
                eprintln!("{:>7} {:>12.4e} {:>8.3} {:>12.4e} {:>8.3} {:>8}", r.cells, r.error_phi, r.order_phi, r.error_u_hat, r.order_u_hat, r.steps);
            }
            eprintln!("wrote {}/convergence.csv, convergence.svg, convergence.png", dir.display());
            Ok(())
        }
        Command::Sweep { case, methods, rtol, atol_factor, reference_rtol, repeat, batch, out } => {
            let case = load(&case)?;
            batch.check()?;
            if !(reference_rtol > 0.0 && reference_rtol < 1.0) {
                return Err(InputError::new("--reference-rtol", "must lie in (0, 1)").into());
            }
            let opts = SweepOptions {
                methods: parse_methods(&methods)?,
                rtols: parse_tolerances(&rtol)?,
                atol_factor,
                reference_rtol,
                repeats: repeat,
                max_steps: batch.max_steps,
                jobs: batch.jobs,
                shard: batch.shard()?,
            };
            let dir = out.unwrap_or_else(|| default_out_dir(&case).join("sweep"));
            eprintln!(
                "granstokes sweep {}: {} cells, {} methods × {} tolerances (shard {}/{}), reference at rtol {:e}",
                case.name, case.grid.cells, opts.methods.len(), opts.rtols.len(), opts.shard.index, opts.shard.count, reference_rtol
            );
            let (rows, rec) = granstokes::sweep::sweep(&case, &opts, &dir)?;
            eprintln!(
                "reference {} ({} steps, {:.3} s) vs {}: max difference u_hat {:.2e}, phi {:.2e}",
                rec.method, rec.steps, rec.wall_seconds, rec.check_method, rec.difference_u_hat, rec.difference_phi
            );
            eprintln!("{:<18} {:>8} {:>11} {:>11} {:>10} {:>8} {:>8}  status", "method", "rtol", "err u_hat", "err phi", "wall (s)", "steps", "rhs");
            for r in &rows {
                eprintln!(
                    "{:<18} {:>8.1e} {:>11.3e} {:>11.3e} {:>10.4} {:>8} {:>8}  {}",
                    r.method, r.rtol, r.error_u_hat_max, r.error_phi_max, r.wall_seconds, r.steps, r.rhs_evals + r.rhs_evals_jac,
                    if r.ok() { "ok".to_string() } else { format!("failed at t_hat {:.3e}: {}", r.t_hat_reached, r.flag) }
                );
            }
            if opts.shard.is_whole() {
                print_written(&granstokes::plot::work_precision_chart(&dir, &rows)?);
            }
            eprintln!("wrote {}/sweep.csv", dir.display());
            Ok(())
        }
        Command::Stability { case, grids, methods, batch, out } => {
            let case = load(&case)?;
            batch.check()?;
            let axes = grids.iter().map(|g| GridAxis::parse(g, &case, "--grid")).collect::<Result<Vec<_>, _>>()?;
            let opts = StabilityOptions { axes, methods: parse_methods(&methods)?, max_steps: batch.max_steps, jobs: batch.jobs, shard: batch.shard()? };
            let dir = out.unwrap_or_else(|| default_out_dir(&case).join("stability"));
            let rows = granstokes::stability::stability(&case, &opts, &dir)?;
            let mut counts: Vec<(String, usize)> = Vec::new();
            for r in &rows {
                let key = format!("{}: {}", r.method, r.outcome);
                match counts.iter_mut().find(|(k, _)| *k == key) {
                    Some((_, n)) => *n += 1,
                    None => counts.push((key, 1)),
                }
            }
            for (k, n) in &counts {
                eprintln!("  {k:<40} {n:>5}");
            }
            if opts.shard.is_whole() {
                print_written(&granstokes::plot::stability_charts(&dir, &rows)?);
            }
            eprintln!("{} runs; wrote {}/stability.csv", rows.len(), dir.display());
            Ok(())
        }
        Command::Plot { dir } => {
            print_written(&granstokes::plot::plot_dir(&dir)?);
            Ok(())
        }
        Command::Cases => {
            for name in builtin_cases() {
                let c = Case::load(&name, &[]);
                let d = c.map(|c| c.description).unwrap_or_else(|e| format!("(invalid: {e})"));
                emit(&format!("{name:<22} {d}\n"));
            }
            Ok(())
        }
    }
}

fn print_steady(scene: &granstokes::scene::Scene, s: &granstokes::run::Steady) {
    let p = &scene.params;
    eprintln!(
        "steady state of {}: mubar p / p_w = {:.6}, u_hat(top cell) = {:.6}, phi from {:.6} to {:.6}",
        scene.name,
        s.mu_c,
        s.u[0] / p.u_w,
        s.phi.first().unwrap_or(&f64::NAN),
        s.phi.last().unwrap_or(&f64::NAN)
    );
}

/// The history table; with many output times, only the decades and the last.
fn print_history(h: &[granstokes::output::Summary]) {
    let decade = |t: f64| t > 0.0 && (t.log10() - t.log10().round()).abs() < 1e-9;
    let rows: Vec<&granstokes::output::Summary> =
        h.iter().enumerate().filter(|(k, s)| h.len() <= 12 || decade(s.t_hat) || *k + 1 == h.len()).map(|(_, s)| s).collect();
    eprintln!("{:>10} {:>12} {:>14} {:>12} {:>12} {:>12} {:>9}", "t_hat", "t (s)", "u_hat(cell 0)", "mean phi", "phi com", "phi min", "steps");
    for s in rows {
        eprintln!(
            "{:>10.3e} {:>12.4e} {:>14.6} {:>12.9} {:>12.6} {:>12.3e} {:>9}",
            s.t_hat, s.t, s.u_hat_wall_cell, s.phi_mean, s.phi_com_z_hat, s.phi_min, s.steps
        );
    }
}

fn print_stats(s: &sundials_wrap::Stats, setup: f64, integ: f64) {
    let rows: [(&str, String); 12] = [
        ("steps", s.steps.to_string()),
        ("rhs evaluations", s.rhs_evals.to_string()),
        ("  + for DQ Jacobians", s.rhs_evals_jac.to_string()),
        ("  + for the band preconditioner", s.rhs_evals_precond.to_string()),
        ("Jacobian evaluations", s.jac_evals.to_string()),
        ("linear-solver setups", s.lin_setups.to_string()),
        ("linear iterations (fails)", format!("{} ({})", s.lin_iters, s.lin_conv_fails)),
        ("nonlinear iterations (fails)", format!("{} ({})", s.nonlin_iters, s.nonlin_conv_fails)),
        ("error-test failures", s.err_test_fails.to_string()),
        ("last step, order", format!("{:.3e}, {}", s.last_step, s.last_order)),
        ("wall time set-up (s)", format!("{setup:.3}")),
        ("wall time integration (s)", format!("{integ:.3}")),
    ];
    for (k, v) in rows {
        eprintln!("  {k:<32} {v:>14}");
    }
}
