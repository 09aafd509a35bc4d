//! `granstokes run --plot` and `granstokes plot`: the charts of a run, of a
//! convergence study and of the figure-7 scale maps exist, parse, and carry
//! their axis labels.

mod common;
use common::{check_chart, granstokes, read_csv, tmpdir};

#[test]
fn run_plot_draws_profiles_spacetime_and_rhomboid() {
    let dir = tmpdir("plot");
    let d = dir.to_str().unwrap();
    let (code, err) = granstokes(&["run", "fig3-rd2", "--set", "grid.cells=40", "--set", "output.per_decade=4", "--out", d, "--plot"]);
    assert_eq!(code, Some(0), "{err}");
    let t = check_chart(&dir.join("profiles"));
    assert!(t.iter().any(|x| x == "φ_s") && t.iter().any(|x| x == "û = u/u_w"), "{t:?}");
    assert!(t.iter().any(|x| x == "exact steady state"), "{t:?}");
    let t = check_chart(&dir.join("spacetime"));
    // 1 to 1e5 with 4 per decade: 21 output times.
    assert!(t.iter().any(|x| x.contains("21 output times")), "{t:?}");
    check_chart(&dir.join("rhomboid"));
    // `plot` redraws from the files alone.
    std::fs::remove_file(dir.join("profiles.svg")).unwrap();
    let (code, err) = granstokes(&["plot", d]);
    assert_eq!(code, Some(0), "{err}");
    check_chart(&dir.join("profiles"));
    let (code, err) = granstokes(&["plot", "/nonexistent/dir"]);
    assert_eq!(code, Some(2), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn scales_map_matches_the_point_values() {
    let dir = tmpdir("scalemap");
    let d = dir.to_str().unwrap();
    let (code, err) = granstokes(&[
        "scales", "fig5-chimu-0.03", "--grid", "wall.friction=0.4..1.2:9", "--grid", "initial.phi=0.05..0.95:7", "--out", d,
    ]);
    assert_eq!(code, Some(0), "{err}");
    let (h, rows) = read_csv(&dir.join("scales-map.csv"));
    assert_eq!(rows.len(), 63);
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    // Each point equals `granstokes scales` of that case alone.
    let r = &rows[10];
    let (mu, phi) = (r[col("x")].clone(), r[col("y")].clone());
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_granstokes"))
        .args(["scales", "fig5-chimu-0.03", "--set", &format!("wall.friction={mu}"), "--set", &format!("initial.phi={phi}"), "--format", "json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in ["Sc", "Pe_sr"] {
        let map: f64 = r[col(k)].parse().unwrap();
        assert!((map / v[k].as_f64().unwrap() - 1.0).abs() < 1e-12, "{k}: {map} vs {}", v[k]);
    }
    // Sc falls as mu_w rises (figure 7a): compare the ends of a row.
    let sc = |k: usize| rows[k][col("Sc")].parse::<f64>().unwrap();
    assert!(sc(0) > 10.0 * sc(8), "Sc(mu_w = 0.4) = {}, Sc(1.2) = {}", sc(0), sc(8));
    check_chart(&dir.join("sc-map"));
    check_chart(&dir.join("pe_sr-map"));
    let _ = std::fs::remove_dir_all(&dir);
}
