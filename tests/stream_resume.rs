//! The many-run commands write each finished point as it comes, in order,
//! and `--resume` runs only the points missing from the CSV: a stability
//! map whose CSV was cut after two rows (as an interrupted map leaves it)
//! and resumed equals the map run in one go, up to the wall times; the
//! default output directory of a shard names the shard.

mod common;
use common::{granstokes, tmpdir};

/// The CSV's records without the wall-time column.
fn without_wall_times(text: &str) -> Vec<Vec<String>> {
    let mut r = csv::ReaderBuilder::new().has_headers(false).from_reader(text.as_bytes());
    let recs: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let w = recs[0].iter().position(|h| h == "wall_seconds").unwrap();
    recs.iter().map(|r| r.iter().enumerate().filter(|(k, _)| *k != w).map(|(_, v)| v.to_string()).collect()).collect()
}

#[test]
fn a_resumed_map_equals_the_map_run_in_one_go() {
    let dir = tmpdir("resume");
    let d = dir.to_str().unwrap();
    let args = ["stability", "fig3-rd2", "--set", "grid.cells=20", "--set", "output.times=[1.0,100.0]"];
    let grid = ["--grid", "mixture.chi_mu=-0.1..0.1:3", "--grid", "mixture.size_ratio=1.5..2.5:2", "--methods", "bdf-band,ida-band", "--jobs", "2"];
    let whole = |out: &str, extra: &[&str]| {
        let mut a: Vec<&str> = args.to_vec();
        a.extend_from_slice(&grid);
        a.extend_from_slice(&["--out", out]);
        a.extend_from_slice(extra);
        granstokes(&a)
    };
    let (code, err) = whole(d, &[]);
    assert_eq!(code, Some(0), "{err}");
    let full = std::fs::read_to_string(dir.join("stability.csv")).unwrap();
    assert_eq!(full.lines().count(), 1 + 12);
    // Cut after two rows, then resume.
    let cut: String = full.lines().take(3).map(|l| format!("{l}\n")).collect();
    std::fs::write(dir.join("stability.csv"), &cut).unwrap();
    let (code, err) = whole(d, &["--resume"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("2 points already in") && err.contains("10 to run"), "{err}");
    let resumed = std::fs::read_to_string(dir.join("stability.csv")).unwrap();
    assert_eq!(without_wall_times(&resumed), without_wall_times(&full));
    // Without --resume the CSV starts again.
    std::fs::write(dir.join("stability.csv"), &cut).unwrap();
    let (code, _) = whole(d, &[]);
    assert_eq!(code, Some(0));
    assert_eq!(std::fs::read_to_string(dir.join("stability.csv")).unwrap().lines().count(), 13);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_shards_default_directory_names_the_shard() {
    let cwd = tmpdir("shard-dir");
    std::fs::create_dir_all(&cwd).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_granstokes"))
        .args(["stability", "fig3-rd2", "--set", "grid.cells=20", "--set", "output.times=[1.0]", "--grid", "mixture.chi_mu=0..0.1:2", "--shard", "2/2"])
        .current_dir(&cwd)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = cwd.join("out/fig3-rd2/stability-shard-2-of-2/stability.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 1, "shard 2 of 2: one row, no header");
    let _ = std::fs::remove_dir_all(&cwd);
}
