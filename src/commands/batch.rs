//! What the many-run commands (`sweep`, `stability`, `scales --grid`)
//! share: parameter axes `KEY=FROM..TO:COUNT`, tolerance ranges, the
//! `--shard i/n` split, and running independent cases in parallel (rayon)
//! with a progress bar on stderr (indicatif; hidden when stderr is not a
//! terminal).
//!
//! Every run builds its own SUNDIALS context, so runs share no solver state.

use std::ops::Range;

use indicatif::{ProgressBar, ProgressStyle};

use serde::{Deserialize, Serialize};

use crate::io::Case;
use crate::integration::{InputError, RunError};
use crate::integration::{cores, effective_jobs};
use crate::io::{read_existing_rows, write_json, OutputDir, RowStream};

/// One axis of a parameter grid: a dotted case key and its values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GridAxis {
    pub key: String,
    pub values: Vec<f64>,
    /// The key is an integer field (e.g. `grid.cells`): values are rounded.
    #[serde(skip)]
    pub integer: bool,
    #[serde(skip)]
    pub log: bool,
}

impl GridAxis {
    /// Parses `KEY=FROM..TO:COUNT` or `KEY=FROM..TO:COUNT:log` (COUNT values,
    /// evenly spaced, or evenly in log for `:log`), checking the key against
    /// `case` (the flag is named in errors as `flag`). The values of an
    /// integer key are rounded, and values that round to the same whole
    /// number are run once (said on stderr).
    pub fn parse(spec: &str, case: &Case, flag: &str) -> Result<GridAxis, InputError> {
        let bad = |why: String| InputError::new(flag, format!("`{spec}`: {why}"));
        let (key, range) = spec.split_once('=').ok_or_else(|| bad("expected KEY=FROM..TO:COUNT".into()))?;
        let key = key.trim().to_string();
        let mut parts = range.split(':');
        let span = parts.next().unwrap_or_default();
        let count = parts.next().ok_or_else(|| bad("expected FROM..TO:COUNT".into()))?;
        let log = match parts.next() {
            None => false,
            Some("log") => true,
            Some(o) => return Err(bad(format!("unknown spacing `{o}` (only `log`)"))),
        };
        let (from, to) = span.split_once("..").ok_or_else(|| bad("expected FROM..TO".into()))?;
        let num = |s: &str| match s.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(bad(format!("`{s}` is not a finite number"))),
        };
        let (from, to) = (num(from)?, num(to)?);
        let count: usize = count.trim().parse().map_err(|_| bad(format!("COUNT `{count}` is not a whole number")))?;
        if !(1..=10_000).contains(&count) {
            return Err(bad("COUNT must be 1 to 10 000".into()));
        }
        if log && (from <= 0.0 || to <= 0.0) {
            return Err(bad("a log axis needs positive ends".into()));
        }
        let _ = case;
        let integer = match crate::io::key(&key) {
            Some(k) if k.numeric.is_some() => k.integer(),
            Some(_) => return Err(bad(format!("`{key}` is not a numeric key"))),
            None => return Err(bad(format!("`{key}` is not a case key (docs/cases.md lists them)"))),
        };
        let mut values: Vec<f64> = spaced(from, to, count, log);
        if integer {
            if values.iter().any(|v| v.abs() > 1e15) {
                return Err(bad(format!("`{key}` is a whole number of at most 1e15")));
            }
            values = values.into_iter().map(f64::round).collect();
            let mut seen = Vec::new();
            values.retain(|v| if seen.contains(v) { false } else { seen.push(*v); true });
            if values.len() < count {
                crate::say!("granstokes: {flag} {spec}: {} distinct whole values of {count} asked ({key} is a whole number)", values.len());
            }
        }
        Ok(GridAxis { key, values, integer, log })
    }

    /// The key and value `v` for [`Case::with_numbers`].
    pub fn at(&self, v: f64) -> (&str, f64) {
        (self.key.as_str(), if self.integer { v.round() } else { v })
    }
}

/// `count` values from `from` to `to` inclusive, evenly or log-evenly spaced.
/// Each is the weighted mean `(from (m - k) + to k) / m` (so a value the
/// range passes through exactly, such as 0 in `-0.01..0.02:4`, is exact),
/// rounded to 12 significant digits (so `-0.1..0.1:9` gives -0.075, not
/// -0.07500000000000001), and a value below 1e-12 of the ends' size is 0.
pub fn spaced(from: f64, to: f64, count: usize, log: bool) -> Vec<f64> {
    if count == 1 {
        return vec![from];
    }
    let m = (count - 1) as f64;
    let size = from.abs().max(to.abs());
    let round = |v: f64| if v.abs() < 1e-12 * size { 0.0 } else { format!("{v:.11e}").parse::<f64>().unwrap_or(v) };
    (0..count)
        .map(|k| {
            let k = k as f64;
            if log {
                10f64.powf((from.log10() * (m - k) + to.log10() * k) / m)
            } else {
                (from * (m - k) + to * k) / m
            }
        })
        .map(|v| if log { format!("{v:.11e}").parse::<f64>().unwrap_or(v) } else { round(v) })
        .collect()
}

/// Tolerances `FROM..TO` (one per decade) or `FROM..TO:COUNT` (log-spaced).
pub fn parse_tolerances(spec: &str) -> Result<Vec<f64>, InputError> {
    let bad = |why: &str| InputError::new("--rtol", format!("`{spec}`: {why}"));
    let (span, count) = match spec.split_once(':') {
        Some((s, c)) => (s, Some(c.trim().parse::<usize>().map_err(|_| bad("COUNT is not a whole number"))?)),
        None => (spec, None),
    };
    let (a, b) = match span.split_once("..") {
        Some((a, b)) => (a, b),
        None => (span, span),
    };
    let num = |s: &str| s.trim().parse::<f64>().map_err(|_| bad("expected FROM..TO, e.g. 1e-3..1e-10"));
    let (a, b) = (num(a)?, num(b)?);
    // Each tolerance is then checked as a case's `solver.rtol` is.
    if !(a > 0.0 && b > 0.0 && a.is_finite() && b.is_finite()) {
        return Err(bad("tolerances are positive numbers"));
    }
    let count = count.unwrap_or_else(|| ((a.log10() - b.log10()).abs().round() as usize) + 1);
    if !(1..=1000).contains(&count) {
        return Err(bad("COUNT must be 1 to 1000"));
    }
    Ok(spaced(a, b, count, true))
}

/// `--shard i/n`: the i-th (1-based) of n contiguous, disjoint parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

/// The most parts a map may be split into (`--shard`).
pub const MAX_SHARDS: usize = 1_000_000;

impl Shard {
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    pub fn parse(spec: &str) -> Result<Shard, InputError> {
        if spec == "slurm" {
            return Shard::from_slurm(|k| std::env::var(k).ok());
        }
        let bad = |why: &str| InputError::new("--shard", format!("`{}`: {why}", crate::io::clip(spec, 40)));
        let (i, n) = spec.split_once('/').ok_or_else(|| bad("expected i/n with 1 <= i <= n"))?;
        let whole = |s: &str| s.trim().parse::<u128>().map_err(|_| bad("expected i/n with whole numbers 1 <= i <= n"));
        let (index, count) = (whole(i)?, whole(n)?);
        if count > MAX_SHARDS as u128 {
            return Err(bad(&format!("at most {MAX_SHARDS} parts")));
        }
        if index == 0 || count == 0 || index > count {
            return Err(bad("expected i/n with 1 <= i <= n"));
        }
        Ok(Shard { index: index as usize, count: count as usize })
    }

    /// `--shard slurm`: the part a Slurm job array's task is, from the
    /// environment `var` reads: `i = SLURM_ARRAY_TASK_ID -
    /// SLURM_ARRAY_TASK_MIN + 1` of `n = SLURM_ARRAY_TASK_COUNT`. An array
    /// with a step other than 1 (`SLURM_ARRAY_TASK_STEP`, or `MAX - MIN + 1`
    /// other than the count) would leave parts out, and is refused, as are
    /// missing variables, naming them.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Shard, InputError> {
        let bad = |why: String| InputError::new("--shard", format!("slurm: {why}"));
        let names = ["SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_COUNT"];
        let missing: Vec<&str> = names.iter().copied().filter(|k| var(k).is_none()).collect();
        if !missing.is_empty() {
            return Err(bad(format!("{} not set: run inside a job array (sbatch --array=1-N), or give --shard i/n", missing.join(", "))));
        }
        let whole = |k: &str| -> Result<u128, InputError> {
            let v = var(k).unwrap_or_default();
            v.trim().parse::<u128>().map_err(|_| bad(format!("{k} = `{}` is not a whole number", crate::io::clip(&v, 20))))
        };
        let (id, min, count) = (whole(names[0])?, whole(names[1])?, whole(names[2])?);
        if let Some(step) = var("SLURM_ARRAY_TASK_STEP") {
            if step.trim() != "1" {
                return Err(bad(format!("SLURM_ARRAY_TASK_STEP = {step}: an array with a step other than 1 leaves parts out (use --array=MIN-MAX)")));
            }
        }
        if var("SLURM_ARRAY_TASK_MAX").is_some() {
            let max = whole("SLURM_ARRAY_TASK_MAX")?;
            if max < min || max - min + 1 != count {
                return Err(bad(format!("tasks {min} to {max} are not {count} consecutive ones (a stepped or sparse array leaves parts out: use --array=MIN-MAX)")));
            }
        }
        if id < min || id - min + 1 > count || count == 0 || count > MAX_SHARDS as u128 {
            return Err(bad(format!("task {id} is not one of {count} from {min}")));
        }
        Ok(Shard { index: (id - min + 1) as usize, count: count as usize })
    }

    /// The items of this shard out of `total`: shard i of n takes
    /// `[total (i-1)/n, total i/n)`, so the shards in order are the whole.
    pub fn range(&self, total: usize) -> Range<usize> {
        let at = |i: usize| (total as u128 * i as u128 / self.count as u128) as usize;
        at(self.index - 1)..at(self.index)
    }

    pub fn is_whole(&self) -> bool {
        self.count == 1
    }

    /// Only the first shard writes the CSV header (even when it holds no
    /// point), so that `cat` of the shards' files, in order, is the whole file.
    pub fn writes_header(&self) -> bool {
        self.index == 1
    }

    /// `i/n`.
    pub fn label(&self) -> String {
        format!("{}/{}", self.index, self.count)
    }
}

/// Runs `f` on every item, on `jobs` threads,
/// keeping the order, with a progress bar labelled `what` on a terminal.
pub fn run_all<T: Sync, R: Send>(items: &[T], jobs: usize, what: &str, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let bar = if crate::commands::progress::visible() { ProgressBar::new(items.len() as u64) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} runs, {elapsed} elapsed, ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(what.to_string());
    let out = crate::integration::in_parallel(items, jobs, |it| {
        let r = f(it);
        bar.inc(1);
        r
    });
    bar.finish_and_clear();
    out
}

/// Runs `f` on every item on `jobs` threads, like [`run_all`], and hands
/// each result to `emit` in the items' order as soon as it and all before
/// it are done (so that a long map writes its rows as it goes, in order).
/// The first error of `emit` is returned once the running items finish.
pub fn run_streaming<T: Sync, R: Send>(
    items: &[T],
    jobs: usize,
    what: &str,
    f: impl Fn(&T) -> R + Sync,
    mut emit: impl FnMut(R) -> Result<(), RunError>,
) -> Result<(), RunError> {
    let (tx, rx) = std::sync::mpsc::channel::<(usize, R)>();
    std::thread::scope(|scope| {
        let f = &f;
        let numbered: Vec<(usize, &T)> = items.iter().enumerate().collect();
        scope.spawn(move || {
            run_all(&numbered, jobs, what, |&(k, it)| {
                // The receiver stops listening only after an error; the
                // remaining results are dropped then.
                let _ = tx.send((k, f(it)));
            });
        });
        let mut pending = std::collections::BTreeMap::new();
        let (mut next, mut result) = (0, Ok(()));
        for (k, r) in rx {
            pending.insert(k, r);
            while let Some(r) = pending.remove(&next) {
                if result.is_ok() {
                    result = emit(r);
                }
                next += 1;
            }
        }
        result
    })
}

/// What a map's directory records of it (`<table>.map.json`, beside the
/// CSV): the command, the fingerprint of everything that determines its
/// rows (the resolved case, the initial profile's file, every option of the
/// command that changes a row, the granstokes version) and, beside it, the
/// part of the map (`i/n`). `--resume` continues only the same map and part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapRecord {
    pub command: String,
    pub fingerprint: serde_json::Value,
    /// FNV-1a (64 bits) of the fingerprint's JSON, in hex: equal fingerprints, equal digests.
    pub digest: String,
    /// `i/n`: which part of the map the directory holds.
    pub shard: String,
    /// The points of the whole map (so that `merge` can tell a part that
    /// stopped short); absent in a record that does not say.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<usize>,
}

impl MapRecord {
    /// The record of a map of `command` over `case` with `options` (an
    /// object of the command's flags, by their names).
    pub fn new(command: &str, case: &Case, options: serde_json::Value, shard: Shard) -> Result<MapRecord, RunError> {
        let fingerprint = serde_json::json!({
            "granstokes_version": env!("CARGO_PKG_VERSION"),
            "case": case,
            "initial_file_digest": case.initial_file_digest()?,
            "options": options,
        });
        let digest = format!("{:016x}", fnv1a(serde_json::to_string(&fingerprint)?.as_bytes()));
        Ok(MapRecord { command: command.to_string(), fingerprint, digest, shard: shard.label(), points: None })
    }

    /// This record, saying that the whole map has `n` points.
    pub fn with_points(mut self, n: usize) -> MapRecord {
        self.points = Some(n);
        self
    }

    /// Why `self` (what is asked now) is not the map `old` records, or `None`.
    pub(crate) fn differences(&self, old: &MapRecord) -> Option<String> {
        self.differences_as(old, ("there", "now"))
    }

    /// [`MapRecord::differences`], each value labelled by where it is
    /// (`old`'s, then `self`'s).
    pub(crate) fn differences_as(&self, old: &MapRecord, labels: (&str, &str)) -> Option<String> {
        if self.command != old.command {
            return Some(format!("it holds a map of `{}`, not of `{}`", old.command, self.command));
        }
        if self.shard != old.shard {
            return Some(format!("it holds part {} of the map, not part {}", old.shard, self.shard));
        }
        let (mut a, mut b) = (Vec::new(), Vec::new());
        flatten("", &old.fingerprint, &mut a);
        flatten("", &self.fingerprint, &mut b);
        let find = |v: &[(String, String)], k: &str| v.iter().find(|(p, _)| p == k).map(|(_, x)| x.clone());
        let mut keys: Vec<String> = a.iter().chain(&b).map(|(k, _)| k.clone()).collect();
        keys.sort();
        keys.dedup();
        let diffs: Vec<String> = keys
            .iter()
            .filter_map(|k| {
                let (was, now) = (find(&a, k), find(&b, k));
                let shown = |v: Option<String>| v.unwrap_or_else(|| "unset".into());
                (was != now).then(|| format!("{} {} {}, {} {}", k.strip_prefix("case.").or(k.strip_prefix("options.")).unwrap_or(k), clip(&shown(was)), labels.0, clip(&shown(now)), labels.1))
            })
            .collect();
        match diffs.len() {
            0 => None,
            n if n > 4 => Some(format!("{}; and {} more", diffs[..4].join("; "), n - 4)),
            _ => Some(diffs.join("; ")),
        }
    }
}

fn clip(s: &str) -> String {
    crate::io::clip(s, 60)
}

/// A JSON value as `dotted.path = value` pairs (an array of objects by
/// its items' indices, an array of plain values whole).
fn flatten(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    let join = |k: &str| if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                flatten(&join(k), x, out);
            }
        }
        serde_json::Value::Array(a) if a.iter().any(|x| x.is_object()) => {
            for (k, x) in a.iter().enumerate() {
                flatten(&join(&k.to_string()), x, out);
            }
            out.push((join("count"), a.len().to_string()));
        }
        other => out.push((prefix.to_string(), other.to_string())),
    }
}

/// FNV-1a, 64 bits.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// Where a many-run command writes its rows, and how.
pub struct RowsOut<'a> {
    /// The command's name, for the progress bar and messages.
    pub what: &'a str,
    /// The directory and the CSV file's name in it (`stability.csv`).
    pub dir: &'a std::path::Path,
    pub table: &'a str,
    /// Whether the file starts with the header (shard 1 only).
    pub header: bool,
    /// Keep the rows already in the file and run only the missing points.
    pub resume: bool,
    pub jobs: Option<usize>,
    /// What the directory records of the map.
    pub record: &'a MapRecord,
    /// The files the command draws from the rows (charts), removed first
    /// (`stability-*.svg` names every file of that form).
    pub derived: &'a [&'a str],
}

impl RowsOut<'_> {
    pub fn path(&self) -> std::path::PathBuf {
        self.dir.join(self.table)
    }

    fn record_path(&self) -> std::path::PathBuf {
        self.dir.join(format!("{}.map.json", self.table.trim_end_matches(".csv")))
    }

    /// Claims the directory for this map: without `resume`, clears the
    /// table, its record and the derived files and writes the record; with
    /// `resume`, refuses (exit 2, saying what differs) a directory whose
    /// record is another map's or part's, or whose table has no record.
    pub fn claim(&self) -> Result<OutputDir, RunError> {
        let record_name = self.record_path().file_name().expect("a file name").to_string_lossy().into_owned();
        let mut files: Vec<&str> = self.derived.to_vec();
        if !self.resume {
            files.extend([self.table, record_name.as_str()]);
        }
        let claimed = OutputDir::claim(self.dir, &files)?;
        let refuse = |why: String| -> RunError {
            InputError::new("--resume", format!("{} {why}: run without --resume, or choose another --out", self.dir.display())).into()
        };
        if self.resume {
            match std::fs::read(self.record_path()) {
                Ok(bytes) => {
                    let old: MapRecord = serde_json::from_slice(&bytes).map_err(|e| refuse(format!("has a {record_name} that cannot be read ({e})")))?;
                    if let Some(why) = self.record.differences(&old) {
                        return Err(refuse(format!("holds another map ({why})")));
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    if std::fs::metadata(self.path()).is_ok_and(|m| m.len() > 0) {
                        return Err(refuse(format!("has {} but no {record_name} saying which map it holds", self.table)));
                    }
                }
                Err(e) => return Err(refuse(format!("has a {record_name} that cannot be read ({e})"))),
            }
        }
        write_json(&self.record_path(), self.record)?;
        Ok(claimed)
    }
}

/// Runs the points of a many-run command that `out`'s file does not hold
/// yet (all of them without `resume`), in parallel, writing each row as it
/// comes, in order; `point_key` and `row_key` name a point and the row it
/// gives alike. The directory was claimed with [`RowsOut::claim`]. A row
/// of the file that is no point of the map is refused. A signal
/// (`commands::interrupt`) stops it: the points not started are skipped, rows
/// whose `flag` says `INTERRUPTED` are not written (a resume runs them
/// again), and the error says which signal. Returns the file's rows, old
/// and new.
pub fn run_points<P: Sync, R: Send + Serialize + Default + for<'de> Deserialize<'de> + Flagged>(
    out: &RowsOut,
    points: &[P],
    point_key: impl Fn(&P) -> String,
    row_key: impl Fn(&R) -> String,
    run: impl Fn(&P) -> R + Sync,
) -> Result<Vec<R>, RunError> {
    let path = out.path();
    let mut rows: Vec<R> = if out.resume { read_existing_rows(&path, out.header)? } else { Vec::new() };
    let wanted: std::collections::HashSet<String> = points.iter().map(&point_key).collect();
    let mut have = std::collections::HashSet::new();
    for (k, r) in rows.iter().enumerate() {
        let key = row_key(r);
        if !wanted.contains(&key) || !have.insert(key.clone()) {
            let why = if wanted.contains(&key) { "repeats a point" } else { "is no point of this map" };
            return Err(InputError::new("--resume", format!("{}: row {} ({key}) {why}: run without --resume", path.display(), k + 1 + out.header as usize)).into());
        }
    }
    let todo: Vec<&P> = points.iter().filter(|p| !have.contains(&point_key(p))).collect();
    if out.resume {
        crate::say!("granstokes {}: {} points already in {}, {} to run", out.what, rows.len(), path.display(), todo.len());
    }
    let mut stream = RowStream::open(&path, out.header, out.resume)?;
    stream.write_header(&R::default())?;
    let jobs = effective_jobs(out.jobs, todo.len());
    if let Some(a) = out.jobs.filter(|a| *a > cores()) {
        crate::say!("granstokes {}: --jobs {a}: running {jobs} at a time (this machine has {} cores)", out.what, cores());
    }
    run_streaming(
        &todo,
        jobs,
        out.what,
        |p| if crate::commands::interrupt::received().is_some() { None } else { Some(run(p)) },
        |r| {
            if let Some(r) = r.filter(|r| r.flag() != "INTERRUPTED") {
                stream.write(&r)?;
                rows.push(r);
            }
            Ok(())
        },
    )?;
    if let Some(signal) = crate::commands::interrupt::received() {
        return Err(RunError::Interrupted { signal });
    }
    Ok(rows)
}

/// A row that carries a failure flag (empty when the point succeeded).
pub trait Flagged {
    fn flag(&self) -> &str;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamed_results_come_in_order() {
        let items: Vec<u64> = (0..40).collect();
        let mut seen = Vec::new();
        run_streaming(&items, 2, "test", |&k| {
            std::thread::sleep(std::time::Duration::from_micros((40 - k) * 50));
            k * k
        }, |r| {
            seen.push(r);
            Ok(())
        })
        .unwrap();
        assert_eq!(seen, items.iter().map(|k| k * k).collect::<Vec<_>>());
    }

    #[test]
    fn shards_partition_in_order() {
        for total in [0, 1, 5, 12, 13] {
            for n in 1..6 {
                let mut all = Vec::new();
                for i in 1..=n {
                    all.extend(Shard { index: i, count: n }.range(total));
                }
                assert_eq!(all, (0..total).collect::<Vec<_>>());
            }
        }
        assert!(Shard::parse("0/2").is_err() && Shard::parse("3/2").is_err() && Shard::parse("x").is_err());
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
    }

    #[test]
    fn huge_shards_neither_overflow_nor_lose_points() {
        let last = Shard { index: MAX_SHARDS, count: MAX_SHARDS };
        assert_eq!(last.range(3), 2..3);
        assert_eq!(Shard { index: 1, count: MAX_SHARDS }.range(usize::MAX / 2), 0..(usize::MAX / 2 / MAX_SHARDS));
        for bad in ["9223372036854775808/9223372036854775808", "18446744073709551615/18446744073709551615", "1/1000001", "1/99999999999999999999999999999999999999999"] {
            assert_eq!(Shard::parse(bad).unwrap_err().key, "--shard", "{bad}");
        }
        assert_eq!(Shard::parse("1000000/1000000").unwrap(), last);
    }

    #[test]
    fn axis_values_are_exact_where_the_range_passes_through_them() {
        assert_eq!(spaced(-0.01, 0.02, 4, false), vec![-0.01, 0.0, 0.01, 0.02]);
        assert_eq!(spaced(-0.1, 0.1, 9, false)[1], -0.075);
        let l = spaced(1e-3, 1e-1, 3, true);
        assert_eq!(l, vec![1e-3, 1e-2, 1e-1]);
        let c = Case::default();
        let a = GridAxis::parse("grid.cells=4..8:10:log", &c, "--grid").unwrap();
        assert_eq!(a.values, vec![4.0, 5.0, 6.0, 7.0, 8.0]);
        let m = GridAxis::parse("solver.max_order=1..5:5", &c, "--grid").unwrap();
        assert!(m.integer && m.at(2.4) == ("solver.max_order", 2.0));
        assert_eq!(c.with_numbers(&[m.at(3.0)]).unwrap().solver.options.max_order, Some(3));
        assert!(GridAxis::parse("mixture.bogus=0..1:2", &c, "--grid").unwrap_err().reason.contains("not a case key"));
    }

    #[test]
    fn jobs_are_at_most_the_points_and_the_cores() {
        assert_eq!(effective_jobs(Some(100_000), 3), 3.min(cores()));
        assert_eq!(effective_jobs(None, 0), 1);
        assert_eq!(effective_jobs(Some(1), 50), 1);
    }

    #[test]
    fn records_say_what_differs() {
        let c = Case::default();
        let a = MapRecord::new("stability", &c, serde_json::json!({"--methods": ["bdf-band"]}), Shard::WHOLE).unwrap();
        assert_eq!(a.differences(&a), None);
        let c2 = c.with_numbers(&[("mixture.size_ratio", 3.0)]).unwrap();
        let b = MapRecord::new("stability", &c2, serde_json::json!({"--methods": ["bdf-band"]}), Shard::WHOLE).unwrap();
        assert_ne!(a.digest, b.digest);
        let why = b.differences(&a).unwrap();
        assert!(why.contains("mixture.size_ratio 2.0 there, 3.0 now"), "{why}");
        let s = MapRecord::new("stability", &c, serde_json::json!({"--methods": ["bdf-band"]}), Shard { index: 2, count: 3 }).unwrap();
        assert_eq!(s.digest, a.digest, "the shard is beside the fingerprint, not in it");
        assert!(s.differences(&a).unwrap().contains("part 1/1"));
        let m = MapRecord::new("sweep", &c, serde_json::json!({"--methods": ["bdf-band"]}), Shard::WHOLE).unwrap();
        assert!(m.differences(&a).unwrap().contains("`stability`"));
    }

    #[test]
    fn tolerance_ranges_are_decades() {
        let t = parse_tolerances("1e-3..1e-10").unwrap();
        assert_eq!(t.len(), 8);
        assert!((t[7] / 1e-10 - 1.0).abs() < 1e-9);
        assert_eq!(parse_tolerances("1e-4..1e-6:5").unwrap().len(), 5);
        assert!(parse_tolerances("-2..1e-3").is_err() && parse_tolerances("inf").is_err());
    }

    #[test]
    fn grid_axes_know_integer_keys() {
        let c = Case::default();
        let a = GridAxis::parse("grid.cells=50..200:4", &c, "--grid").unwrap();
        assert!(a.integer);
        assert_eq!(a.values, vec![50.0, 100.0, 150.0, 200.0]);
        let b = GridAxis::parse("mixture.chi_mu=-0.1..0.1:3", &c, "--grid").unwrap();
        assert!(!b.integer && (b.values[1]).abs() < 1e-15);
        let e = GridAxis::parse("wall.condition=0..1:2", &c, "--grid").unwrap_err();
        assert_eq!(e.key, "--grid");
        assert!(GridAxis::parse("grid.cells=1..2", &c, "--grid").is_err());
    }
}
