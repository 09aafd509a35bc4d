//! Output files: `profiles.csv` and `history.csv` (written and flushed at
//! each output time, so a failed run keeps what it computed), and
//! `run.json`, the record of the resolved case, the solver, its statistics
//! and the outcome; `write_rows`/`read_rows` for the CSV tables of the
//! many-run commands (sweep, stability, convergence, scaling).

use std::fs::File;
use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::integration::RunError;
use crate::physics::Discretisation;
use crate::integration::Snapshot;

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
        let t = p.seconds(s.t_hat);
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
    /// Centre of mass of the small grains, in `z_hat`; absent (an empty
    /// field, `null` in run.json) where there are no small grains.
    pub phi_com_z_hat: Option<f64>,
    pub phi_min: f64,
    pub phi_max: f64,
    pub steps: i64,
    /// The wall friction reached, `mubar p / p_w` at the plate; absent
    /// where the model solves no momentum (`segregation`).
    pub wall_friction: Option<f64>,
    /// The fraction of the layer creeping, with `I < 10 I_min`
    /// ([`crate::integration::creeping_fraction`]).
    pub creeping_fraction: f64,
}

impl Summary {
    pub fn of(disc: &Discretisation, s: &Snapshot) -> Self {
        let n = disc.n;
        let phis: Vec<f64> = (0..n).map(|i| disc.phi(&s.y, i)).collect();
        let total: f64 = phis.iter().sum();
        let com = (total > 0.0).then(|| phis.iter().enumerate().map(|(i, p)| p * (i as f64 + 0.5) / n as f64).sum::<f64>() / total);
        Summary {
            t_hat: s.t_hat,
            t: disc.p.seconds(s.t_hat),
            u_hat_wall_cell: disc.u(&s.y, 0),
            phi_mean: total / n as f64,
            phi_com_z_hat: com,
            phi_min: phis.iter().cloned().fold(f64::INFINITY, f64::min),
            phi_max: phis.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            steps: s.steps,
            wall_friction: Some(disc.wall_friction(&s.y)).filter(|v| !v.is_nan()),
            creeping_fraction: crate::integration::creeping_fraction(disc, &s.y),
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

/// Writes any serialisable record as pretty JSON, whole or not at all.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), RunError> {
    write_whole(path, |tmp| -> Result<(), RunError> {
        let mut f = std::io::BufWriter::new(File::create(tmp)?);
        serde_json::to_writer_pretty(&mut f, value)?;
        writeln!(f)?;
        f.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        Ok(())
    })
}

/// The temporary file beside `path` that [`write_whole`] writes first: a
/// hidden name with `path`'s extension (`.profiles.tmp.png`), so that a
/// writer that picks its format by the extension picks the same.
pub fn temporary_beside(path: &Path) -> std::path::PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    path.with_file_name(format!(".{stem}.tmp{ext}"))
}

/// Writes `path` whole or not at all: `write` fills a temporary file
/// beside it, which is renamed over `path` when complete and removed when
/// not (a full disk leaves the previous file, or none, never a part).
pub fn write_whole<E: Into<RunError>>(path: &Path, write: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), RunError> {
    let tmp = temporary_beside(path);
    let done = write(&tmp).map_err(Into::into).and_then(|()| std::fs::rename(&tmp, path).map_err(RunError::from));
    done.map_err(|e| {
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
    /// Claims `dir` for a command that writes `files` (names in `dir`; a
    /// name with a `*` stands for every name of that form, as
    /// `stability-*.svg`). A `dir` that is not a directory (a file, a
    /// dangling link, a device) is bad input naming `--out`.
    pub fn claim(dir: &Path, files: &[&str]) -> Result<OutputDir, RunError> {
        check_out_dir(dir)?;
        std::fs::create_dir_all(dir).map_err(|e| with_path(e.into(), dir))?;
        let lock_path = dir.join(".granstokes.lock");
        let lock = File::options().create(true).truncate(false).write(true).open(&lock_path).map_err(|e| with_path(e.into(), &lock_path))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(crate::integration::InputError::new(
                    "--out",
                    format!("{} is in use by another granstokes command (wait for it, or choose another --out)", dir.display()),
                )
                .into())
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(with_path(e.into(), &lock_path)),
        }
        let mut paths: Vec<std::path::PathBuf> = files.iter().filter(|f| !f.contains('*')).map(|f| dir.join(f)).collect();
        let patterns: Vec<(&str, &str)> = files.iter().filter_map(|f| f.split_once('*')).collect();
        if !patterns.is_empty() {
            for e in std::fs::read_dir(dir).map_err(|e| with_path(e.into(), dir))? {
                let name = e.map_err(|e| with_path(e.into(), dir))?.file_name().to_string_lossy().into_owned();
                if patterns.iter().any(|(a, b)| name.len() >= a.len() + b.len() && name.starts_with(a) && name.ends_with(b)) {
                    paths.push(dir.join(name));
                }
            }
        }
        for path in paths {
            match std::fs::remove_file(&path) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(with_path(e.into(), &path)),
            }
        }
        Ok(OutputDir { _lock: lock })
    }
}

/// `dir` is a directory, or nothing yet (it is created): anything else
/// that a path can name is bad input for `--out`.
pub fn check_out_dir(dir: &Path) -> Result<(), crate::integration::InputError> {
    let bad = |why: &str| crate::integration::InputError::new("--out", format!("{}: {why}", dir.display()));
    match (std::fs::symlink_metadata(dir), std::fs::metadata(dir)) {
        (Err(_), _) => {
            // Nothing there: its nearest existing ancestor must be a directory.
            match dir.ancestors().skip(1).find(|a| !a.as_os_str().is_empty() && std::fs::symlink_metadata(a).is_ok()) {
                Some(a) if !a.is_dir() => Err(bad(&format!("{} is not a directory", a.display()))),
                _ => Ok(()),
            }
        }
        (Ok(_), Err(_)) => Err(bad("is a link to nothing")),
        (Ok(_), Ok(m)) if !m.is_dir() => Err(bad("exists and is not a directory")),
        _ => Ok(()),
    }
}

/// Writes rows of named columns as CSV, whole or not at all.
pub fn write_columns(path: &Path, names: &[&str], columns: &[&[f64]]) -> Result<(), RunError> {
    write_whole(path, |tmp| write_columns_unnamed(tmp, names, columns))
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

/// Writes rows as CSV, with or without the header line, whole or not at all.
pub fn write_rows<T: Serialize>(path: &Path, rows: &[T], header: bool) -> Result<(), RunError> {
    write_whole(path, |tmp| -> Result<(), RunError> {
        let mut w = csv::WriterBuilder::new().has_headers(header).from_path(tmp)?;
        for r in rows {
            w.serialize(r)?;
        }
        w.flush()?;
        Ok(())
    })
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

    /// Writes the header line (the names of `template`'s fields) if it is
    /// still to be written, so that a table with no rows still names its
    /// columns.
    pub fn write_header<T: Serialize>(&mut self, template: &T) -> Result<(), RunError> {
        if !self.header {
            return Ok(());
        }
        let line = header_line(template).at(&self.path)?;
        self.append(&line)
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
        self.append(&bytes)
    }

    /// Appends whole lines in one write; a write that fails is cut back to
    /// the lines before it (the space a partial line took is freed).
    fn append(&mut self, bytes: &[u8]) -> Result<(), RunError> {
        if let Err(e) = self.file.write_all(bytes) {
            let _ = self.file.set_len(self.len);
            return Err(with_path(e.into(), &self.path));
        }
        self.len += bytes.len() as u64;
        self.header = false;
        Ok(())
    }
}

/// The CSV header line of a record type, from one of its values.
fn header_line<T: Serialize>(template: &T) -> Result<Vec<u8>, RunError> {
    let mut w = csv::WriterBuilder::new().has_headers(true).from_writer(Vec::new());
    w.serialize(template)?;
    let bytes = w.into_inner().map_err(|e| RunError::Io(std::io::Error::other(e.to_string())))?;
    let end = bytes.iter().position(|b| *b == b'\n').map_or(bytes.len(), |k| k + 1);
    Ok(bytes[..end].to_vec())
}

/// The rows already in `path` (for `--resume`): none when it does not
/// exist; `header` says whether its first line names the columns (and it
/// must name `T`'s). A last line without its newline is a row cut short
/// (by a crash or a full disk): it is removed from the file, and said so on
/// stderr, so that no row is glued onto it. A file that does not read as
/// `T`'s rows is refused (exit 2), naming the row.
pub fn read_existing_rows<T: Default + Serialize + for<'de> Deserialize<'de>>(path: &Path, header: bool) -> Result<Vec<T>, RunError> {
    let mut bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(with_path(e.into(), path)),
    };
    if !bytes.is_empty() && !bytes.ends_with(b"\n") {
        let whole = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |k| k + 1);
        File::options().write(true).open(path).and_then(|f| f.set_len(whole as u64)).map_err(|e| with_path(e.into(), path))?;
        crate::say!("granstokes: {}: removed a last row cut short ({} bytes without a newline)", path.display(), bytes.len() - whole);
        bytes.truncate(whole);
    }
    let refuse = |why: String| -> RunError {
        crate::integration::InputError::new("--resume", format!("{}: {why}; it is not a table this command wrote: run without --resume", path.display())).into()
    };
    if header && !bytes.is_empty() {
        let want = header_line(&T::default())?;
        let have = &bytes[..bytes.iter().position(|b| *b == b'\n').map_or(bytes.len(), |k| k + 1)];
        if have != want.as_slice() {
            return Err(refuse("its header is not this command's".into()));
        }
    }
    let mut r = csv::ReaderBuilder::new().has_headers(header).from_reader(bytes.as_slice());
    let mut rows = Vec::new();
    for (k, row) in r.deserialize().enumerate() {
        rows.push(row.map_err(|e: csv::Error| refuse(format!("row {}: {}", k + 1 + header as usize, crate::io::clip(&e.to_string(), 120))))?);
    }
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
            header.iter().position(|h| h == *n).ok_or_else(|| crate::integration::InputError::new(path.display().to_string(), format!("no column `{n}`")))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default, Serialize, Deserialize, PartialEq, Debug)]
    struct Row {
        a: f64,
        b: String,
    }

    fn dir(tag: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("granstokes-output-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_write_that_fails_leaves_the_previous_file_and_no_part() {
        let d = dir("whole");
        let p = d.join("t.csv");
        std::fs::write(&p, "old\n").unwrap();
        let r = write_whole(&p, |tmp| -> Result<(), RunError> {
            std::fs::write(tmp, "half a ro")?;
            Err(std::io::Error::other("no space left").into())
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old\n");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1, "the temporary file is removed");
        write_rows(&p, &[Row { a: 1.0, b: "x".into() }], true).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "a,b\n1.0,x\n");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn resumed_tables_drop_a_row_cut_short_and_refuse_foreign_ones() {
        let d = dir("resume");
        let p = d.join("t.csv");
        std::fs::write(&p, "a,b\n1.0,x\n2.0,y").unwrap();
        let rows: Vec<Row> = read_existing_rows(&p, true).unwrap();
        assert_eq!(rows, vec![Row { a: 1.0, b: "x".into() }]);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "a,b\n1.0,x\n", "the cut row is gone from the file");
        std::fs::write(&p, "a,c\n1.0,x\n").unwrap();
        let e = read_existing_rows::<Row>(&p, true).unwrap_err();
        assert!(e.to_string().contains("--resume") && e.to_string().contains("header"), "{e}");
        std::fs::write(&p, "a,b\nnot a number,x\n").unwrap();
        assert!(read_existing_rows::<Row>(&p, true).unwrap_err().to_string().contains("row 2"));
        // An empty table's stream writes its header before any row.
        std::fs::remove_file(&p).unwrap();
        let mut s = RowStream::open(&p, true, true).unwrap();
        s.write_header(&Row::default()).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "a,b\n");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn an_out_dir_must_be_a_directory_or_nothing() {
        let d = dir("out");
        std::fs::write(d.join("file"), "").unwrap();
        std::os::unix::fs::symlink(d.join("nowhere"), d.join("dangling")).unwrap();
        for bad in [d.join("file"), d.join("dangling"), d.join("file/sub"), "/dev/null".into()] {
            let e = check_out_dir(&bad).unwrap_err();
            assert_eq!(e.key, "--out", "{}", bad.display());
        }
        assert!(check_out_dir(&d).is_ok() && check_out_dir(&d.join("new/deeper")).is_ok());
        let _ = std::fs::remove_dir_all(&d);
    }
}
