//! `granstokes stability`: BDF + band succeeds over chi_mu in [-0.1, 0.1] at
//! R_d = 2, and its final states match the exact steady state; a method
//! that must fail (Adams with fixed-point iteration) is classified as such.

mod common;
use common::{check_chart, granstokes, read_csv, tmpdir};

#[test]
fn bdf_band_succeeds_over_chi_mu_at_rd2() {
    let dir = tmpdir("stab");
    let (code, err) = granstokes(&[
        "stability", "fig5-chimu0.00", "--set", "grid.cells=50", "--grid", "mixture.chi_mu=-0.1..0.1:5",
        "--methods", "bdf-band,adams-fixedpoint", "--max-steps", "5000", "--out", dir.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let (h, rows) = read_csv(&dir.join("stability.csv"));
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    assert_eq!(rows.len(), 10);
    for r in rows.iter().filter(|r| r[col("method")] == "bdf-band") {
        assert_eq!(r[col("outcome")], "ok", "{r:?}");
        assert_eq!(r[col("t_hat_reached")].parse::<f64>().unwrap(), 1e5);
        // N = 50: the steady-state errors of tests/steady_state_coupled.rs (1.1e-4 phi).
        let e: f64 = r[col("steady_error_phi")].parse().unwrap();
        assert!(e < 5e-4, "{r:?}");
    }
    for r in rows.iter().filter(|r| r[col("method")] == "adams-fixedpoint") {
        assert_eq!(r[col("outcome")], "too much work", "{r:?}");
        assert!(r[col("t_hat_reached")].parse::<f64>().unwrap() < 1e5);
    }
    // One key: one chart, a row per method, with the paper's interval drawn.
    let texts = check_chart(&dir.join("stability"));
    assert!(texts.iter().any(|t| t == "ok") && texts.iter().any(|t| t == "too much work"), "{texts:?}");
    assert!(texts.iter().any(|t| t.contains("-0.033")), "{texts:?}");
    let (code, err) = granstokes(&["stability", "fig3-rd2", "--grid", "mixture.nonsense=0..1:3"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("`--grid`"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
