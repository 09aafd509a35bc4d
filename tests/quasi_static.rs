//! The quasi-static model (`model = "quasi-static"`, IDA): the momentum
//! balance without inertia is algebraic, IDACalcIC finds the consistent
//! velocity, and
//! - after the momentum transient its profiles agree with the full coupled
//!   model within t_nu / t_f (the coupled velocity lags the quasi-static one
//!   by about t_nu, while the concentration changes on t_f: the lag moves
//!   both fields by at most t_nu / t_f times their O(1) range);
//! - its steady state is the exact one of docs/model.md §4.

mod common;
use common::{case, run};
use granstokes::integration::steady_state;
use granstokes::physics::Scales;

#[test]
fn quasi_static_agrees_with_coupled_after_t_nu_and_is_exact_at_steady_state() {
    let base = ["grid.cells=100"];
    let c_full = case("fig3-rd2", &base);
    let c_qs = case("fig3-rd2", &["grid.cells=100", "model=quasi-static", "solver.integrator=ida"]);
    let (pf, of) = run(&c_full);
    let (pq, oq) = run(&c_qs);
    let sc = Scales::new(&c_full.params(), c_full.scene().unwrap().phibar());
    let bound = sc.t_nu / sc.t_f;
    let d = &pf.disc;
    for (a, b) in of.snapshots.iter().zip(&oq.snapshots) {
        let diff = (0..d.n)
            .map(|i| (d.u(&a.y, i) - pq.disc.u(&b.y, i)).abs().max((d.phi(&a.y, i) - pq.disc.phi(&b.y, i)).abs()))
            .fold(0.0, f64::max);
        eprintln!("t_hat {}: |coupled - quasi-static| = {diff:.2e} (t_nu/t_f = {bound:.2e})", a.t_hat);
        if a.t_hat >= 1e3 {
            assert!(diff < bound, "t_hat {}: {diff:e} >= t_nu/t_f = {bound:e}", a.t_hat);
        }
    }
    // The steady state: the same discrete state as the coupled model, which
    // tests/steady_state_coupled.rs checks against docs/model.md §4 (here: the
    // N = 100 errors measured there, 3.1e-5 in phi and 4.3e-6 in u, with a
    // margin of 1.5).
    let exact = steady_state(&c_qs.scene().unwrap());
    let y = &oq.last().y;
    let dq = &pq.disc;
    let ep = (0..dq.n).map(|i| (dq.phi(y, i) - exact.phi[i]).abs()).fold(0.0, f64::max);
    let eu = (0..dq.n).map(|i| (dq.u(y, i) - exact.u[i] / pq.scene.params.u_w).abs()).fold(0.0, f64::max);
    eprintln!("quasi-static steady state: phi error {ep:.2e}, u error {eu:.2e}");
    assert!(ep < 1.5 * 3.1e-5 && eu < 1.5 * 4.3e-6, "phi {ep:e}, u {eu:e}");
    // IDACalcIC started from the rhomboid and made it consistent: the
    // momentum balance of the initial state holds to a tiny fraction of its
    // size at rest (where the plate's stress is unbalanced).
    let mut f = vec![0.0; dq.len()];
    dq.rhs(&oq.snapshots[0].y, &mut f);
    let consistent = (0..dq.n).map(|i| f[2 * i].abs()).fold(0.0, f64::max);
    dq.rhs(&pq.disc.initial_state(&pq.phi0), &mut f);
    let at_rest = (0..dq.n).map(|i| f[2 * i].abs()).fold(0.0, f64::max);
    eprintln!("momentum residual: consistent {consistent:.2e}, at rest {at_rest:.2e}");
    assert!(consistent < 1e-6 * at_rest, "{consistent:e} vs {at_rest:e}");
}

#[test]
fn quasi_static_needs_ida() {
    let sets = [granstokes::io::parse_set("model=quasi-static").unwrap()];
    let e = granstokes::io::Case::from_table(Default::default(), &sets, std::path::Path::new(".")).unwrap_err();
    assert_eq!(e.key, "solver.integrator");
    assert!(e.reason.contains("ida"), "{}", e.reason);
}
