//! `fit` against data the program made: from noise-free profiles of
//! fig3-rd2 (30 cells, rtol 1e-10) at chi_mu = 0.02 and A = 0.09, a fit of
//! both from the case's values (0 and 0.108) recovers them to 1e-6
//! relative; with Gaussian noise of 0.01 on phi (a fixed seed), each fitted
//! value lies within two of its own standard errors of the truth; and bad
//! data (no rows, z_hat outside [0, 1], NaN, an unknown column, phi outside
//! [0, 1]) is refused with exit 2 naming the row and column.

mod common;
use std::sync::Arc;

use common::{case, granstokes, tmpdir};
use granstokes::commands::fit::{fit, Data};
use granstokes::integration::{simulate_quiet, Problem, Unwatched};

const TRUTH: [f64; 2] = [0.02, 0.09];
const KEYS: [&str; 2] = ["mixture.chi_mu", "segregation.diffusion"];

fn base() -> granstokes::io::Case {
    case("fig3-rd2", &["grid.cells=30", "solver.rtol=1e-10", "solver.atol=1e-12", "output.times=[10,100,1000]"])
}

/// phi at every cell centre at the case's output times, with `noise(k)` added.
fn synthetic(noise: impl Fn(usize) -> f64) -> Data {
    let c = base().with_numbers(&[(KEYS[0], TRUTH[0]), (KEYS[1], TRUTH[1])]).unwrap();
    let p = Problem::new(&c.scene().unwrap());
    let o = simulate_quiet(&p).unwrap();
    let d = &p.disc;
    let (mut t, mut z, mut phi) = (vec![], vec![], vec![]);
    for s in o.snapshots.iter().skip(1) {
        for i in 0..d.n {
            t.push(s.t_hat);
            z.push((i as f64 + 0.5) / d.n as f64);
            phi.push((d.phi(&s.y, i) + noise(phi.len())).clamp(0.0, 1.0));
        }
    }
    Data::from_columns("data", vec![("t_hat".into(), t), ("z_hat".into(), z), ("phi_s".into(), phi)]).unwrap()
}

fn keys() -> Vec<String> {
    KEYS.iter().map(|k| k.to_string()).collect()
}

#[test]
fn a_fit_recovers_the_parameters_of_noise_free_data() {
    let r = fit(&base(), &keys(), &synthetic(|_| 0.0), 30, Arc::new(Unwatched)).unwrap();
    eprintln!("noise-free: {:?} ± {:?}, {} iterations, {} runs: {}", r.values, r.standard_errors, r.iterations, r.runs, r.reason);
    assert_eq!(r.status, "converged", "{}", r.reason);
    for i in 0..2 {
        assert!((r.values[i] - TRUTH[i]).abs() <= 1e-6 * TRUTH[i], "{}: {} against {}", KEYS[i], r.values[i], TRUTH[i]);
    }
}

#[test]
fn with_noise_the_truth_is_within_two_standard_errors() {
    // Box–Muller on a linear congruential generator: a fixed sample.
    let mut state = 12345u64;
    let mut uniform = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let noise: Vec<f64> = (0..200).map(|_| 0.01 * (-2.0 * uniform().ln()).sqrt() * (2.0 * std::f64::consts::PI * uniform()).cos()).collect();
    let r = fit(&base(), &keys(), &synthetic(|k| noise[k % noise.len()]), 30, Arc::new(Unwatched)).unwrap();
    eprintln!("noisy: {:?} ± {:?}, rms {:.3e}, {} runs: {}", r.values, r.standard_errors, r.rms, r.runs, r.reason);
    assert_eq!(r.status, "converged", "{}", r.reason);
    for i in 0..2 {
        assert!(r.standard_errors[i] > 0.0 && (r.values[i] - TRUTH[i]).abs() <= 2.0 * r.standard_errors[i], "{}: {} ± {} against {}", KEYS[i], r.values[i], r.standard_errors[i], TRUTH[i]);
    }
    assert!((r.rms - 0.01).abs() < 0.002, "rms {} against the noise's 0.01", r.rms);
}

#[test]
fn bad_data_is_refused_naming_the_row_and_column() {
    let dir = tmpdir("fit-data");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = [
        ("t_hat,z_hat,phi_s\n", "has no rows"),
        ("t_hat,z_hat,phi_s\n10,0.5,0.3\n10,1.5,0.3\n", "row 2, column z_hat"),
        ("t_hat,z_hat,phi_s\n10,0.5,NaN\n", "row 1, column phi_s"),
        ("t_hat,z_hat,phi_s,colour\n10,0.5,0.3,1\n", "column `colour`"),
        ("t_hat,z_hat,phi_s\n10,0.5,0.3\n10,0.6,1.2\n", "row 2, column phi_s"),
        ("t_hat,z_hat\n10,0.5\n", "neither `phi_s` nor `u_hat`"),
    ];
    for (k, (body, says)) in bad.iter().enumerate() {
        let f = dir.join(format!("d{k}.csv"));
        std::fs::write(&f, body).unwrap();
        let (code, err) = granstokes(&["fit", "fig3-rd2", "--data", f.to_str().unwrap(), "--params", "mixture.chi_mu", "--out", dir.join("out").to_str().unwrap()]);
        assert_eq!(code, Some(2), "{body:?}: {err}");
        assert!(err.contains(says) && err.contains("--data") && err.lines().count() == 1, "{body:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
