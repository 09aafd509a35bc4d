//! The built-in cases are compiled into the binary: a copy of it in an empty
//! directory, run from there, lists all of them and runs one. The copy's
//! bytes do not name the checkout's `data/cases` directory, so it cannot be
//! reading the cases from the source tree.

use std::path::PathBuf;
use std::process::Command;

fn copied_binary() -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("granstokes-installed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let bin = dir.join("granstokes");
    std::fs::copy(env!("CARGO_BIN_EXE_granstokes"), &bin).unwrap();
    (dir, bin)
}

#[test]
fn a_copied_binary_lists_and_runs_the_built_in_cases() {
    let (dir, bin) = copied_binary();
    let sources: Vec<String> = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/data/cases"))
        .unwrap()
        .filter_map(|e| e.ok()?.path().file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    assert_eq!(sources.len(), 21, "the paper's 21 cases in data/cases");

    let out = Command::new(&bin).arg("cases").current_dir(&dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let listed: Vec<String> =
        String::from_utf8(out.stdout).unwrap().lines().map(|l| l.split_whitespace().next().unwrap_or("").to_string()).collect();
    for name in &sources {
        assert!(listed.contains(name), "`cases` from {} does not list {name}: {listed:?}", dir.display());
    }
    assert!(!listed.iter().any(|l| l.contains("invalid")));

    let out = Command::new(&bin)
        .args(["run", "fig3-rd2", "--set", "grid.cells=20", "--set", "output.times=[1.0]", "--out", "o"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(dir.join("o/profiles.csv").exists());

    let bytes = std::fs::read(&bin).unwrap();
    let cases_dir = concat!(env!("CARGO_MANIFEST_DIR"), "/data/cases");
    assert!(
        !bytes.windows(cases_dir.len()).any(|w| w == cases_dir.as_bytes()),
        "the binary names {cases_dir}: it may read the cases from the checkout"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
