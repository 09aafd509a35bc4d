//! The full coupled model, from the graded start to steady state, against
//! docs/model.md §4.1–4.2: the max errors in phi and u_hat fall at second order as
//! N goes 50 -> 100 -> 200 -> 400, for E = 0 and E = 2.0957, constant and
//! lithostatic pressure, both wall conditions and chi_mu in {-0.03, 0, 0.01}.
//! The E = 0 run is also compared with the paper's logistic (3.3).

mod common;
use common::{case, orders, run, steady_errors};
use granstokes::physics::paper_logistic;

const GRIDS: [usize; 4] = [50, 100, 200, 400];

fn sets(extra: &[&str], n: usize) -> Vec<String> {
    let mut s: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    // Steady by t_hat = 1e6: the slowest time scale, t_D, is about 8e3 (fig. 3).
    s.extend([format!("grid.cells={n}"), "output.times=[3e5,1e6]".into()]);
    s
}

fn check_convergence(extra: &[&str]) {
    let (mut ep, mut eu) = (vec![], vec![]);
    for n in GRIDS {
        let s = sets(extra, n);
        let s: Vec<&str> = s.iter().map(|x| x.as_str()).collect();
        let (p, u) = steady_errors(&case("fig3-rd2", &s));
        ep.push(p);
        eu.push(u);
    }
    let (op, ou) = (orders(&ep), orders(&eu));
    eprintln!("{extra:?}: phi errors {ep:?} orders {op:?}; u errors {eu:?} orders {ou:?}");
    // Second order: the error falls by about 4 per halving of dz. 1.7 allows
    // for the coarsest grid being outside the asymptotic range.
    for o in op.iter().chain(&ou) {
        assert!(*o > 1.7, "{extra:?}: orders phi {op:?}, u {ou:?} (errors {ep:?}, {eu:?})");
    }
}

#[test]
fn velocity_wall_e_zero() {
    check_convergence(&["segregation.e=0"]);
}

#[test]
fn velocity_wall_e_default() {
    check_convergence(&[]);
}

#[test]
fn stress_wall() {
    check_convergence(&["wall.condition=stress"]);
}

#[test]
fn friction_asymmetry_negative() {
    check_convergence(&["mixture.chi_mu=-0.03"]);
}

#[test]
fn friction_asymmetry_positive() {
    check_convergence(&["mixture.chi_mu=0.01", "wall.condition=stress"]);
}

#[test]
fn lithostatic_velocity_wall() {
    check_convergence(&["pressure.profile=lithostatic"]);
}

#[test]
fn lithostatic_stress_wall_e_zero() {
    check_convergence(&["pressure.profile=lithostatic", "wall.condition=stress", "segregation.e=0"]);
}

#[test]
fn e_zero_matches_the_papers_logistic() {
    let s = sets(&["segregation.e=0"], 200);
    let s: Vec<&str> = s.iter().map(|x| x.as_str()).collect();
    let c = case("fig3-rd2", &s);
    let (p, o) = run(&c);
    let y = &o.last().y;
    let err = (0..p.disc.n)
        .map(|i| (p.disc.phi(y, i) - paper_logistic(&p.scene.params, p.disc.z(i), -0.5)).abs())
        .fold(0.0, f64::max);
    // At N = 200 the discretisation error of phi is about 1e-6 (measured in
    // the convergence test above); 1e-5 fails for any other profile.
    assert!(err < 1e-5, "max |phi - (3.3)| = {err:e}");
}
