//! An output directory is always one run's: a new run replaces the old
//! run's files as a whole, `run.json` says `running` while the run goes
//! and then `ok`, `failed` or `interrupted` (SIGINT: exit 130, the rows
//! written so far kept, whole), and a second writer is refused (exit 2,
//! naming the directory) while the first holds it.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granstokes"))
}

fn fresh(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("granstokes-outdir-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap()
}

/// Every row of `profiles.csv` has the header's number of fields.
fn whole_rows(dir: &Path) -> usize {
    let text = std::fs::read_to_string(dir.join("profiles.csv")).unwrap();
    let mut lines = text.lines();
    let width = lines.next().unwrap().split(',').count();
    let mut n = 0;
    for l in lines {
        assert_eq!(l.split(',').count(), width, "a cut row: {l}");
        n += 1;
    }
    assert!(text.ends_with('\n'));
    n
}

/// A run long enough to be interrupted (several seconds), started in the background.
fn long_run(dir: &Path, name: &str) -> Child {
    bin()
        .args(["run", "fig3-rd2", "--set", "grid.cells=3000", "--set", "solver.rtol=1e-10", "--set", "solver.atol=1e-12"])
        .args(["--set", &format!("name={name}"), "--out", dir.to_str().unwrap()])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits until the run in `dir` is integrating (run.json says running, the
/// initial profile is written).
fn wait_running(dir: &Path) {
    // At most a minute, in steps of 20 ms.
    for _ in 0..3000 {
        let ready = std::fs::read_to_string(dir.join("run.json")).ok().is_some_and(|t| t.contains("\"running\""))
            && std::fs::metadata(dir.join("profiles.csv")).is_ok_and(|m| m.len() > 1000);
        if ready {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("the run in {} did not start", dir.display());
}

#[test]
fn a_new_run_replaces_the_old_runs_files() {
    let dir = fresh("reuse");
    let d = dir.to_str().unwrap();
    let ok = bin().args(["run", "fig3-rd2", "--set", "grid.cells=20", "--plot", "--out", d]).output().unwrap();
    assert!(ok.status.success());
    assert!(dir.join("profiles.png").exists() && dir.join("steady.csv").exists());
    assert_eq!(run_json(&dir)["status"], "ok");
    // The same directory, a run that fails early, without --plot.
    let failed = bin()
        .args(["run", "fig3-rd2", "--set", "grid.cells=30", "--set", "solver.max_steps=40", "--set", "output.times=[1e-9,1e5]"])
        .args(["--set", "name=second", "--out", d])
        .output()
        .unwrap();
    assert_eq!(failed.status.code(), Some(1));
    let rec = run_json(&dir);
    assert_eq!(rec["status"], "failed");
    assert_eq!(rec["case"]["name"], "second");
    assert_eq!(rec["failure"]["flag_name"], "CV_TOO_MUCH_WORK");
    assert_eq!(whole_rows(&dir), 2 * 30, "the initial state and t_hat = 1e-9 of the second run only");
    for old in ["profiles.png", "spacetime.svg", "steady.csv", "rhomboid.csv", "scales.json"] {
        assert!(!dir.join(old).exists(), "{old} of the first run is still there");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigint_stops_the_run_and_keeps_what_it_wrote() {
    let dir = fresh("sigint");
    let mut child = long_run(&dir, "interrupted-run");
    wait_running(&dir);
    // A second writer into the same directory is refused meanwhile.
    let second = bin().args(["run", "fig3-rd2", "--set", "grid.cells=20", "--out", dir.to_str().unwrap()]).output().unwrap();
    assert_eq!(second.status.code(), Some(2));
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(err.contains("`--out`") && err.contains(dir.to_str().unwrap()) && err.contains("in use"), "{err}");
    assert_eq!(run_json(&dir)["status"], "running", "the refused run changed nothing");
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let status = child.wait().unwrap();
    let mut stderr = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(130), "{stderr}");
    let rec = run_json(&dir);
    assert_eq!(rec["status"], "interrupted", "{stderr}");
    assert_eq!(rec["case"]["name"], "interrupted-run");
    assert_eq!(rec["failure"]["flag_name"], "INTERRUPTED");
    let reached = rec["t_hat_reached"].as_f64().unwrap();
    assert!(reached > 0.0 && reached < 1e5, "t_hat_reached {reached}");
    assert!(rec["stats"]["steps"].as_i64().unwrap() > 0);
    let rows = whole_rows(&dir);
    assert!(rows >= 3000 && rows % 3000 == 0, "{rows} rows: whole snapshots only");
    let _ = std::fs::remove_dir_all(&dir);
}
