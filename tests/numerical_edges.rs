//! The numerical edges of docs/numerics.md: the worst points of the chi_mu
//! line (R_d 2, p_w 300, both walls) and of the R_d × chi_mu map finish at
//! the default settings through the automatic recovery, which says where it
//! restarted; without it they fail, and the failure says where and why;
//! the paper's printed A_reg runs every built-in case through the blend of
//! mu(I)'s branches; the regularisation reports the creeping part of the
//! layer, and the wall friction reached is the steady state's.

mod common;

use common::{case, granstokes, tmpdir};
use granstokes::io::{builtin_cases, Case};
use granstokes::integration::steady_state;
use granstokes::integration::{simulate_quiet, Outcome, Problem};

/// Runs a case, finished or not.
fn run(c: &Case) -> (Problem, Outcome) {
    let p = Problem::new(&c.scene().unwrap());
    let o = simulate_quiet(&p).unwrap();
    (p, o)
}

/// The scheme keeps phi in [0, 1] up to the tolerance (docs/model.md §3);
/// the bound is 1e-6.
const PHI_SLACK: f64 = 1e-6;

fn phi_bounds(p: &Problem, o: &Outcome) -> (f64, f64) {
    let d = &p.disc;
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &o.snapshots {
        for i in 0..d.n {
            lo = lo.min(d.phi(&s.y, i));
            hi = hi.max(d.phi(&s.y, i));
        }
    }
    (lo, hi)
}

/// Runs the point with the default settings and with the recovery off.
fn edge(name: &str, sets: &[&str]) {
    let (p, o) = run(&case(name, sets));
    assert!(
        o.ok(),
        "{name} {sets:?}: {:?} at {}",
        o.error,
        o.t_hat_reached
    );
    assert!(
        !o.recoveries.is_empty(),
        "{name} {sets:?} is expected to need a recovery"
    );
    for r in &o.recoveries {
        let at =
            r.at.as_ref()
                .expect("a failed step has a local error estimate");
        assert!(
            at.cell < p.disc.n && (0.0..=1.0).contains(&at.z_hat),
            "{r:?}"
        );
        assert!(
            r.max_order.is_some_and(|q| q < 5) || r.rtol < p.scene.solver.rtol,
            "{r:?} changed nothing"
        );
    }
    let (lo, hi) = phi_bounds(&p, &o);
    assert!(
        lo > -PHI_SLACK && hi < 1.0 + PHI_SLACK,
        "{name} {sets:?}: phi in [{lo:e}, {hi}]"
    );
    // The small grains are conserved through the restarts.
    let mean = |y: &[f64]| (0..p.disc.n).map(|i| p.disc.phi(y, i)).sum::<f64>() / p.disc.n as f64;
    let drift = (mean(&o.last().y) - mean(&o.snapshots[0].y)).abs();
    assert!(
        drift < 1e-9,
        "{name} {sets:?}: mean phi drifted by {drift:e}"
    );

    let mut off: Vec<&str> = sets.to_vec();
    off.push("solver.recoveries=0");
    let (p, o) = run(&case(name, &off));
    assert!(
        !o.ok(),
        "{name} {sets:?} finished without the recovery: this test no longer tests it"
    );
    let at = o.failed_at.expect("a failure says where");
    assert!(at.cell < p.disc.n && !at.class.is_empty());
}

#[test]
fn chi_mu_line_velocity_wall_worst_points_finish() {
    // Without the recovery: -0.5 and -0.8 stop with CV_CONV_FAILURE (t_hat
    // 440, 2.05e4), -0.6, -0.7, -0.9 with too much work (stability's
    // 50 000 steps per interval).
    for chi in ["-0.5", "-0.8"] {
        edge("fig5-chimu0.00", &[&format!("mixture.chi_mu={chi}")]);
    }
}

#[test]
fn chi_mu_line_stress_wall_worst_points_finish() {
    for chi in ["0.8", "0.9"] {
        edge(
            "fig5-chimu0.00",
            &["wall.condition=stress", &format!("mixture.chi_mu={chi}")],
        );
    }
}

#[test]
fn map_worst_point_finishes() {
    // fig3-rd2's R_d × chi_mu map: (2.88, 0.5) stopped with CV_CONV_FAILURE.
    edge(
        "fig3-rd2",
        &["mixture.size_ratio=2.88", "mixture.chi_mu=0.5"],
    );
}

/// With `rheology.a_reg = 15647` (the paper's printed value; mu jumps by
/// 1.2e-4 at I_1), every built-in case finishes at the default tolerances,
/// and its steady state is the exact one of the blended law.
#[test]
fn the_papers_a_reg_runs_every_builtin_case() {
    for name in builtin_cases() {
        let c = case(&name, &["rheology.a_reg=15647", "grid.cells=100"]);
        let (p, o) = run(&c);
        assert!(o.ok(), "{name}: {:?} at {}", o.error, o.t_hat_reached);
        assert!(
            p.disc.p.rheology.blend > 0.0,
            "{name}: the blend is on where the branches jump"
        );
        let (lo, hi) = phi_bounds(&p, &o);
        assert!(
            lo > -PHI_SLACK && hi < 1.0 + PHI_SLACK,
            "{name}: phi in [{lo:e}, {hi}]"
        );
    }
    let d = run(&case("fig3-rd2", &["grid.cells=100"])).0;
    assert_eq!(
        d.disc.p.rheology.blend, 0.0,
        "no blend where the branches meet"
    );
}

/// The wall friction reached at the plate: `mu_w` with a stress wall; with
/// a velocity wall, at the steady state, the exact steady state's
/// `mubar p / p_w` (below `mu_w`, which sets only the depth).
#[test]
fn wall_friction_is_reported_truthfully() {
    let c = case("fig3-rd2", &["grid.cells=100"]);
    let (p, o) = run(&c);
    let reached = p.disc.wall_friction(&o.last().y);
    let exact = steady_state(&p.scene).mu_c;
    assert!(
        (reached - exact).abs() < 1e-3 * exact,
        "{reached} against {exact}"
    );
    assert!(reached < p.disc.p.mu_w);
    let (p, o) = run(&case(
        "fig3-rd2",
        &["grid.cells=100", "wall.condition=stress"],
    ));
    assert!((p.disc.wall_friction(&o.last().y) - p.disc.p.mu_w).abs() < 1e-12);
}

/// `run` records the creeping fraction at each output time and warns,
/// naming rheology.i_min, where a material part of the layer creeps after
/// the momentum transient; not where the whole bed shears.
#[test]
fn the_regularisation_reports_itself() {
    let dir = tmpdir("creep");
    // `run` into `dir/tag`: its stderr and run.json.
    let run = |tag: &str, sets: &[&str]| {
        let out = dir.join(tag);
        let mut args = vec!["run", "fig3-rd2", "--out", out.to_str().unwrap()];
        for s in sets {
            args.extend(["--set", s]);
        }
        let (code, err) = granstokes(&args);
        assert_eq!(code, Some(0), "{err}");
        let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        (err, json)
    };
    let (err, json) = run("creeping", &["mixture.size_ratio=4.66", "mixture.chi_mu=0.5"]);
    assert!(err.contains("warning:") && err.contains("rheology.i_min"), "{err}");
    assert!(json["warnings"][0].as_str().unwrap().contains("rheology.i_min"));
    let creep = json["history"].as_array().unwrap().last().unwrap()["creeping_fraction"].as_f64().unwrap();
    assert!(creep > 0.2 && creep < 1.0, "{creep}");

    let (err, json) = run("shearing", &[]);
    assert!(!err.contains("warning:"), "{err}");
    assert_eq!(json["warnings"].as_array().unwrap().len(), 0);
    assert!(err.contains("velocity wall"), "the header names the wall condition: {err}");

    // The sensitivity to I_min: the centre of mass moves by more than 0.1
    // between 1e-7 and 1e-8 where the large grains creep.
    let out = dir.join("i_min");
    let (code, err) = granstokes(&[
        "convergence", "fig3-rd2", "--quiet", "--i-min", "1e-7..1e-8", "--set", "mixture.size_ratio=4.66", "--set", "mixture.chi_mu=0.5",
        "--out", out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let (head, rows) = common::read_csv(&out.join("i_min.csv"));
    let col = |k: &str| head.iter().position(|h| h == k).unwrap();
    assert_eq!(rows.len(), 2);
    let com: Vec<f64> = rows.iter().map(|r| r[col("phi_com_z_hat")].parse().unwrap()).collect();
    assert!((com[0] - com[1]).abs() > 0.1, "{com:?}");
    assert!(rows[1][col("change_phi")].parse::<f64>().unwrap() > 0.1);
}
