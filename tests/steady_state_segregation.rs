//! Steady states against docs/model.md §4: the zero-flux concentration (4.1)
//! and the steady velocity (4.2). The discrete steady state must converge
//! to them at second order as the grid is refined.

mod common;
use common::{case, orders, steady_errors};
use granstokes::physics::{g_inverse, g_of_phi, paper_logistic, SteadyConcentration};

#[test]
fn exact_profile_is_the_papers_logistic_for_e_zero() {
    let c = case("fig3-rd2", &["segregation.e=0"]);
    let p = c.params();
    let sc = SteadyConcentration::new(&p, 0.5);
    for k in 0..=20 {
        let z = p.depth * k as f64 / 20.0;
        let a = sc.phi(z);
        let b = paper_logistic(&p, z, -0.5);
        assert!((a - b).abs() < 1e-10, "z_hat {}: {a} vs (3.3) {b}", z / p.depth);
    }
}

#[test]
fn exact_profile_has_zero_flux_and_the_right_mean() {
    for sets in [&["pressure.profile=constant"][..], &["pressure.profile=lithostatic"][..]] {
        let c = case("fig3-rd3.33", sets);
        let p = c.params();
        let sc = SteadyConcentration::new(&p, 0.5);
        let eps = p.eps();
        let mean = granstokes::physics::integrate(&|z| sc.phi(z), 0.0, p.depth, 2000) / p.depth;
        assert!((mean - 0.5).abs() < 1e-12, "{sets:?}: mean {mean}");
        // dphi/dz = k(z) phi (1 - phi) (1 + eps (1 - phi)), checked by central differences.
        for k in 1..10 {
            let z = p.depth * k as f64 / 10.0;
            let h = p.depth * 1e-5;
            let d = (sc.phi(z + h) - sc.phi(z - h)) / (2.0 * h);
            let phi = sc.phi(z);
            let rhs = p.k(z) * phi * (1.0 - phi) * (1.0 + eps * (1.0 - phi));
            assert!((d - rhs).abs() < 1e-6 * rhs.abs().max(1.0), "{sets:?} z {z}: {d} vs {rhs}");
        }
    }
    // G and its inverse agree near both ends.
    for &phi in &[1e-12, 1e-6, 0.3, 0.9, 1.0 - 1e-9] {
        let back = g_inverse(g_of_phi(phi, 2.0957), 2.0957);
        assert!((back - phi).abs() < 1e-9 * phi.max(1e-3), "{phi} -> {back}");
    }
}

/// The segregation scheme alone (`model = "segregation"`, uniform shear):
/// its steady state converges at second order for E = 0 and E = 2.0957,
/// constant and lithostatic pressure.
#[test]
fn segregation_scheme_converges_at_second_order() {
    for sets in [
        &["segregation.e=0", "pressure.profile=constant"][..],
        &["pressure.profile=constant"][..],
        &["pressure.profile=lithostatic"][..],
        &["segregation.e=0", "pressure.profile=lithostatic", "mixture.size_ratio=3.33"][..],
    ] {
        let errs: Vec<f64> = [50, 100, 200, 400]
            .iter()
            .map(|n| {
                let mut s: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
                s.extend([format!("grid.cells={n}"), "model=segregation".into(), "solver.rtol=1e-10".into(), "solver.atol=1e-12".into(), "output.times=[1e5,1e6]".into()]);
                let s: Vec<&str> = s.iter().map(|x| x.as_str()).collect();
                steady_errors(&case("fig3-rd2", &s)).0
            })
            .collect();
        let ord = orders(&errs);
        eprintln!("{sets:?}: errors {errs:?}, orders {ord:?}");
        for o in &ord {
            // Second order: each halving of dz divides the error by about 4.
            assert!(*o > 1.8 && *o < 2.3, "{sets:?}: errors {errs:?}, orders {ord:?}");
        }
    }
}
