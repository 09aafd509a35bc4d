//! `rheology.i_min`, the numerical limit below which mu(I) is replaced by its
//! chord (MODEL.md §2), does not change the results: profiles with I_min
//! ten times smaller or larger than the default differ by less than the
//! integrator's own error allowance (10 rtol; BDF's global error on the
//! wrapper's test problems is up to about 4 rtol).

mod common;
use common::{case, run};

fn profiles(i_min: &str) -> Vec<Vec<(f64, f64)>> {
    let c = case("fig3-rd2", &["grid.cells=50", &format!("rheology.i_min={i_min}")]);
    let (p, o) = run(&c);
    o.snapshots.iter().map(|s| (0..p.disc.n).map(|i| (p.disc.u(&s.y, i), p.disc.phi(&s.y, i))).collect()).collect()
}

#[test]
fn results_do_not_depend_on_i_min() {
    let base = profiles("1e-8");
    let rtol = 1e-8;
    for other in ["1e-9", "1e-7"] {
        let o = profiles(other);
        assert_eq!(o.len(), base.len());
        let mut worst: f64 = 0.0;
        for (a, b) in base.iter().zip(&o) {
            for ((ua, pa), (ub, pb)) in a.iter().zip(b) {
                worst = worst.max((ua - ub).abs()).max((pa - pb).abs());
            }
        }
        eprintln!("I_min {other} vs 1e-8: max profile difference {worst:e}");
        assert!(worst < 10.0 * rtol, "I_min {other}: profiles differ by {worst:e}");
    }
}
