//! `granstokes convergence` writes the error against the exact steady state
//! per grid with the observed order, and the order approaches 2.

use std::process::Command;

#[test]
fn convergence_command_reports_second_order() {
    let dir = std::env::temp_dir().join(format!("granstokes-conv-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_granstokes"))
        .args(["convergence", "fig3-rd2", "--cells", "25..100", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut rd = csv::Reader::from_path(dir.join("convergence.csv")).unwrap();
    let h = rd.headers().unwrap().clone();
    let col = |name: &str| h.iter().position(|x| x == name).unwrap();
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 3, "25, 50, 100 cells");
    let cells: Vec<usize> = rows.iter().map(|r| r[col("cells")].parse().unwrap()).collect();
    assert_eq!(cells, [25, 50, 100]);
    let last = &rows[2];
    common_chart(&dir);
    for k in ["order_phi", "order_u_hat"] {
        let o: f64 = last[col(k)].parse().unwrap();
        // Measured 1.83 (phi) and 1.97 (u) between 50 and 100 cells.
        assert!(o > 1.7 && o < 2.3, "{k} = {o}");
    }
    // Cut after the first grid (as an interruption leaves it) and resume:
    // the same rows, the first kept, the others computed again.
    let full = std::fs::read_to_string(dir.join("convergence.csv")).unwrap();
    let cut: String = full.lines().take(2).map(|l| format!("{l}\n")).collect();
    std::fs::write(dir.join("convergence.csv"), &cut).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_granstokes"))
        .args(["convergence", "fig3-rd2", "--cells", "25..100", "--resume", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("(kept)"));
    let strip = |t: &str| -> Vec<String> {
        let mut rd = csv::Reader::from_reader(t.as_bytes());
        let h = rd.headers().unwrap().clone();
        let w = h.iter().position(|x| x == "wall_seconds").unwrap();
        rd.records().map(|r| r.unwrap().iter().enumerate().filter(|(k, _)| *k != w).map(|(_, v)| v.to_string()).collect::<Vec<_>>().join(",")).collect()
    };
    assert_eq!(strip(&std::fs::read_to_string(dir.join("convergence.csv")).unwrap()), strip(&full));
    let (code, err) = {
        let o = Command::new(env!("CARGO_BIN_EXE_granstokes")).args(["convergence", "fig3-rd2", "--cells", "abc"]).output().unwrap();
        (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    assert_eq!(code, Some(2));
    assert!(err.contains("`--cells`"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

mod common;

/// The log–log chart exists, parses, and labels its axes.
fn common_chart(dir: &std::path::Path) {
    let t = common::check_chart(&dir.join("convergence"));
    assert!(t.iter().any(|x| x == "cells N") && t.iter().any(|x| x.contains("slope")), "{t:?}");
}
