//! The transient state of docs/model.md §4.2 (the paper's figure 6a "rhomboid"):
//! from the graded start, once the momentum transient is over (t_nu is about
//! 10 in t_hat) and before segregation has moved the grains (t_f is about
//! 1.5e3), the velocity is the steady velocity for the *initial* phi.

mod common;
use common::{case, run};
use granstokes::integration::{rhomboid, steady_state};
use granstokes::physics::Scales;

#[test]
fn velocity_after_the_momentum_transient_is_the_rhomboid() {
    let c = case("fig3-rd2", &["grid.cells=200", "output.times=[10.0,30.0]"]);
    let (p, o) = run(&c);
    let d = &p.disc;
    let uw = p.scene.params.u_w;
    let h = p.scene.params.depth;
    let z: Vec<f64> = (0..d.n).map(|i| d.z(i)).collect();
    let (graded, _) = rhomboid(&c.scene().unwrap(), &z);
    let steady = steady_state(&c.scene().unwrap());
    // The rhomboid's shear rate jumps at the interface (dbar halves there).
    let k = d.n / 2;
    let jump = ((graded[k - 2] - graded[k - 1]) - (graded[k] - graded[k + 1])).abs() / (h / d.n as f64);
    let t_d_hat = Scales::new(&c.params(), 0.5).t_d * uw / h;
    for snap in &o.snapshots[1..] {
        let y = &snap.y;
        let e_rh = (0..d.n).map(|i| (d.u(y, i) - graded[i] / uw).abs()).fold(0.0, f64::max);
        let e_st = (0..d.n).map(|i| (d.u(y, i) - steady.u[i] / uw).abs()).fold(0.0, f64::max);
        // Diffusion mixes the interface over delta = 2 sqrt(D t) = 2 H sqrt(t/t_D);
        // inside it the shear rate differs from the rhomboid's by at most the
        // jump, so u differs by at most jump * delta.
        let delta = 2.0 * h * (snap.t_hat / t_d_hat).sqrt();
        let bound = jump * delta / uw;
        eprintln!("t_hat {}: |u - rhomboid| {e_rh:.3e} (bound {bound:.3e}), |u - steady| {e_st:.3e}", snap.t_hat);
        assert!(e_rh < bound, "t_hat {}: velocity is not the rhomboid: {e_rh:e} > {bound:e}", snap.t_hat);
        assert!(e_st > 2.0 * bound, "t_hat {}: rhomboid and steady state are not told apart", snap.t_hat);
    }
}
