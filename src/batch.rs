//! What the many-run commands (`sweep`, `stability`, `scales --grid`)
//! share: parameter axes `KEY=FROM..TO:COUNT`, tolerance ranges, the
//! `--shard i/n` split, and running independent cases in parallel (rayon)
//! with a progress bar on stderr (indicatif; hidden when stderr is not a
//! terminal).
//!
//! Every run builds its own SUNDIALS context, so runs share no solver state.

use std::ops::Range;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::case::Case;
use crate::error::InputError;

/// One axis of a parameter grid: a dotted case key and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct GridAxis {
    pub key: String,
    pub values: Vec<f64>,
    /// The key is an integer field (e.g. `grid.cells`): values are rounded.
    pub integer: bool,
    pub log: bool,
}

impl GridAxis {
    /// Parses `KEY=FROM..TO:COUNT` or `KEY=FROM..TO:COUNT:log` (COUNT values,
    /// evenly spaced, or evenly in log for `:log`), checking the key against
    /// `case` (the flag is named in errors as `flag`).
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
        let kind = case.value(&key);
        let integer = matches!(kind, Some(toml::Value::Integer(_)));
        if let Some(v) = &kind {
            if !matches!(v, toml::Value::Integer(_) | toml::Value::Float(_)) {
                return Err(bad(format!("`{key}` is not a numeric key")));
            }
        }
        let values = spaced(from, to, count, log)
            .into_iter()
            .map(|v| if integer { v.round() } else { v })
            .collect();
        Ok(GridAxis { key, values, integer, log })
    }

    /// The `--set` pair for value `v`.
    pub fn set(&self, v: f64) -> (String, toml::Value) {
        let value = if self.integer { toml::Value::Integer(v.round() as i64) } else { toml::Value::Float(v) };
        (self.key.clone(), value)
    }
}

/// `count` values from `from` to `to` inclusive, evenly or log-evenly spaced.
/// Values are rounded to 12 significant digits (so `-0.1..0.1:9` gives
/// -0.075, not -0.07500000000000001).
pub fn spaced(from: f64, to: f64, count: usize, log: bool) -> Vec<f64> {
    if count == 1 {
        return vec![from];
    }
    let round = |v: f64| format!("{v:.11e}").parse::<f64>().unwrap_or(v);
    (0..count)
        .map(|k| {
            let s = k as f64 / (count - 1) as f64;
            if log {
                10f64.powf(from.log10() + s * (to.log10() - from.log10()))
            } else {
                from + s * (to - from)
            }
        })
        .map(round)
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
    if !(a > 0.0 && b > 0.0 && a < 1.0 && b < 1.0) {
        return Err(bad("tolerances must lie in (0, 1)"));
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

impl Shard {
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    pub fn parse(spec: &str) -> Result<Shard, InputError> {
        let bad = || InputError::new("--shard", format!("`{spec}`: expected i/n with 1 <= i <= n"));
        let (i, n) = spec.split_once('/').ok_or_else(bad)?;
        let (index, count) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The items of this shard out of `total`: shard i of n takes
    /// `[total (i-1)/n, total i/n)`, so the shards in order are the whole.
    pub fn range(&self, total: usize) -> Range<usize> {
        (total * (self.index - 1) / self.count)..(total * self.index / self.count)
    }

    pub fn is_whole(&self) -> bool {
        self.count == 1
    }

    /// Only the first shard writes the CSV header, so that `cat` of the
    /// shards' files, in order, is the whole file.
    pub fn writes_header(&self) -> bool {
        self.index == 1
    }
}

/// Runs `f` on every item, on `jobs` threads (all cores when `None`),
/// keeping the order, with a progress bar labelled `what` on a terminal.
pub fn run_all<T: Sync, R: Send>(items: &[T], jobs: Option<usize>, what: &str, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let bar = if crate::progress::visible() { ProgressBar::new(items.len() as u64) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} runs, {elapsed} elapsed, ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(what.to_string());
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(j) = jobs {
        builder = builder.num_threads(j.max(1));
    }
    let pool = builder.build().expect("a thread pool");
    let out = pool.install(|| {
        items
            .par_iter()
            .map(|it| {
                let r = f(it);
                bar.inc(1);
                r
            })
            .collect()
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
    jobs: Option<usize>,
    what: &str,
    f: impl Fn(&T) -> R + Sync,
    mut emit: impl FnMut(R) -> Result<(), crate::error::RunError>,
) -> Result<(), crate::error::RunError> {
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

/// Where a many-run command writes its rows, and how.
pub struct RowsOut<'a> {
    /// The command's name, for the progress bar and messages.
    pub what: &'a str,
    /// The CSV file.
    pub path: &'a std::path::Path,
    /// Whether the file starts with the header (shard 1 only).
    pub header: bool,
    /// Keep the rows already in the file and run only the missing points.
    pub resume: bool,
    pub jobs: Option<usize>,
}

/// Runs the points of a many-run command that `out`'s file does not hold
/// yet (all of them without `resume`), in parallel, writing each row as it
/// comes, in order; `point_key` and `row_key` name a point and the row it
/// gives alike. A signal (`crate::interrupt`) stops it: the points not
/// started are skipped, rows whose `flag` says `INTERRUPTED` are not
/// written (a resume runs them again), and the error says which signal.
/// Returns the file's rows, old and new.
pub fn run_points<P: Sync, R: Send + serde::Serialize + for<'de> serde::Deserialize<'de> + Flagged>(
    out: &RowsOut,
    points: &[P],
    point_key: impl Fn(&P) -> String,
    row_key: impl Fn(&R) -> String,
    run: impl Fn(&P) -> R + Sync,
) -> Result<Vec<R>, crate::error::RunError> {
    let mut rows: Vec<R> = if out.resume { crate::output::read_existing_rows(out.path, out.header)? } else { Vec::new() };
    let have: std::collections::HashSet<String> = rows.iter().map(&row_key).collect();
    let todo: Vec<&P> = points.iter().filter(|p| !have.contains(&point_key(p))).collect();
    if out.resume {
        eprintln!("granstokes {}: {} points already in {}, {} to run", out.what, rows.len(), out.path.display(), todo.len());
    }
    let mut stream = crate::output::RowStream::open(out.path, out.header, out.resume)?;
    run_streaming(
        &todo,
        out.jobs,
        out.what,
        |p| if crate::interrupt::received().is_some() { None } else { Some(run(p)) },
        |r| {
            if let Some(r) = r.filter(|r| r.flag() != "INTERRUPTED") {
                stream.write(&r)?;
                rows.push(r);
            }
            Ok(())
        },
    )?;
    if let Some(signal) = crate::interrupt::received() {
        return Err(crate::error::RunError::Interrupted { signal });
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
        run_streaming(&items, Some(2), "test", |&k| {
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
    fn tolerance_ranges_are_decades() {
        let t = parse_tolerances("1e-3..1e-10").unwrap();
        assert_eq!(t.len(), 8);
        assert!((t[7] / 1e-10 - 1.0).abs() < 1e-9);
        assert_eq!(parse_tolerances("1e-4..1e-6:5").unwrap().len(), 5);
        assert!(parse_tolerances("2..1e-3").is_err());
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
