//! Every result is the result of what was asked: a map's directory records
//! the fingerprint of its rows and a `--resume` of anything else is
//! refused; a table cut short is repaired, never glued to; every file a
//! command leaves is whole and its own; every input path is bounded and
//! checked first; no panic is reachable from an input or from a closed
//! standard stream. One test per promise, each run through the binary.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{granstokes, tmpdir};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granstokes"))
}

/// A cheap stability map (fig3-rd2 on 8 cells to t_hat 1e-2) into `out`.
fn map(out: &Path, extra: &[&str]) -> (Option<i32>, String) {
    let mut a = vec!["stability", "fig3-rd2", "--set", "grid.cells=8", "--set", "output.times=[1e-2]", "--grid", "mixture.chi_mu=-0.01..0.01:3", "--jobs", "1"];
    a.extend_from_slice(extra);
    a.extend_from_slice(&["--out", out.to_str().unwrap()]);
    granstokes(&a)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A CSV's records without its wall-time column.
fn records(text: &str) -> Vec<Vec<String>> {
    let mut r = csv::ReaderBuilder::new().has_headers(false).from_reader(text.as_bytes());
    let recs: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let w = recs[0].iter().position(|h| h == "wall_seconds");
    recs.iter().map(|r| r.iter().enumerate().filter(|(k, _)| Some(*k) != w).map(|(_, v)| v.to_string()).collect()).collect()
}

#[test]
fn a_resume_of_another_map_is_refused_saying_what_differs() {
    let dir = tmpdir("integrity-resume");
    let (code, err) = map(&dir, &[]);
    assert_eq!(code, Some(0), "{err}");
    let before = read(&dir.join("stability.csv"));
    let refused: &[(&[&str], &str)] = &[
        (&["--set", "mixture.size_ratio=3", "--resume"], "mixture.size_ratio 2.0 there, 3.0 now"),
        (&["--grid", "mixture.size_ratio=2..3:2", "--resume"], "--grid"),
        (&["--max-steps", "7", "--resume"], "--max-steps"),
        (&["--methods", "ida-band", "--resume"], "--methods"),
        (&["--shard", "1/2", "--resume"], "part 1/1"),
    ];
    for (extra, says) in refused {
        let (code, err) = map(&dir, extra);
        assert_eq!(code, Some(2), "{extra:?}: {err}");
        assert!(err.contains("`--resume`") && err.contains(says), "{extra:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert_eq!(read(&dir.join("stability.csv")), before, "{extra:?} changed the table");
    }
    // Another axis key over the same values.
    let (code, err) = granstokes(&[
        "stability", "fig3-rd2", "--set", "grid.cells=8", "--set", "output.times=[1e-2]", "--grid", "segregation.b=-0.01..0.01:3",
        "--resume", "--out", dir.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    // The same map resumes.
    let (code, err) = map(&dir, &["--resume"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("3 points already in") && err.contains("0 to run"), "{err}");
    // A table without its record is not resumed.
    std::fs::remove_file(dir.join("stability.map.json")).unwrap();
    let (code, err) = map(&dir, &["--resume"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("stability.map.json"), "{err}");
    // A sweep resumed on another grid.
    let s = dir.join("sweep");
    let sweep = |cells: &str, resume: bool| {
        let mut a = vec!["sweep", "fig3-rd2", "--set", cells, "--set", "output.times=[1e-2]", "--methods", "bdf-band", "--rtol", "1e-4..1e-5", "--repeat", "0", "--jobs", "1", "--out", s.to_str().unwrap()];
        if resume {
            a.push("--resume");
        }
        granstokes(&a)
    };
    assert_eq!(sweep("grid.cells=8", false).0, Some(0));
    let (code, err) = sweep("grid.cells=16", true);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("grid.cells 8 there, 16 now"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn convergence_orders_are_against_the_coarser_grid_and_resume_only_the_same_study() {
    let dir = tmpdir("integrity-convergence");
    let d = dir.to_str().unwrap();
    let args = |cells: &'static str, extra: &[&'static str]| {
        let mut a = vec!["convergence", "fig3-rd2", "--set", "output.times=[1.0]", "--cells", cells, "--out", d];
        a.extend_from_slice(extra);
        a
    };
    assert_eq!(granstokes(&args("8..32", &[])).0, Some(0));
    let full = read(&dir.join("convergence.csv"));
    let (h, rows) = common::read_csv(&dir.join("convergence.csv"));
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let num = |r: &Vec<String>, n: &str| r[col(n)].parse::<f64>().unwrap();
    assert_eq!(rows.len(), 3);
    for w in rows.windows(2) {
        let order = (num(&w[0], "error_phi") / num(&w[1], "error_phi")).log2();
        assert_eq!(num(&w[1], "order_phi"), order);
    }
    // Cut to the first grid and resumed: the same table.
    let first: String = full.lines().take(2).map(|l| format!("{l}\n")).collect();
    std::fs::write(dir.join("convergence.csv"), first).unwrap();
    let (code, err) = granstokes(&args("8..32", &["--resume"]));
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(records(&read(&dir.join("convergence.csv"))), records(&full));
    // Another range is another study.
    let (code, err) = granstokes(&args("4..32", &["--resume"]));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--cells"), "{err}");
    // --i-min has no resume: refused, and nothing is deleted.
    std::fs::write(dir.join("i_min.csv"), "kept\n").unwrap();
    let (code, err) = granstokes(&["convergence", "fig3-rd2", "--i-min", "1e-7..1e-8", "--resume", "--out", d]);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(read(&dir.join("i_min.csv")), "kept\n");
    // The 10^6-cell bound holds for --cells.
    let (code, err) = granstokes(&["convergence", "fig3-rd2", "--cells", "2000000000..2000000000", "--out", d]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("`--cells`") && err.contains("at most 1000000"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_table_cut_mid_row_is_repaired_not_glued_to() {
    let dir = tmpdir("integrity-cut");
    assert_eq!(map(&dir, &[]).0, Some(0));
    let full = read(&dir.join("stability.csv"));
    let cut = &full[..full.len() - 7];
    std::fs::write(dir.join("stability.csv"), cut).unwrap();
    let (code, err) = map(&dir, &["--resume"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("cut short"), "{err}");
    let resumed = read(&dir.join("stability.csv"));
    assert_eq!(records(&resumed), records(&full));
    assert_eq!(granstokes(&["plot", dir.to_str().unwrap()]).0, Some(0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shards_in_order_are_the_whole_map_even_when_some_are_empty() {
    let dir = tmpdir("integrity-shards");
    assert_eq!(map(&dir.join("whole"), &[]).0, Some(0));
    let mut cat = String::new();
    for i in 1..=5 {
        let part = dir.join(format!("part{i}"));
        let (code, err) = map(&part, &["--shard", &format!("{i}/5")]);
        assert_eq!(code, Some(0), "{err}");
        cat.push_str(&read(&part.join("stability.csv")));
    }
    // Shard 1 of 5 of three points is empty, and still names the columns.
    assert_eq!(read(&dir.join("part1/stability.csv")).lines().count(), 1);
    assert_eq!(records(&cat), records(&read(&dir.join("whole/stability.csv"))));
    std::fs::create_dir_all(dir.join("cat")).unwrap();
    std::fs::write(dir.join("cat/stability.csv"), &cat).unwrap();
    assert_eq!(granstokes(&["plot", dir.join("cat").to_str().unwrap()]).0, Some(0));
    // A header-only table is said to have no rows.
    let (code, err) = granstokes(&["plot", dir.join("part1").to_str().unwrap()]);
    assert_eq!(code, Some(2));
    assert!(err.contains("no rows"), "{err}");
    // Shards beyond counting are refused, not wrapped round.
    for bad in ["9223372036854775808/9223372036854775808", "18446744073709551615/18446744073709551615"] {
        let (code, err) = map(&dir.join("bad"), &["--shard", bad]);
        assert_eq!(code, Some(2), "{bad}: {err}");
        assert!(err.contains("`--shard`"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn each_command_owns_the_files_it_leaves() {
    let cwd = tmpdir("integrity-own");
    std::fs::create_dir_all(&cwd).unwrap();
    let run = |args: &[&str]| {
        let out = bin().args(args).current_dir(&cwd).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    };
    run(&["run", "fig3-rd2", "--set", "grid.cells=20", "--set", "output.times=[1.0]", "--plot"]);
    let own = read(&cwd.join("out/fig3-rd2/steady.csv"));
    run(&["steady", "fig3-rd2", "--set", "grid.cells=20", "--set", "mixture.size_ratio=4"]);
    assert_eq!(read(&cwd.join("out/fig3-rd2/steady.csv")), own, "steady wrote into run's directory");
    assert!(cwd.join("out/fig3-rd2/steady/steady.csv").exists());
    // A new map leaves none of the previous map's charts.
    let st = cwd.join("st");
    assert_eq!(map(&st, &["--methods", "bdf-band,adams-band", "--grid", "mixture.size_ratio=2..3:2"]).0, Some(0));
    assert!(st.join("stability-adams-band.svg").exists());
    assert_eq!(map(&st, &["--methods", "bdf-band", "--grid", "mixture.size_ratio=2..3:2"]).0, Some(0));
    let names: Vec<String> = std::fs::read_dir(&st).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(!names.iter().any(|n| n.contains("adams")), "{names:?}");
    assert!(!names.iter().any(|n| n.contains(".tmp")), "a temporary file was left: {names:?}");
    let _ = std::fs::remove_dir_all(&cwd);
}

#[test]
fn built_in_names_are_not_hidden_by_the_working_directory() {
    let cwd = tmpdir("integrity-names");
    std::fs::create_dir_all(cwd.join("fig3-rd2")).unwrap();
    std::fs::write(cwd.join("mycase"), "[mixture]\nsize_ratio = 3.0\n").unwrap();
    std::fs::write(cwd.join("my case.toml"), "[mixture]\nsize_ratio = 3.0\n").unwrap();
    std::fs::write(cwd.join("café.toml"), "[mixture]\nsize_ratio = 3.0\n").unwrap();
    let run = |args: &[&str]| {
        let out = bin().args(args).current_dir(&cwd).output().unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    assert_eq!(run(&["scales", "fig3-rd2"]).0, Some(0));
    let (code, err) = run(&["scales", "mycase"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("not a built-in case") && err.contains("/"), "{err}");
    assert_eq!(run(&["scales", "./mycase"]).0, Some(0));
    for (file, name) in [("my case.toml", "my_case"), ("café.toml", "café")] {
        let (code, err) = run(&["steady", file, "--set", "grid.cells=8"]);
        assert_eq!(code, Some(0), "{err}");
        assert!(cwd.join("out").join(name).join("steady/steady.csv").exists(), "{err}");
    }
    let _ = std::fs::remove_dir_all(&cwd);
}

/// Runs with a deadline; `None` when it had to be killed.
fn run_within(cmd: &mut Command, limit: Duration) -> Option<(i32, String)> {
    let mut child = cmd.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
            return Some((status.code().unwrap_or(-1), err));
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn special_files_as_inputs_are_refused_at_once() {
    let dir = tmpdir("integrity-special");
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("fifo.csv");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let fifo_toml = dir.join("fifo.toml");
    assert!(Command::new("mkfifo").arg(&fifo_toml).status().unwrap().success());
    let nan_first = dir.join("nan.csv");
    std::fs::write(&nan_first, "z_hat,phi_s\nnan,0.5\n0,0.5\n1,0.5\n").unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    for file in ["/dev/zero", fifo.to_str().unwrap(), nan_first.to_str().unwrap()] {
        let r = run_within(bin().args(["run", "fig3-rd2", "--set", "initial.kind=file", "--set", &format!("initial.file=\"{file}\""), "--out", o]), Duration::from_secs(20));
        let (code, err) = r.unwrap_or_else(|| panic!("{file}: still running after 20 s"));
        assert_eq!(code, 2, "{file}: {err}");
        assert!(err.contains("`initial.file`"), "{file}: {err}");
        assert!(!out.exists(), "{file}: wrote {o}");
    }
    for case in ["/dev/zero", fifo_toml.to_str().unwrap(), "/dev/null/x.toml", "/"] {
        let r = run_within(bin().args(["steady", case, "--out", o]), Duration::from_secs(20));
        let (code, err) = r.unwrap_or_else(|| panic!("{case}: still running after 20 s"));
        assert_eq!(code, 2, "{case}: {err}");
        assert!(err.contains("`CASE`"), "{case}: {err}");
    }
    // A bad --out is bad input, naming --out.
    std::fs::write(dir.join("plain"), "").unwrap();
    std::os::unix::fs::symlink(dir.join("nowhere"), dir.join("dangling")).unwrap();
    for bad in [dir.join("plain"), dir.join("dangling"), PathBuf::from("/dev/null")] {
        let (code, err) = granstokes(&["steady", "fig3-rd2", "--set", "grid.cells=8", "--out", bad.to_str().unwrap()]);
        assert_eq!(code, Some(2), "{}: {err}", bad.display());
        assert!(err.contains("`--out`"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_closed_stderr_does_not_stop_the_work() {
    let dir = tmpdir("integrity-stderr");
    let mut child = bin()
        .args(["run", "fig3-rd2", "--set", "grid.cells=200", "--set", "output.times=[1.0,10.0]", "--plot", "--out", dir.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
    for f in ["profiles.csv", "run.json", "steady.csv", "profiles.svg", "spacetime.png", "rhomboid.png"] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn jobs_are_clamped_to_the_cores_and_points() {
    let dir = tmpdir("integrity-jobs");
    let (code, err) = granstokes(&[
        "stability", "fig3-rd2", "--set", "grid.cells=8", "--set", "output.times=[1e-2]", "--grid", "mixture.chi_mu=-0.01..0.01:3", "--jobs", "100000",
        "--out", dir.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("--jobs 100000: running"), "{err}");
    assert_eq!(read(&dir.join("stability.csv")).lines().count(), 4);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn whole_number_axes_run_their_distinct_values() {
    let dir = tmpdir("integrity-axes");
    let d = dir.to_str().unwrap();
    let (code, err) = granstokes(&["stability", "fig3-rd2", "--set", "grid.cells=8", "--set", "output.times=[1e-2]", "--grid", "solver.max_order=1..5:5", "--out", d]);
    assert_eq!(code, Some(0), "{err}");
    let (h, rows) = common::read_csv(&dir.join("stability.csv"));
    let outcome = h.iter().position(|x| x == "outcome").unwrap();
    assert_eq!(rows.len(), 5);
    assert!(rows.iter().all(|r| r[outcome] != "invalid input"), "{rows:?}");
    let (code, err) = granstokes(&["stability", "fig3-rd2", "--set", "output.times=[1e-2]", "--grid", "grid.cells=4..8:10:log", "--out", d]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("5 distinct whole values of 10"), "{err}");
    assert_eq!(read(&dir.join("stability.csv")).lines().count(), 6);
    let (code, err) = granstokes(&["stability", "fig3-rd2", "--set", "grid.cells=8", "--set", "output.times=[1e-2]", "--grid", "mixture.chi_mu=-0.01..0.02:4", "--out", d]);
    assert_eq!(code, Some(0), "{err}");
    let (h, rows) = common::read_csv(&dir.join("stability.csv"));
    let x = h.iter().position(|c| c == "x").unwrap();
    assert_eq!(rows.iter().map(|r| r[x].clone()).collect::<Vec<_>>(), ["-0.01", "0.0", "0.01", "0.02"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_whole_table_set_changes_only_the_keys_it_names() {
    let dir = tmpdir("integrity-merge");
    let (code, err) = granstokes(&["run", "fig5-chimu-0.03", "--set", "grid.cells=8", "--set", "output.times=[1e-3]", "--set", "mixture={d_large=143e-6}", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    let run: serde_json::Value = serde_json::from_str(&read(&dir.join("run.json"))).unwrap();
    assert_eq!(run["case"]["mixture"]["chi_mu"], -0.03);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plot_draws_a_profile_beyond_double_precision() {
    let dir = tmpdir("integrity-inf");
    let (code, err) = granstokes(&["run", "fig3-rd2", "--set", "grid.cells=8", "--set", "output.times=[1e-2]", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    let text = read(&dir.join("profiles.csv"));
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // Infinite, not a number, and finite but with a range beyond double
    // precision (1.7e308 - (-1.7e308) overflows).
    for (k, v) in [(3, "inf"), (10, "-inf"), (11, "1.7e308"), (12, "-1.7e308"), (13, "nan")] {
        let mut f: Vec<String> = lines[k].split(',').map(String::from).collect();
        f[6] = v.into();
        lines[k] = f.join(",");
    }
    std::fs::write(dir.join("profiles.csv"), lines.join("\n") + "\n").unwrap();
    let (code, err) = granstokes(&["plot", dir.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Starts `args`, waits for `marker` on its stderr, sends SIGINT, and
/// returns the exit code and all of stderr.
fn interrupt_after(args: &[&str], marker: &str, limit: Duration) -> (Option<i32>, String) {
    use std::io::BufRead;
    let mut child = bin().args(args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let mut err = String::new();
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap());
    let start = Instant::now();
    loop {
        let mut line = String::new();
        if lines.read_line(&mut line).unwrap() == 0 || start.elapsed() > limit {
            break;
        }
        err.push_str(&line);
        if line.contains(marker) {
            std::thread::sleep(Duration::from_millis(300));
            assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
            break;
        }
    }
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut lines, &mut rest).unwrap();
    err.push_str(&rest);
    (child.wait().unwrap().code(), err)
}

#[test]
fn ctrl_c_stops_the_steady_state_and_the_charts() {
    let dir = tmpdir("integrity-sigint");
    // run --plot: the run is short, the steady state on 200 000 cells long.
    let d = dir.join("run");
    let (code, err) = interrupt_after(
        &["run", "fig3-rd2", "--set", "grid.cells=200000", "--set", "output.times=[1e-9]", "--plot", "--out", d.to_str().unwrap()],
        "the exact steady state on",
        Duration::from_secs(120),
    );
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("interrupted while drawing"), "{err}");
    let run: serde_json::Value = serde_json::from_str(&read(&d.join("run.json"))).unwrap();
    assert_eq!(run["status"], "ok", "the run itself finished");
    assert!(!d.join("steady.csv").exists() && !d.join("profiles.svg").exists());
    // steady on 10^6 cells is admitted (it writes no profiles), and stops.
    let s = dir.join("steady");
    let (code, err) = interrupt_after(&["steady", "fig3-rd2", "--set", "grid.cells=1000000", "--out", s.to_str().unwrap()], "the exact steady state on", Duration::from_secs(60));
    assert_eq!(code, Some(130), "{err}");
    assert!(!s.join("steady.csv").exists());
    assert_eq!(granstokes(&["scales", "fig3-rd2", "--set", "grid.cells=1000000"]).0, Some(0));
    // A sweep stopped in its reference does not call it a failure.
    let w = dir.join("sweep");
    let (code, err) = interrupt_after(
        &["sweep", "fig3-rd2", "--set", "grid.cells=2000", "--methods", "bdf-band", "--rtol", "1e-4", "--out", w.to_str().unwrap()],
        "reference at rtol",
        Duration::from_secs(60),
    );
    assert_eq!(code, Some(130), "{err}");
    assert!(!err.contains("failed"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn undefined_quantities_are_absent_not_nan() {
    let dir = tmpdir("integrity-nan");
    for (case, sets, column) in [("fig2a-mono", vec![], "phi_com_z_hat"), ("fig3-rd2", vec!["--set", "model=segregation"], "wall_friction")] {
        let out = dir.join(case);
        let mut a = vec!["run", case, "--set", "grid.cells=8", "--set", "output.times=[1e-2]", "--out", out.to_str().unwrap()];
        a.extend(sets);
        let (code, err) = granstokes(&a);
        assert_eq!(code, Some(0), "{err}");
        let text = read(&out.join("history.csv"));
        assert!(!text.contains("NaN"), "{case}: {text}");
        let (h, rows) = common::read_csv(&out.join("history.csv"));
        let c = h.iter().position(|x| x == column).unwrap();
        assert!(rows.iter().all(|r| r[c].is_empty()), "{case}: {column} {rows:?}");
    }
    let s = dir.join("steady");
    let (code, err) = granstokes(&["steady", "fig3-rd2", "--set", "grid.cells=8", "--set", "mixture.size_ratio=1", "--out", s.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    let scales = read(&s.join("scales.json"));
    assert!(!scales.contains("null") && !scales.contains("t_f"), "{scales}");
    let _ = std::fs::remove_dir_all(&dir);
}
