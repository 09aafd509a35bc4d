//! Output files: `profiles.csv` and `history.csv` (written and flushed at
//! each output time, so a failed run keeps what it computed), and
//! `run.json`, the record of the resolved case, the solver, its statistics
//! and the outcome; `write_rows`/`read_rows` for the CSV tables of the
//! many-run commands (sweep, stability, convergence, scaling).

use std::fs::File;
use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::RunError;
use crate::fv::Discretisation;
use crate::solve::Snapshot;

/// Writes `profiles.csv`: one row per output time and cell, each output
/// time's rows as one whole (a [`RowStream`]).
pub struct ProfileWriter {
    rows: RowStream,
}

impl ProfileWriter {
    pub fn create(dir: &Path) -> Result<Self, RunError> {
        let mut rows = RowStream::open(&dir.join("profiles.csv"), false, false)?;
        rows.write(&["t_hat", "t", "z_hat", "z", "u_hat", "u", "phi_s", "inertial_number", "mu_bar", "gamma_dot"])?;
        Ok(ProfileWriter { rows })
    }

    pub fn write(&mut self, disc: &Discretisation, s: &Snapshot) -> Result<(), RunError> {
        let p = &disc.p;
        let t = s.t_hat * p.depth / p.u_w;
        self.rows.write_all(disc.cells(&s.y).into_iter().map(|c| {
            [s.t_hat, t, c.z / p.depth, c.z, c.u_hat, c.u_hat * p.u_w, c.phi, c.inertial_number, c.mu_bar, c.gamma_dot].map(|v| format!("{v:.10e}"))
        }))
    }
}

/// Per-output-time summary of a state.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Summary {
    pub t_hat: f64,
    pub t: f64,
    /// `u_hat` of the cell next to the plate.
    pub u_hat_wall_cell: f64,
    /// Mean of `phi` (conserved).
    pub phi_mean: f64,
    /// Centre of mass of the small grains, in `z_hat`.
    pub phi_com_z_hat: f64,
    pub phi_min: f64,
    pub phi_max: f64,
    pub steps: i64,
    /// The wall friction reached, `mubar p / p_w` at the plate.
    pub wall_friction: f64,
    /// The fraction of the layer creeping, with `I < 10 I_min`
    /// ([`crate::diagnosis::creeping_fraction`]).
    pub creeping_fraction: f64,
}

impl Summary {
    pub fn of(disc: &Discretisation, s: &Snapshot) -> Self {
        let n = disc.n;
        let phis: Vec<f64> = (0..n).map(|i| disc.phi(&s.y, i)).collect();
        let total: f64 = phis.iter().sum();
        let com = if total > 0.0 {
            phis.iter().enumerate().map(|(i, p)| p * (i as f64 + 0.5) / n as f64).sum::<f64>() / total
        } else {
            f64::NAN
        };
        Summary {
            t_hat: s.t_hat,
            t: s.t_hat * disc.p.depth / disc.p.u_w,
            u_hat_wall_cell: disc.u(&s.y, 0),
            phi_mean: total / n as f64,
            phi_com_z_hat: com,
            phi_min: phis.iter().cloned().fold(f64::INFINITY, f64::min),
            phi_max: phis.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            steps: s.steps,
            wall_friction: disc.wall_friction(&s.y),
            creeping_fraction: crate::diagnosis::creeping_fraction(disc, &s.y),
        }
    }
}

/// Writes `history.csv`, a row per output time.
pub struct HistoryWriter {
    rows: RowStream,
}

impl HistoryWriter {
    pub fn create(dir: &Path) -> Result<Self, RunError> {
        Ok(HistoryWriter { rows: RowStream::open(&dir.join("history.csv"), true, false)? })
    }
    pub fn write(&mut self, s: &Summary) -> Result<(), RunError> {
        self.rows.write(s)
    }
}

/// Writes any serialisable record as pretty JSON, whole or not at all: into
/// a temporary file beside it, renamed over it when complete.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), RunError> {
    let tmp = path.with_extension("json.tmp");
    let write = || -> Result<(), RunError> {
        let mut f = std::io::BufWriter::new(File::create(&tmp)?);
        serde_json::to_writer_pretty(&mut f, value)?;
        writeln!(f)?;
        f.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)?;
        Ok(())
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        with_path(e, path)
    })
}

/// Results whose errors are to name the file they concern.
pub trait AtPath<T> {
    fn at(self, path: &Path) -> Result<T, RunError>;
}

impl<T, E: Into<RunError>> AtPath<T> for Result<T, E> {
    fn at(self, path: &Path) -> Result<T, RunError> {
        self.map_err(|e| with_path(e.into(), path))
    }
}

/// An I/O error that names the file.
fn with_path(e: RunError, path: &Path) -> RunError {
    match e {
        RunError::Io(io) => RunError::Io(std::io::Error::new(io.kind(), format!("{}: {io}", path.display()))),
        RunError::Csv(c) => RunError::Io(std::io::Error::other(format!("{}: {c}", path.display()))),
        RunError::Json(j) => RunError::Io(std::io::Error::other(format!("{}: {j}", path.display()))),
        other => other,
    }
}

/// An output directory held by one command: created if missing, locked
/// against a second granstokes writing into it at the same time (an
/// advisory lock on `.granstokes.lock`, released when this is dropped, or
/// when the process ends), and cleared of the files the command writes, so
/// that what it holds afterwards is one run's, never a mix.
pub struct OutputDir {
    _lock: File,
}

impl OutputDir {
    /// Claims `dir` for a command that writes `files` (names in `dir`).
    pub fn claim(dir: &Path, files: &[&str]) -> Result<OutputDir, RunError> {
        std::fs::create_dir_all(dir).map_err(|e| with_path(e.into(), dir))?;
        let lock_path = dir.join(".granstokes.lock");
        let lock = File::options().create(true).truncate(false).write(true).open(&lock_path).map_err(|e| with_path(e.into(), &lock_path))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(crate::error::InputError::new(
                    "--out",
                    format!("{} is in use by another granstokes command (wait for it, or choose another --out)", dir.display()),
                )
                .into())
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(with_path(e.into(), &lock_path)),
        }
        for f in files {
            let path = dir.join(f);
            match std::fs::remove_file(&path) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(with_path(e.into(), &path)),
            }
        }
        Ok(OutputDir { _lock: lock })
    }
}

/// Writes rows of named columns as CSV.
pub fn write_columns(path: &Path, names: &[&str], columns: &[&[f64]]) -> Result<(), RunError> {
    write_columns_unnamed(path, names, columns).at(path)
}

fn write_columns_unnamed(path: &Path, names: &[&str], columns: &[&[f64]]) -> Result<(), RunError> {
    let mut w = csv::Writer::from_path(path)?;
    w.write_record(names)?;
    let rows = columns.first().map_or(0, |c| c.len());
    for r in 0..rows {
        w.write_record(columns.iter().map(|c| format!("{:.12e}", c[r])))?;
    }
    w.flush()?;
    Ok(())
}

/// Writes rows as CSV, with or without the header line.
pub fn write_rows<T: Serialize>(path: &Path, rows: &[T], header: bool) -> Result<(), RunError> {
    let mut w = csv::WriterBuilder::new().has_headers(header).from_path(path).at(path)?;
    for r in rows {
        w.serialize(r).at(path)?;
    }
    w.flush().at(path)?;
    Ok(())
}

/// A CSV table that grows by whole rows: each call's rows go to the file
/// in one write, and a write that fails (a full disk) is cut back to the
/// rows before it, so that the file never ends in a partial row.
pub struct RowStream {
    file: File,
    /// The length of the file's whole rows.
    len: u64,
    path: std::path::PathBuf,
    /// The header is still to be written (with the first rows).
    header: bool,
}

impl RowStream {
    /// Starts `path` afresh (with the header of the rows' fields if
    /// `header`), or, with `append`, adds to what it holds (no second header).
    pub fn open(path: &Path, header: bool, append: bool) -> Result<RowStream, RunError> {
        let file = if append { File::options().append(true).create(true).open(path) } else { File::create(path) };
        let file = file.at(path)?;
        let len = file.metadata().at(path)?.len();
        Ok(RowStream { file, len, path: path.to_path_buf(), header: header && len == 0 })
    }

    /// Writes one row.
    pub fn write<T: Serialize>(&mut self, row: &T) -> Result<(), RunError> {
        self.write_all(std::iter::once(row))
    }

    /// Writes rows, all or none.
    pub fn write_all<T: Serialize>(&mut self, rows: impl IntoIterator<Item = T>) -> Result<(), RunError> {
        let mut w = csv::WriterBuilder::new().has_headers(self.header).from_writer(Vec::new());
        for r in rows {
            w.serialize(r).at(&self.path)?;
        }
        let bytes = w.into_inner().map_err(|e| RunError::Io(std::io::Error::other(e.to_string()))).at(&self.path)?;
        if let Err(e) = self.file.write_all(&bytes) {
            // Back to the whole rows (the space a partial row took is freed).
            let _ = self.file.set_len(self.len);
            return Err(with_path(e.into(), &self.path));
        }
        self.len += bytes.len() as u64;
        self.header = false;
        Ok(())
    }
}

/// The rows already in `path` (for `--resume`): none when it does not
/// exist; `header` says whether its first line names the columns.
pub fn read_existing_rows<T: for<'de> Deserialize<'de>>(path: &Path, header: bool) -> Result<Vec<T>, RunError> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let mut r = csv::ReaderBuilder::new().has_headers(header).from_path(path).map_err(|e| with_path(e.into(), path))?;
    let rows = r.deserialize().collect::<Result<Vec<T>, _>>().map_err(|e| with_path(e.into(), path))?;
    Ok(rows)
}

/// Reads rows written by [`write_rows`] (with the header).
pub fn read_rows<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<T>, RunError> {
    let mut r = csv::Reader::from_path(path).at(path)?;
    r.deserialize().collect::<Result<Vec<T>, _>>().at(path)
}

/// Reads the named columns of a CSV file.
pub fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>, RunError> {
    let mut r = csv::Reader::from_path(path).at(path)?;
    let header = r.headers().at(path)?.clone();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| {
            header.iter().position(|h| h == *n).ok_or_else(|| crate::error::InputError::new(path.display().to_string(), format!("no column `{n}`")))
        })
        .collect::<Result<_, _>>()?;
    let mut cols = vec![Vec::new(); names.len()];
    for rec in r.records() {
        let rec = rec.at(path)?;
        for (c, &i) in cols.iter_mut().zip(&idx) {
            let v = rec.get(i).unwrap_or("").trim();
            c.push(v.parse::<f64>().unwrap_or(f64::NAN));
        }
    }
    Ok(cols)
}
