//! `granstokes plot DIR`: redraws, from the files alone, every chart that a
//! command's files in `DIR` allow (each command draws its own charts; this
//! only finds the files and re-reads them), as SVG and PNG:
//!
//! - `profiles.csv` (with `steady.csv`, `rhomboid.csv`) → `run`'s charts;
//! - `convergence.csv` → `convergence`;
//! - `sweep.csv` → `work-precision`;
//! - `stability.csv` → `stability-<method>` or `stability`;
//! - `scales-map.csv` → `sc-map`, `pe_sr-map` (figure 7).

use std::path::{Path, PathBuf};

use super::{convergence, print_written, run, scales, stability, sweep};
use crate::integration::{InputError, RunError};
use crate::io::read_rows;

/// `granstokes plot`'s options.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The directory.
    pub dir: PathBuf,
}

/// Runs the command.
pub fn execute(args: &Args) -> Result<(), RunError> {
    print_written(&plot_dir(&args.dir)?);
    Ok(())
}

/// Every chart the files in `dir` allow; returns the files written. A
/// directory with none of the files, or none at all, is an input error.
pub fn plot_dir(dir: &Path) -> Result<Vec<PathBuf>, RunError> {
    if !dir.is_dir() {
        return Err(InputError::new("DIR", format!("{} is not a directory", dir.display())).into());
    }
    let has = |f: &str| dir.join(f).exists();
    // A table with a header and no rows (a map whose points were all
    // interrupted, or an empty shard) draws nothing, and says so.
    let empty = |f: &str| std::fs::read_to_string(dir.join(f)).is_ok_and(|t| t.lines().filter(|l| !l.trim().is_empty()).count() <= 1);
    let mut written = Vec::new();
    let mut rowless = Vec::new();
    for f in ["profiles.csv", "convergence.csv", "sweep.csv", "stability.csv", "scales-map.csv"] {
        if has(f) && empty(f) {
            rowless.push(f);
        }
    }
    let has = |f: &str| has(f) && !rowless.contains(&f);
    if has("profiles.csv") {
        written.extend(run::charts(dir)?);
    }
    if has("convergence.csv") {
        written.extend(convergence::chart(dir, &read_rows(&dir.join("convergence.csv"))?)?);
    }
    if has("sweep.csv") {
        written.extend(sweep::chart(dir, &read_rows(&dir.join("sweep.csv"))?)?);
    }
    if has("stability.csv") {
        written.extend(stability::charts(dir, &read_rows(&dir.join("stability.csv"))?)?);
    }
    if has("scales-map.csv") {
        written.extend(scales::charts(dir)?);
    }
    if written.is_empty() && !rowless.is_empty() {
        return Err(InputError::new("DIR", format!("{}: {} has no rows to draw", dir.display(), rowless.join(", "))).into());
    }
    if written.is_empty() {
        return Err(InputError::new(
            "DIR",
            format!("{} has none of profiles.csv, convergence.csv, sweep.csv, stability.csv, scales-map.csv", dir.display()),
        )
        .into());
    }
    Ok(written)
}
