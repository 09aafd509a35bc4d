//! `scales` reproduces the paper's numbers (docs/model.md §5) and A_reg (§2).

mod common;
use common::case;
use granstokes::physics::Scales;

fn scales(name: &str, sets: &[&str]) -> Scales {
    let c = case(name, sets);
    Scales::new(&c.params(), c.scene().unwrap().phibar())
}

/// The paper gives these as "≈" values to one or two significant figures;
/// 20% is the widest rounding among them (t_f = 3.55 s printed as ≈3 s).
fn approx(name: &str, got: f64, paper: f64) {
    assert!((got / paper - 1.0).abs() < 0.2, "{name}: {got:.4} vs the paper's ≈{paper}");
}

#[test]
fn a_reg_is_15487_2() {
    let s = scales("fig3-rd2", &[]);
    assert!((s.a_reg - 15487.2).abs() < 0.05, "A_reg = {}", s.a_reg);
}

#[test]
fn figure3_time_scales() {
    for (rd, tf, td) in [("1.25", 100.0, 80.0), ("2", 20.0, 120.0), ("3.33", 7.0, 170.0)] {
        let s = scales(&format!("fig3-rd{rd}"), &[]);
        // t_gamma is printed to three digits: 0.0157 s.
        assert!((s.t_gamma - 0.0157).abs() < 5e-5, "t_gamma {}", s.t_gamma);
        approx("t_nu", s.t_nu, 0.15);
        approx(&format!("t_f R_d {rd}"), s.t_f, tf);
        approx(&format!("t_D R_d {rd}"), s.t_d, td);
    }
}

#[test]
fn figure4_time_scales() {
    for (phi, tf, td) in [("0.25", 3.0, 100.0), ("0.5", 7.0, 170.0), ("0.75", 20.0, 310.0)] {
        let s = scales(&format!("fig4-phi{phi}"), &[]);
        approx(&format!("t_f phi0 {phi}"), s.t_f, tf);
        approx(&format!("t_D phi0 {phi}"), s.t_d, td);
    }
}

#[test]
fn figure5_momentum_time_decreases_with_chi_mu() {
    let lo = scales("fig5-chimu-0.03", &[]);
    let hi = scales("fig5-chimu0.01", &[]);
    approx("t_nu chi -0.03", lo.t_nu, 0.9);
    approx("t_nu chi 0.01", hi.t_nu, 0.7);
    assert!(lo.t_nu > hi.t_nu);
}

#[test]
fn figure8_shear_time() {
    // p_w 10000, u_w 1, mu_w 0.8 and p_w 1000, u_w 0.1: both 0.9101 s.
    for s in [scales("fig8-pw10000", &[]), scales("fig8-uw0.1", &[])] {
        assert!((s.t_gamma - 0.9101).abs() < 5e-5, "t_gamma {}", s.t_gamma);
    }
}

#[test]
fn scales_json_has_the_documented_keys() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_granstokes"))
        .args(["scales", "fig3-rd2", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in ["h", "a_reg", "t_gamma", "t_nu", "t_f", "t_D", "Sc", "Pe_sr"] {
        assert!(v.get(k).and_then(|x| x.as_f64()).is_some(), "missing {k} in {v}");
    }
}
