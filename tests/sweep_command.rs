//! `granstokes sweep`: a small work–precision sweep writes every column,
//! charts with one series per method, errors that fall with rtol for BDF,
//! and shards whose CSVs concatenate into the unsharded one.

mod common;
use common::{check_chart, granstokes, read_csv, tmpdir};

const COLUMNS: [&str; 21] = [
    "method", "rtol", "atol", "cells", "status", "flag", "t_hat_reached", "error_u_hat_max", "error_phi_max",
    "error_u_hat_final", "error_phi_final", "wall_seconds", "repeats", "steps", "rhs_evals", "rhs_evals_jac",
    "jac_evals", "lin_setups", "nonlin_iters", "err_test_fails", "method",
];

#[test]
fn small_sweep_writes_columns_charts_and_falling_errors() {
    let dir = tmpdir("sweep");
    let (code, err) = granstokes(&[
        "sweep", "fig3-rd2", "--set", "grid.cells=50", "--methods", "bdf-band,ida-band", "--rtol", "1e-4..1e-6",
        "--repeat", "1", "--out", dir.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let (h, rows) = read_csv(&dir.join("sweep.csv"));
    for c in &COLUMNS[..20] {
        assert!(h.iter().any(|x| x == c), "no column {c} in {h:?}");
    }
    assert_eq!(rows.len(), 6, "2 methods × 3 tolerances");
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let num = |r: &Vec<String>, n: &str| r[col(n)].parse::<f64>().unwrap();
    for r in &rows {
        assert_eq!(r[col("status")], "ok", "{r:?}");
        assert!(num(r, "wall_seconds") > 0.0 && num(r, "steps") > 0.0);
        // Achieved errors are of the order of the tolerance (measured 0.3–3 rtol).
        let e = num(r, "error_u_hat_max").max(num(r, "error_phi_max"));
        assert!(e < 20.0 * num(r, "rtol"), "{r:?}");
    }
    let bdf: Vec<f64> = rows
        .iter()
        .filter(|r| r[col("method")] == "bdf-band")
        .map(|r| num(r, "error_u_hat_max").max(num(r, "error_phi_max")))
        .collect();
    assert_eq!(bdf.len(), 3);
    assert!(bdf[0] > bdf[1] && bdf[1] > bdf[2], "BDF errors must fall with rtol: {bdf:?}");
    // The reference is checked against IDA, and the two agree far below the swept errors.
    let rec: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    let d = rec["reference"]["difference_u_hat"].as_f64().unwrap().max(rec["reference"]["difference_phi"].as_f64().unwrap());
    assert!(d < 1e-9, "reference vs check: {d}");
    // One series per method in each of the two panels.
    let texts = check_chart(&dir.join("work-precision"));
    for m in ["bdf-band", "ida-band"] {
        assert_eq!(texts.iter().filter(|t| t.as_str() == m).count(), 2, "{m} in {texts:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shards_concatenate_into_the_whole_sweep() {
    let base = tmpdir("shards");
    let args = |out: &str, shard: Option<&str>| {
        let mut a: Vec<String> = ["sweep", "fig2b-lithostatic", "--set", "grid.cells=30", "--methods", "bdf-band,bdf-klu", "--rtol", "1e-4..1e-5", "--repeat", "0", "--out", out]
            .iter()
            .map(|s| s.to_string())
            .collect();
        if let Some(s) = shard {
            a.extend(["--shard".to_string(), s.to_string()]);
        }
        a
    };
    let dirs: Vec<String> = ["whole", "s1", "s2"].iter().map(|d| base.join(d).to_string_lossy().into_owned()).collect();
    for (d, s) in dirs.iter().zip([None, Some("1/2"), Some("2/2")]) {
        let a = args(d, s);
        let (code, err) = granstokes(&a.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(code, Some(0), "{err}");
    }
    let text = |d: &str| std::fs::read_to_string(std::path::Path::new(d).join("sweep.csv")).unwrap();
    let joined = format!("{}{}", text(&dirs[1]), text(&dirs[2]));
    // Up to timings: blank out the wall_seconds column.
    let strip = |s: &str| -> Vec<String> {
        let mut r = csv::ReaderBuilder::new().has_headers(false).from_reader(s.as_bytes());
        let recs: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
        let w = recs[0].iter().position(|x| x == "wall_seconds").unwrap();
        recs.iter().map(|r| r.iter().enumerate().filter(|(k, _)| *k != w).map(|(_, v)| v).collect::<Vec<_>>().join(",")).collect()
    };
    let (whole, parts) = (strip(&text(&dirs[0])), strip(&joined));
    assert_eq!(whole.len(), 5, "header + 4 rows");
    assert_eq!(whole, parts);
    assert!(!text(&dirs[2]).starts_with("method"), "only shard 1 writes the header");
    let (code, err) = granstokes(&["sweep", "fig3-rd2", "--shard", "3/2"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("`--shard`"), "{err}");
    let (code, err) = granstokes(&["sweep", "fig3-rd2", "--methods", "bdf-klu-dq"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("`--methods`") && err.contains("solver.jacobian"), "{err}");
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn quasi_static_sweep_uses_an_ida_reference() {
    let dir = tmpdir("sweep-qs");
    let (code, err) = granstokes(&[
        "sweep", "fig3-rd2", "--set", "model=quasi-static", "--set", "solver.integrator=ida", "--set", "grid.cells=30",
        "--methods", "ida-band", "--rtol", "1e-4..1e-5", "--repeat", "0", "--out", dir.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let rec: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(rec["reference"]["method"], "ida-band");
    assert_eq!(rec["reference"]["check_method"], "ida-klu");
    let (h, rows) = read_csv(&dir.join("sweep.csv"));
    let st = h.iter().position(|x| x == "status").unwrap();
    assert!(rows.len() == 2 && rows.iter().all(|r| r[st] == "ok"), "{rows:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
