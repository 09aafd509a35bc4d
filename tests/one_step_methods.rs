//! ARKODE's one-step methods on the model (fig3-rd2, N = 50): each
//! implicit method at rtol 1e-7 (atol 1e-9) agrees, at every output time,
//! with CVODE BDF + band at rtol 1e-12 to within twenty times its tolerance
//! (a second-order table's global error is about ten times it),
//! reaches the exact steady state to the scheme's discretisation error, and
//! conserves the mean of phi to 1e-12 (its stages are sums of the
//! conservative right-hand side); the explicit method on this stiff
//! problem stops with "too much work", in one line, within its step limit; a
//! table of the wrong kind is refused naming `solver.table`.

mod common;
use common::{case, granstokes};
use granstokes::integration::{simulate_quiet, steady_distance, Outcome, Problem};

fn run(sets: &[&str]) -> (Problem, Outcome) {
    let mut all = vec!["grid.cells=50"];
    all.extend_from_slice(sets);
    let c = case("fig3-rd2", &all);
    let p = Problem::new(&c.scene().unwrap());
    let o = simulate_quiet(&p).unwrap();
    (p, o)
}

#[test]
fn implicit_runge_kutta_agrees_with_the_reference_and_conserves_phi() {
    let (p, r) = run(&["solver.rtol=1e-12", "solver.atol=1e-14"]);
    assert!(r.ok());
    let d = &p.disc;
    let mean = |y: &[f64]| (0..d.n).map(|i| d.phi(y, i)).sum::<f64>() / d.n as f64;
    let methods = [
        "dirk", "dirk:ARKODE_TRBDF2_3_3_2", "dirk:ARKODE_ESDIRK547L2SA_7_4_5", "dirk-klu", "dirk-gmres-analytic", "imex", "imex:ARKODE_ARK548L2SA_DIRK_8_4_5",
        "mri", "mri:ARKODE_MRI_GARK_IRK21a", "mri-klu",
    ];
    for method in methods {
        let (integrator, table) = method.split_once(':').map_or((method, None), |(a, b)| (a, Some(b)));
        let mut sets = vec!["solver.rtol=1e-7".to_string(), "solver.atol=1e-9".to_string()];
        let words: Vec<&str> = integrator.split('-').collect();
        sets.push(format!("solver.integrator={}", words[0]));
        if let Some(ls) = words.get(1) {
            sets.push(format!("solver.linear_solver={ls}"));
        }
        if words.get(2) == Some(&"analytic") {
            sets.push("solver.jacobian=analytic".into());
        }
        if let Some(t) = table {
            let key = if words[0] == "mri" { "coupling" } else { "table" };
            sets.push(format!("solver.{key}=\"{t}\""));
        }
        let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
        let (_, o) = run(&refs);
        assert!(o.ok(), "{method}: {:?}", o.error);
        let mut worst = 0.0f64;
        for (a, b) in o.snapshots.iter().zip(&r.snapshots).skip(1) {
            for i in 0..d.n {
                worst = worst.max((d.u(&a.y, i) - d.u(&b.y, i)).abs()).max((d.phi(&a.y, i) - d.phi(&b.y, i)).abs());
            }
        }
        eprintln!("{method}: {} steps, max difference from the reference {worst:.2e}", o.stats.steps);
        assert!(worst < 20.0 * 1e-7, "{method}: {worst:e} from the reference");
        let (ep, eu) = steady_distance(&p, &o.last().y);
        assert!(ep < 2e-3 && eu < 2e-3, "{method}: the steady state to {ep:e} (phi), {eu:e} (u_hat)");
        for s in &o.snapshots {
            assert!((mean(&s.y) - mean(&o.snapshots[0].y)).abs() < 1e-12, "{method}: mean phi moved at t_hat {}", s.t_hat);
        }
    }
}

#[test]
fn explicit_runge_kutta_on_the_stiff_case_stops_with_too_much_work() {
    // The work is bounded by the step limit, not by a clock: at most
    // 20 000 steps per output interval (the first interval fails; 20 000
    // Dormand–Prince steps at N = 200 take about half a second).
    let dir = common::tmpdir("erk");
    let (code, err) = granstokes(&[
        "run", "fig3-rd2", "--set", "solver.integrator=erk", "--set", "solver.max_steps=20000", "--set", "solver.recoveries=0", "--out", dir.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(1), "{err}");
    let line = err.lines().find(|l| l.starts_with("granstokes: error")).unwrap();
    assert!(line.contains("TOO_MUCH_WORK"), "{err}");
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["failure"]["flag_name"], "ARK_TOO_MUCH_WORK");
    let (steps, reached) = (run["stats"]["steps"].as_i64().unwrap(), run["t_hat_reached"].as_f64().unwrap());
    assert!(steps <= 20_000 && reached < 1.0, "{steps} steps to t_hat {reached}: the first output interval holds the limit");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_table_of_the_wrong_kind_is_refused() {
    for (sets, says) in [
        (["solver.integrator=erk", "solver.table=\"ARKODE_TRBDF2_3_3_2\""], "not an explicit table"),
        (["solver.integrator=dirk", "solver.table=\"ARKODE_NONE\""], "no table ARKODE 5.4 knows"),
        (["solver.integrator=bdf", "solver.table=\"ARKODE_TRBDF2_3_3_2\""], "takes no table"),
        (["solver.integrator=imex", "solver.table=\"ARKODE_ESDIRK436L2SA_6_3_4\""], "not the implicit half of an additive pair"),
        (["solver.integrator=mri", "solver.coupling=\"ARKODE_IMEX_MRI_GARK3a\""], "is an ImEx coupling"),
        (["solver.integrator=mri", "solver.coupling=\"ARKODE_TRBDF2_3_3_2\""], "not an MRI coupling"),
        (["solver.integrator=dirk", "solver.coupling=\"ARKODE_MRI_GARK_ERK45a\""], "takes no coupling"),
        (["solver.integrator=imex", "model=\"momentum\""], "needs model = \"coupled\""),
    ] {
        let (code, err) = granstokes(&["run", "fig3-rd2", "--set", sets[0], "--set", sets[1], "--out", "/nonexistent/never"]);
        assert_eq!(code, Some(2), "{err}");
        let key = ["table", "coupling", "integrator"].into_iter().find(|k| err.contains(&format!("`solver.{k}`"))).unwrap_or("none");
        assert!(key != "none" && err.contains(says), "{err}");
        assert_eq!(err.trim().lines().count(), 1);
    }
    let (code, err) = granstokes(&["sweep", "fig3-rd2", "--methods", "erk:ARKODE_SDIRK_2_1_2", "--out", "/nonexistent/never"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("`--methods`") && err.contains("ARKODE_DORMAND_PRINCE_7_4_5"), "{err}");
}

#[test]
fn docs_numerics_md_holds_the_stiff_limit_table() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/numerics.md")).unwrap();
    assert!(doc.contains(&granstokes::io::stiff_limits_markdown()), "docs/numerics.md's stiff-limit table is not `granstokes cases --tables`: regenerate it");
}
