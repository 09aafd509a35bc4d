//! `granstokes steady`: the exact steady state of docs/model.md §4 by
//! quadrature, no time stepping. Writes `steady.csv` (with the paper's
//! (3.4) friction form beside the exact one, labelled `u_hat_paper34`),
//! `rhomboid.csv` (figure 6a: the velocity for the graded and inverse step
//! profiles, and the steady one) and `scales.json`.

use std::path::{Path, PathBuf};

use super::{default_out_dir, CaseArgs};
use crate::integration::RunError;
use crate::integration::{rhomboid, steady_state, Steady};
use crate::io::{write_columns, write_json, OutputDir};
use crate::physics::Scales;
use crate::integration::Scene;

/// `granstokes steady`'s options.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Output directory (default out/<case name>/steady).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The files `steady` writes (a new one replaces them).
pub const STEADY_FILES: &[&str] = &["steady.csv", "rhomboid.csv", "scales.json"];

/// Runs the command.
pub fn execute(args: &Args) -> Result<(), RunError> {
    let case = args.case.load()?;
    let dir = args.out.clone().unwrap_or_else(|| default_out_dir(&case).join("steady"));
    let scene = case.scene()?;
    let _claimed = OutputDir::claim(&dir, STEADY_FILES)?;
    crate::commands::interrupt::install()?;
    print_steady(&scene, &write_steady(&scene, &dir)?);
    crate::say!("wrote {}/{{steady.csv,rhomboid.csv,scales.json}}", dir.display());
    Ok(())
}

/// Grids from which `steady` says on stderr that it is computing (the
/// quadrature takes about a second per 10 000 cells).
const SAY_FROM_CELLS: usize = 20_000;

/// Runs `work` on a thread of its own while watching for SIGINT or
/// SIGTERM (`commands::interrupt`): a signal returns at once, as interrupted
/// (what `work` would have written is not written; the process then ends).
pub fn interruptible<T: Send + 'static>(work: impl FnOnce() -> T + Send + 'static) -> Result<T, RunError> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(work());
    });
    loop {
        match rx.recv_timeout(std::time::Duration::from_millis(20)) {
            Ok(v) => return Ok(v),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                if let Some(signal) = crate::commands::interrupt::received() {
                    return Err(RunError::Interrupted { signal });
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(RunError::NonFinite("the steady-state quadrature stopped without a result".into()))
            }
        }
    }
}

/// `granstokes steady`: writes steady.csv, rhomboid.csv and scales.json,
/// each whole, after the whole steady state is computed (a signal during
/// the computation writes none of them).
pub fn write_steady(scene: &Scene, out_dir: &Path) -> Result<Steady, RunError> {
    std::fs::create_dir_all(out_dir)?;
    let p = &scene.params;
    if scene.cells >= SAY_FROM_CELLS {
        crate::say!("granstokes: the exact steady state on {} cells (about {:.0} s; Ctrl-C stops it)", scene.cells, scene.cells as f64 / 1e4);
    }
    let owned = scene.clone();
    let (s, rhomb) = interruptible(move || {
        let s = steady_state(&owned);
        let r = rhomboid(&owned, &s.z);
        (s, r)
    })?;
    let s = s.finite()?;
    let zh: Vec<f64> = s.z.iter().map(|z| z / p.depth).collect();
    let uh: Vec<f64> = s.u.iter().map(|u| u / p.u_w).collect();
    let uh34: Vec<f64> = s.u_paper34.iter().map(|u| u / p.u_w).collect();
    let u34: Vec<f64> = s.u_paper34.clone();
    write_columns(
        &out_dir.join("steady.csv"),
        &["z_hat", "z", "phi_s", "u_hat", "u", "u_hat_paper34", "u_paper34"],
        &[&zh, &s.z, &s.phi, &uh, &s.u, &uh34, &u34],
    )?;
    let (g, inv) = rhomb;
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

/// The one-line summary of a steady state, on stderr.
pub fn print_steady(scene: &Scene, s: &Steady) {
    let p = &scene.params;
    crate::say!(
        "steady state of {}: mubar p / p_w = {:.6}, u_hat(top cell) = {:.6}, phi from {:.6} to {:.6}",
        scene.name,
        s.mu_c,
        s.u[0] / p.u_w,
        s.phi.first().unwrap_or(&f64::NAN),
        s.phi.last().unwrap_or(&f64::NAN)
    );
}
