//! Bad input: each gives one clear error naming the key and the reason,
//! exit code 2, and writes nothing. A solver failure exits 1, keeps the
//! profiles written so far and records the flag, t_hat_reached and the
//! statistics in run.json.

use std::path::PathBuf;
use std::process::Command;

fn granstokes(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_granstokes")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn fresh_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("granstokes-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn each_bad_input_names_its_key_exits_2_and_writes_nothing() {
    let cases: &[(&[&str], &str, &str)] = &[
        (&["--set", "wall.presure=300"], "wall.presure", "unknown field `presure`"),
        (&["--set", "wall.pressure=high"], "wall.pressure", "invalid type"),
        (&["--set", "wall.friction=0.3"], "wall.friction", "must exceed rheology.mu1"),
        (&["--set", "mixture.size_ratio=0.5"], "mixture.size_ratio", "must lie in [1, 100]"),
        (&["--set", "initial.phi=1.5"], "initial.phi", "[0, 1]"),
        (&["--set", "grid.cells=3"], "grid.cells", "at least 4"),
        (&["--set", "solver.rtol=0"], "solver.rtol", "0 < rtol"),
        (&["--set", "output.times=[10.0,1.0]"], "output.times", "increase strictly"),
        (&["--set", "initial.kind=file", "--set", "initial.file=/nonexistent/phi.csv"], "initial.file", "does not exist"),
        (&["--set", "solver.linear_solver=klu", "--set", "solver.jacobian=dq"], "solver.jacobian", "solver.linear_solver"),
        (&["--set", "material.solid_fraction=1.2"], "material.solid_fraction", "0 < material.solid_fraction <= 1"),
        (&["--set", "model=quantum"], "model", "unknown variant"),
        (&["--set", "model=quasi-static"], "solver.integrator", "ida"),
        (&["--set", "solver.integrator=ida", "--set", "solver.nonlinear=fixed-point"], "solver.nonlinear", "ida"),
        (&["--set", "solver.max_order=7"], "solver.max_order", "1..=5"),
        (&["--set", "solver.lsetup_frequency=0"], "solver.lsetup_frequency", "must be >= 1"),
        (&["--set", "solver.recoveries=-1"], "solver.recoveries", "must be from 0"),
        (&["--set", "solver.threads=3"], "solver.threads", "must be 1, 2 or 0"),
        (&["--set", "rheology.blend=-0.1"], "rheology.blend", ""),
        (&["--set", "solver.jac_eval_frequency=-2"], "solver.jac_eval_frequency", "must be >= 1"),
        (&["--set", "solver.nonlin_conv_coef=0"], "solver.nonlin_conv_coef", "must be > 0"),
        (&["--set", "solver.eps_lin=-1"], "solver.eps_lin", "must be > 0"),
        (&["--set", "solver.init_step=0"], "solver.init_step", "must be > 0"),
        (&["--set", "solver.delta_gamma_max=0"], "solver.delta_gamma_max", "must be a finite fraction > 0"),
        // Not finite, or out of range, where a type allows it.
        (&["--set", "solver.atol=inf"], "solver.atol", "finite"),
        (&["--set", "solver.atol_u=inf"], "solver.atol_u", "must lie in"),
        (&["--set", "solver.atol_phi=nan"], "solver.atol_phi", "must lie in"),
        (&["--set", "solver.init_step=inf"], "solver.init_step", "finite"),
        (&["--set", "solver.eps_lin=inf"], "solver.eps_lin", "finite"),
        (&["--set", "solver.eps_lin=1.5"], "solver.eps_lin", "below 1"),
        (&["--set", "solver.step_control=bogus"], "solver.step_control", "expected `filtered` or `arkode`"),
        (&["--set", "solver.step_safety=2"], "solver.step_safety", "<= 1"),
        (&["--set", "solver.step_hold=30"], "solver.step_hold", "below the growth limit"),
        (&["--set", "solver.step_max_rejects=0"], "solver.step_max_rejects", "at least 1"),
        (&["--set", "solver.predictor=9"], "solver.predictor", "at most 5"),
        (&["--set", "solver.integrator=dirk", "--set", "solver.deduce_rhs=false"], "solver.deduce_rhs", "deduced stage derivatives"),
        (&["--set", "solver.nonlin_conv_coef=inf"], "solver.nonlin_conv_coef", "finite"),
        (&["--set", "output.times=[nan]"], "output.times", "finite"),
        (&["--set", "output.times=[1.0,inf]"], "output.times", "finite"),
        (&["--set", "segregation.b=nan"], "segregation.b", "must lie in"),
        (&["--set", "segregation.e=inf"], "segregation.e", "must lie in"),
        (&["--set", "mixture.chi_mu=nan"], "mixture.chi_mu", "(-1, 1)"),
        (&["--set", "grid.cells=2000000"], "grid.cells", "at most"),
        (&["--set", "grid.cells=100000", "--set", "output.per_decade=20"], "grid.cells", "GB"),
        (&["--set", "output.per_decade=2000"], "output.per_decade", "at most 1000"),
        // Beyond what the model and double precision carry (they failed at t = 0 with a bare flag).
        (&["--set", "material.grain_density=1e300"], "material.grain_density", "must lie in [1, 100000]"),
        (&["--set", "mixture.d_large=1e300"], "mixture.d_large", "must lie in"),
        (&["--set", "wall.velocity=1e300"], "wall.velocity", "must lie in"),
        (&["--set", "wall.pressure=5e-324"], "wall.pressure", "got 5e-324"),
        (&["--set", "solver.atol=5e-324"], "solver.atol", "at least 1e-300"),
        (&["--set", "domain.depth=5e-324"], "domain.depth", "must lie in"),
        (&["--set", "rheology.mu2=1e300"], "rheology.mu2", "<= 10"),
        (&["--set", "rheology.mu_inf=1e12"], "rheology.mu_inf", "must lie in [0, 10]"),
        (&["--set", "rheology.i_min=1e-30"], "rheology.i_min", "must lie in [1e-20, 1]"),
        (&["--set", "mixture.size_ratio=1e300"], "mixture.size_ratio", "must lie in"),
        // Short, true messages.
        (&["--set", "rheology.i1=1e-300"], "rheology.i1", "got 1e-300"),
        (&["--set", "solver.max_steps=9223372036854775808"], "solver.max_steps", "too large for a whole number"),
        (&["--set", "grid.cells=-9223372036854775808"], "grid.cells", "got -9223372036854775808"),
        (&["--set", "mixture=["], "mixture", "not a valid TOML value"),
        (&["--set", "grid.cells=1000000"], "grid.cells", "GB of profiles"),
        // Settings the model cannot reach.
        (&["--set", "rheology.law=jop", "--set", "wall.friction=0.6", "--set", "wall.condition=stress"], "wall.friction", "below rheology.mu2"),
        // The name is a directory under out/.
        (&["--set", "name=\"../../x\""], "name", "plain file name"),
        (&["--set", "name=\"/tmp/x\""], "name", "plain file name"),
        (&["--set", "name=\"\""], "name", "plain file name"),
        // Every unknown key at once.
        (&["--set", "wall.bogus=1", "--set", "grid.x=2", "--set", "solver.foo=1"], "grid.x, wall.bogus, solver.foo", "unknown field"),
    ];
    for (k, (extra, key, reason)) in cases.iter().enumerate() {
        let dir = fresh_dir(&format!("bad{k}"));
        let mut args = vec!["run", "fig3-rd2", "--out", dir.to_str().unwrap()];
        args.extend_from_slice(extra);
        let (code, err) = granstokes(&args);
        assert_eq!(code, 2, "{extra:?}: exit code {code}, stderr {err}");
        assert!(err.contains(&format!("`{key}`")), "{extra:?}: error does not name `{key}`: {err}");
        assert!(err.contains(reason), "{extra:?}: error does not say `{reason}`: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{extra:?}: one line expected: {err}");
        assert!(!dir.exists(), "{extra:?}: wrote {}", dir.display());
    }
    let (code, err) = granstokes(&["run", "no-such-case"]);
    assert_eq!(code, 2);
    assert!(err.contains("`CASE`") && err.contains("no-such-case"), "{err}");
}

#[test]
fn case_file_errors_are_one_short_line() {
    let dir = fresh_dir("toml");
    std::fs::create_dir_all(&dir).unwrap();
    let files = [
        ("unclosed.toml", "[mixture\nsize_ratio = 3.0\n".to_string()),
        ("deep.toml", format!("a = {}{}\n", "[".repeat(5000), "]".repeat(5000))),
        ("binary.toml", "\u{0}\u{1}".to_string()),
    ];
    for (name, body) in &files {
        let f = dir.join(name);
        std::fs::write(&f, body).unwrap();
        let out = dir.join("out");
        let (code, err) = granstokes(&["steady", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(err.contains("`CASE`"), "{name}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
        assert!(err.len() < 300, "{name}: {} characters: {err}", err.len());
        assert!(!out.exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn solver_failure_exits_1_and_keeps_what_was_computed() {
    let dir = fresh_dir("fail");
    let (code, err) = granstokes(&[
        "run", "fig3-rd2", "--out", dir.to_str().unwrap(), "--set", "grid.cells=20", "--set", "solver.max_steps=40",
        "--set", "output.times=[1e-9,1e5]",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("CV_TOO_MUCH_WORK") && err.contains("t_hat"), "{err}");
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["status"], "failed");
    assert_eq!(run["failure"]["flag_name"], "CV_TOO_MUCH_WORK");
    let reached = run["t_hat_reached"].as_f64().unwrap();
    assert!(reached > 1e-9 && reached < 1e5, "t_hat_reached {reached}");
    assert!(run["stats"]["steps"].as_i64().unwrap() >= 40);
    // The initial state and the first output time are on disk.
    let profiles = std::fs::read_to_string(dir.join("profiles.csv")).unwrap();
    assert_eq!(profiles.lines().count(), 1 + 2 * 20, "header + two snapshots of 20 cells");
    let history = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    assert_eq!(history.lines().count(), 3);
}
