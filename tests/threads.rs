//! A large system's kernels on two threads (`solver.threads = 2`: the
//! vector operations, the band LU's two blocks, and the right-hand side's
//! (IDA: its residual) and the band Jacobian's two halves of cells;
//! with CVODE also `I - gamma J` and the error weights) give the same states, bit for bit,
//! and the same steps as on one, for CVODE and IDA; each half does the same operations as the loop
//! it came from, so any difference is a wrong split or a wrong stitch
//! where the halves meet. The threaded run also conserves phi (docs/model.md
//! §3: the segregation fluxes vanish on both walls) to rounding, as the
//! one-thread runs of `conservation.rs` do. A small system runs on one
//! thread whatever the setting.

mod common;

use granstokes::integration::{kernel_threads, simulate_quiet, Outcome, Problem};

/// Cells for a system just above the kernels' split size: two unknowns a
/// cell, 100 cells more than half of `par::PAR_MIN`.
fn cells() -> String {
    format!("grid.cells={}", sundials_wrap::par::PAR_MIN / 2 + 100)
}

fn run(integrator: &str, threads: u32) -> (usize, Outcome) {
    let c = common::case(
        "fig3-rd2",
        &[&cells(), "output.times=[1e-3, 3e-3]", "solver.rtol=1e-6", "solver.atol=1e-8", &format!("solver.integrator={integrator}"), &format!("solver.threads={threads}")],
    );
    let p = Problem::new(&c.scene().unwrap());
    let used = kernel_threads(&p.disc, &p.scene);
    let o = simulate_quiet(&p).unwrap();
    assert!(o.ok(), "{integrator}, {threads} threads: {:?}", o.error);
    (used, o)
}

#[test]
fn two_threads_give_the_same_states_as_one() {
    for integrator in ["bdf", "ida"] {
        let ((t1, one), (t2, two)) = (run(integrator, 1), run(integrator, 2));
        assert_eq!((t1, t2), (1, 2), "{integrator}: the threads the kernels got");
        assert_eq!(one.snapshots.len(), two.snapshots.len());
        for (a, b) in one.snapshots.iter().zip(&two.snapshots) {
            let same = a.y.iter().zip(&b.y).all(|(x, y)| x.to_bits() == y.to_bits());
            assert!(same, "{integrator}: at t_hat {} the states on one thread and on two differ", a.t_hat);
        }
        assert_eq!((one.stats.steps, one.stats.rhs_evals), (two.stats.steps, two.stats.rhs_evals), "{integrator}: the work");
        let n = two.snapshots[0].y.len() / 2;
        let mass = |y: &[f64]| (0..n).map(|i| y[2 * i + 1]).sum::<f64>() / n as f64;
        let m0 = mass(&two.snapshots[0].y);
        for s in &two.snapshots {
            let d = (mass(&s.y) - m0).abs();
            assert!(d <= 1e-12, "{integrator}, two threads: mean phi moved by {d:e} by t_hat {}", s.t_hat);
        }
        eprintln!("{integrator}: {} steps, the same bits on one thread and on two", two.stats.steps);
    }
}

#[test]
fn a_small_system_runs_on_one_thread() {
    let c = common::case("fig3-rd2", &["grid.cells=200", "solver.threads=2"]);
    let p = Problem::new(&c.scene().unwrap());
    assert_eq!(kernel_threads(&p.disc, &p.scene), 1);
}
