//! The `granstokes` command line: raw arguments (clap) → a validated case →
//! the command's work (src/run.rs) → files and a summary. Progress and
//! summaries go to stderr, data to files (or stdout for `scales`, `cases`).
//! Exit codes: 0 ok, 1 solver or output failure, 2 bad input.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use granstokes::case::{builtin_cases, parse_set, Case};
use granstokes::error::{InputError, RunError};
use granstokes::params::Params;
use granstokes::run::{default_out_dir, phibar, run_case, write_steady};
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
    },
    /// The exact steady state by quadrature (MODEL.md §4), no time stepping;
    /// writes steady.csv (with the paper's (3.4) variant as u_hat_paper34),
    /// rhomboid.csv and scales.json.
    Steady {
        #[command(flatten)]
        case: CaseArgs,
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print the time scales and numbers of MODEL.md §5 (h, A_reg, t_gamma,
    /// t_nu, t_f, t_D, Sc, Pe_sr).
    Scales {
        #[command(flatten)]
        case: CaseArgs,
        #[arg(long, value_enum, default_value_t = Format::Table)]
        format: Format,
    },
    /// The error against the exact steady state (MODEL.md §4) as the grid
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
        Command::Run { case, out } => {
            let case = load(&case)?;
            let dir = out.unwrap_or_else(|| default_out_dir(&case));
            eprintln!(
                "granstokes run {}: {} cells, model {:?}, {:?} + {:?} ({:?} Jacobian), rtol {:e}, atol {:e}",
                case.name, case.grid.cells, case.resolved_model(), case.solver.integrator, case.solver.linear_solver,
                case.solver.jacobian, case.solver.rtol, case.solver.atol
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
            result.map(drop)
        }
        Command::Steady { case, out } => {
            let case = load(&case)?;
            let dir = out.unwrap_or_else(|| default_out_dir(&case));
            let s = write_steady(&case, &dir)?;
            let p = Params::new(&case);
            eprintln!(
                "steady state of {}: mubar p / p_w = {:.6}, u_hat(top cell) = {:.6}, phi from {:.6} to {:.6}",
                case.name,
                s.mu_c,
                s.u[0] / p.u_w,
                s.phi.first().unwrap_or(&f64::NAN),
                s.phi.last().unwrap_or(&f64::NAN)
            );
            eprintln!("wrote {}/{{steady.csv,rhomboid.csv,scales.json}}", dir.display());
            Ok(())
        }
        Command::Scales { case, format } => {
            let case = load(&case)?;
            let s = Scales::new(&Params::new(&case), phibar(&case));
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
            let rows = granstokes::run::convergence(&case, from, to, &dir)?;
            eprintln!("{:>7} {:>12} {:>8} {:>12} {:>8} {:>8}", "cells", "error phi", "order", "error u_hat", "order", "steps");
            for r in &rows {
                eprintln!("{:>7} {:>12.4e} {:>8.3} {:>12.4e} {:>8.3} {:>8}", r.cells, r.error_phi, r.order_phi, r.error_u_hat, r.order_u_hat, r.steps);
            }
            eprintln!("wrote {}/convergence.csv", dir.display());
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

fn print_history(h: &[granstokes::output::Summary]) {
    eprintln!("{:>10} {:>12} {:>14} {:>12} {:>12} {:>12} {:>9}", "t_hat", "t (s)", "u_hat(cell 0)", "mean phi", "phi com", "phi min", "steps");
    for s in h {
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
