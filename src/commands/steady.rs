//! `granstokes steady`: the exact steady state of docs/model.md §4 by
//! quadrature, no time stepping. Writes `steady.csv` (with the paper's
//! (3.4) friction form beside the exact one, labelled `u_hat_paper34`),
//! `rhomboid.csv` (figure 6a: the velocity for the graded and inverse step
//! profiles, and the steady one) and `scales.json`.

use std::path::{Path, PathBuf};

use super::{default_out_dir, CaseArgs};
use crate::error::RunError;
use crate::oracle::{rhomboid, steady_state, Steady};
use crate::output::{write_columns, write_json, OutputDir};
use crate::scales::Scales;
use crate::scene::Scene;

/// `granstokes steady`'s options.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Output directory (default out/<case name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The files `steady` writes (a new one replaces them).
pub const STEADY_FILES: &[&str] = &["steady.csv", "rhomboid.csv", "scales.json"];

/// Runs the command.
pub fn execute(args: &Args) -> Result<(), RunError> {
    let case = args.case.load()?;
    let dir = args.out.clone().unwrap_or_else(|| default_out_dir(&case));
    let scene = case.scene()?;
    let _claimed = OutputDir::claim(&dir, STEADY_FILES)?;
    print_steady(&scene, &write_steady(&scene, &dir)?);
    eprintln!("wrote {}/{{steady.csv,rhomboid.csv,scales.json}}", dir.display());
    Ok(())
}

/// `granstokes steady`: writes steady.csv, rhomboid.csv and scales.json.
pub fn write_steady(scene: &Scene, out_dir: &Path) -> Result<Steady, RunError> {
    std::fs::create_dir_all(out_dir)?;
    let p = &scene.params;
    let s = steady_state(scene);
    let bad = |v: &[f64]| v.iter().position(|x| !x.is_finite());
    for (name, v) in [("phi_s", &s.phi), ("u", &s.u), ("u_paper34", &s.u_paper34)] {
        if let Some(k) = bad(v) {
            return Err(RunError::NonFinite(format!(
                "the steady state is not finite: {name} = {} at z = {:e} m (cell {k}); nothing was written",
                v[k], s.z[k]
            )));
        }
    }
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

/// The one-line summary of a steady state, on stderr.
pub fn print_steady(scene: &Scene, s: &Steady) {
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
