//! Fixed-point (functional) iteration on the stiff coupled problem: it
//! converges only for steps below the explicit stability limit, which scales
//! like dz^2, so the number of steps to reach a given time grows like N^2
//! (measured to t_hat = 0.01: 1375, 5854, 25227 steps for N = 10, 20, 40),
//! while BDF with Newton iteration is not limited that way. Over the whole
//! run (t_hat = 1e5) it fails with CV_TOO_MUCH_WORK (docs/numerics.md, the
//! table of every combination: N = 200 reaches t_hat = 1.2e-7 in 50 000 steps).

mod common;
use common::case;
use granstokes::integration::{simulate_quiet, Problem};

fn steps(n: usize, extra: &[&str]) -> i64 {
    let cells = format!("grid.cells={n}");
    let mut sets = vec![cells.as_str(), "output.times=[0.01]", "solver.rtol=1e-6", "solver.atol=1e-8", "solver.max_steps=2000000"];
    sets.extend_from_slice(extra);
    let o = simulate_quiet(&Problem::new(&case("fig3-rd2", &sets).scene().unwrap())).unwrap();
    assert!(o.ok(), "N = {n} {extra:?}: {:?}", o.error);
    o.stats.steps
}

#[test]
fn fixed_point_steps_grow_like_n_squared() {
    let fp = ["solver.integrator=adams", "solver.nonlinear=fixed-point"];
    let s: Vec<i64> = [10, 20, 40].iter().map(|&n| steps(n, &fp)).collect();
    eprintln!("fixed point: steps {s:?}");
    for w in s.windows(2) {
        let r = w[1] as f64 / w[0] as f64;
        // N^2 gives 4 per doubling.
        assert!(r > 3.2 && r < 5.5, "steps {s:?}: ratio {r}");
    }
    let bdf: Vec<i64> = [10, 40].iter().map(|&n| steps(n, &[])).collect();
    eprintln!("BDF + Newton: steps {bdf:?}");
    assert!((bdf[1] as f64) < 4.0 * bdf[0] as f64, "BDF steps {bdf:?} grow like N^2 too");
    assert!(bdf[1] * 5 < s[2], "BDF {bdf:?} vs fixed point {s:?}");
}

#[test]
fn fixed_point_fails_over_the_whole_run_with_a_named_flag() {
    let c = case("fig3-rd2", &["grid.cells=40", "solver.integrator=adams", "solver.nonlinear=fixed-point", "solver.max_steps=20000"]);
    let o = simulate_quiet(&Problem::new(&c.scene().unwrap())).unwrap();
    let e = o.error.expect("fixed-point iteration should not get through t_hat = 1e5");
    assert_eq!(e.flag_name(), Some("CV_TOO_MUCH_WORK"), "{e}");
    assert!(o.t_hat_reached < 1e5);
}
