//! Conservation and bounds: the mean of phi is held to round-off by the
//! finite-volume sum (docs/model.md §4.4), and phi stays in [0, 1] within the
//! solver tolerance, also at a size ratio of 10 where the segregation front
//! is a few cells wide (the Peclet-blended upwind flux of src/fv.rs).

mod common;
use common::{case, run};
use granstokes::io::Summary;

fn check(c: &granstokes::io::Case) -> (f64, f64, f64) {
    let (p, o) = run(c);
    let mean0 = Summary::of(&p.disc, &o.snapshots[0]).phi_mean;
    let (mut drift, mut lo, mut hi) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
    for s in &o.snapshots {
        let sum = Summary::of(&p.disc, s);
        drift = drift.max((sum.phi_mean - mean0).abs());
        lo = lo.min(sum.phi_min);
        hi = hi.max(sum.phi_max);
    }
    (drift, lo, hi)
}

#[test]
fn mean_concentration_is_conserved_to_round_off() {
    for name in ["fig3-rd2", "fig4-phi0.25", "fig5-chimu-0.03"] {
        let (drift, _, _) = check(&case(name, &["grid.cells=100"]));
        assert!(drift < 1e-10, "{name}: mean phi drifted by {drift:e}");
    }
}

#[test]
fn phi_stays_in_the_unit_interval_at_size_ratio_10() {
    for model in ["coupled", "segregation"] {
        let c = case("fig3-rd2", &["grid.cells=100", "mixture.size_ratio=10", &format!("model={model}")]);
        let (drift, lo, hi) = check(&c);
        // The semi-discrete system keeps [0, 1] invariant; what remains is
        // the integrator's error, bounded by the tolerance (rtol 1e-8).
        assert!(lo > -1e-6 && hi < 1.0 + 1e-6, "{model}: phi in [{lo:e}, {hi}]");
        assert!(drift < 1e-10, "{model}: drift {drift:e}");
    }
}
