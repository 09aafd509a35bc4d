//! `granstokes merge OUT DIR…`: the parts of a map run with `--shard`
//! (`stability`, `sweep`), checked and joined. Each part's directory holds
//! its CSV and `<table>.map.json`, the map's fingerprint and digest, its
//! part `i/n` and the whole map's number of points. The parts must be of
//! one map (the same command and digest), all of the same `n`, each `i`
//! once and every `i` present, each with the rows its part of the points
//! makes; anything else is refused with exit 2, the part named. The merged
//! CSV is the parts' rows in order under part 1's header, exactly what an
//! unsharded run writes (its timing columns aside), with the map's record
//! as a whole map (`1/1`) and the charts `plot` draws from it.

use std::path::{Path, PathBuf};

use super::batch::{MapRecord, Shard};
use super::print_written;
use crate::integration::{InputError, RunError};
use crate::io::{write_json, write_whole, OutputDir};

/// `granstokes merge`'s arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The directory to write the merged map into.
    pub out: PathBuf,
    /// The parts' directories (any order), each written by `stability` or
    /// `sweep` with `--shard`.
    #[arg(required = true, num_args = 1..)]
    pub parts: Vec<PathBuf>,
}

/// One part: where it is, what it records, its rows.
struct Part {
    dir: PathBuf,
    record: MapRecord,
    shard: Shard,
    table: String,
    text: String,
}

/// A part's directory read: its one map record, the table it names, the
/// table's text.
fn read_part(dir: &Path) -> Result<Part, InputError> {
    let name = dir.display().to_string();
    let refuse = |why: String| InputError::new(&name, why);
    let entries = std::fs::read_dir(dir).map_err(|e| refuse(format!("cannot be read: {e}")))?;
    let mut records: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.to_string_lossy().ends_with(".map.json")).collect();
    records.sort();
    let path = match records.as_slice() {
        [one] => one.clone(),
        [] => return Err(refuse("holds no map record (<table>.map.json): not a part written by stability or sweep".into())),
        _ => return Err(refuse(format!("holds {} map records: one part per directory", records.len()))),
    };
    let bytes = std::fs::read(&path).map_err(|e| refuse(format!("{}: {e}", path.display())))?;
    let record: MapRecord = serde_json::from_slice(&bytes).map_err(|e| refuse(format!("{} cannot be read: {e}", path.display())))?;
    let shard = Shard::parse(&record.shard).map_err(|e| refuse(format!("its record's part `{}`: {}", record.shard, e.reason)))?;
    let file = path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
    let table = format!("{}.csv", file.trim_end_matches(".map.json"));
    let text = std::fs::read_to_string(dir.join(&table)).map_err(|e| refuse(format!("{table}: {e}")))?;
    Ok(Part { dir: dir.to_path_buf(), record, shard, table, text })
}

/// The rows of a part's CSV (after the header in part 1).
fn data_lines(p: &Part) -> Vec<&str> {
    let skip = usize::from(p.shard.writes_header());
    p.text.lines().skip(skip).filter(|l| !l.is_empty()).collect()
}

/// The parts checked and in order, or why not.
fn check(parts: Vec<Part>) -> Result<Vec<Part>, InputError> {
    let first = &parts[0];
    let (n, cmd) = (first.shard.count, first.record.command.clone());
    for p in &parts[1..] {
        let name = p.dir.display().to_string();
        if p.record.command != cmd || p.record.digest != first.record.digest || p.table != first.table {
            let mut here = p.record.clone();
            here.shard = first.record.shard.clone();
            let there = format!("in {}", first.dir.display());
            let why = here.differences_as(&first.record, (&there, "here")).unwrap_or_else(|| format!("a map of `{}`", p.record.command));
            return Err(InputError::new(&name, format!("is a part of another map than {} ({why})", first.dir.display())));
        }
        if p.shard.count != n {
            return Err(InputError::new(&name, format!("is part {} where {} is part {}: the parts of one map share n", p.record.shard, first.dir.display(), first.record.shard)));
        }
    }
    let mut by_index: Vec<Option<Part>> = (0..n).map(|_| None).collect();
    for p in parts {
        let i = p.shard.index - 1;
        if let Some(q) = &by_index[i] {
            return Err(InputError::new(p.dir.display().to_string(), format!("is part {} again ({} is part {} too)", p.record.shard, q.dir.display(), q.record.shard)));
        }
        by_index[i] = Some(p);
    }
    let missing: Vec<String> = by_index.iter().enumerate().filter(|(_, p)| p.is_none()).map(|(i, _)| format!("{}/{n}", i + 1)).collect();
    if !missing.is_empty() {
        let shown = if missing.len() > 8 { format!("{} and {} more", missing[..8].join(", "), missing.len() - 8) } else { missing.join(", ") };
        return Err(InputError::new("parts", format!("part{} {shown} missing: a merge needs every part of the map", if missing.len() > 1 { "s" } else { "" })));
    }
    let parts: Vec<Part> = by_index.into_iter().flatten().collect();
    if let Some(total) = parts[0].record.points {
        for p in &parts {
            let want = p.shard.range(total).len();
            let have = data_lines(p).len();
            if have != want {
                return Err(InputError::new(
                    p.dir.display().to_string(),
                    format!("holds {have} rows where part {} of {total} points has {want}: finish it (--resume) first", p.record.shard),
                ));
            }
        }
    }
    Ok(parts)
}

/// Runs the command.
pub fn execute(args: &Args) -> Result<(), RunError> {
    let parts = args.parts.iter().map(|d| read_part(d)).collect::<Result<Vec<_>, _>>()?;
    let parts = check(parts)?;
    let (table, mut record) = (parts[0].table.clone(), parts[0].record.clone());
    record.shard = Shard::WHOLE.label();
    let record_name = format!("{}.map.json", table.trim_end_matches(".csv"));
    let _claimed = OutputDir::claim(&args.out, &[table.as_str(), record_name.as_str()])?;
    let header = parts[0].text.lines().next().unwrap_or_default().to_string();
    let mut merged = header + "\n";
    let mut rows = 0;
    for p in &parts {
        for l in data_lines(p) {
            merged.push_str(l);
            merged.push('\n');
            rows += 1;
        }
    }
    write_whole(&args.out.join(&table), |tmp| std::fs::write(tmp, merged.as_bytes()))?;
    write_json(&args.out.join(&record_name), &record)?;
    crate::say!("merged {} parts of the {} map ({rows} rows) into {}", parts.len(), record.command, args.out.join(&table).display());
    print_written(&super::plot::plot_dir(&args.out)?);
    Ok(())
}
