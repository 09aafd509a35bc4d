//! `rheology.i_min`, the numerical limit that bounds the viscosity of a bed
//! at rest (docs/model.md §2), does not change the results: with I_min ten times
//! smaller or larger than the default 1e-8, the profiles at t_hat >= 10
//! (after the start from rest) differ by less than 10 rtol — the
//! integrator's own error allowance (BDF's global error on the wrapper's
//! test problems is up to about 4 rtol). During the start itself (t_hat = 1)
//! the unyielded bed creeps at a rate set by I_min, so there the difference
//! scales with I_min (measured: 3e-8 for 1e-9 and 5e-7 for 1e-7); it is
//! reported, and bounded by 1e-6.

mod common;
use common::{case, run};

fn profiles(i_min: &str) -> Vec<(f64, Vec<(f64, f64)>)> {
    // The same tolerances for all (the default atol_u follows I_min).
    let c = case("fig3-rd2", &["grid.cells=50", "solver.atol_u=1e-11", &format!("rheology.i_min={i_min}")]);
    let (p, o) = run(&c);
    o.snapshots.iter().map(|s| (s.t_hat, (0..p.disc.n).map(|i| (p.disc.u(&s.y, i), p.disc.phi(&s.y, i))).collect())).collect()
}

#[test]
fn results_do_not_depend_on_i_min() {
    let base = profiles("1e-8");
    let rtol = 1e-8;
    for other in ["1e-9", "1e-7"] {
        let o = profiles(other);
        assert_eq!(o.len(), base.len());
        for ((t, a), (_, b)) in base.iter().zip(&o) {
            let diff = a.iter().zip(b).map(|((ua, pa), (ub, pb))| (ua - ub).abs().max((pa - pb).abs())).fold(0.0, f64::max);
            eprintln!("I_min {other} vs 1e-8 at t_hat {t}: max profile difference {diff:e}");
            let bound = if *t >= 10.0 || *t == 0.0 { 10.0 * rtol } else { 1e-6 };
            assert!(diff < bound, "I_min {other}, t_hat {t}: profiles differ by {diff:e} (bound {bound:e})");
        }
    }
}
