//! Criterion benchmarks (docs/performance.md): the model's right-hand side
//! and analytic Jacobian (src/fv.rs; as an entry stream and as CVODE's band
//! path writes it), and whole solves of `fig3-rd2` with
//! CVODE BDF + band + analytic Jacobian at rtol 1e-6 (atol 1e-8) for
//! N = 100 … 1600.
//!
//!     cargo bench --bench solver            # or: make bench
//!     cargo bench --bench solver -- rhs     # one group

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};

use granstokes::io::Case;
use granstokes::integration::{simulate_quiet, Problem};

fn problem(cells: usize, rtol: f64) -> Problem {
    let sets = [
        ("grid.cells".to_string(), toml::Value::Integer(cells as i64)),
        ("solver.rtol".to_string(), toml::Value::Float(rtol)),
        ("solver.atol".to_string(), toml::Value::Float(1e-2 * rtol)),
    ];
    Problem::new(&Case::load("fig3-rd2", &sets).expect("the built-in case").scene().expect("a valid case"))
}

/// A representative state: the solution at t_hat = 100 (sheared, partly segregated).
fn state(p: &Problem) -> Vec<f64> {
    let mut c = p.scene.clone();
    c.times = vec![100.0];
    let q = Problem::new(&c);
    simulate_quiet(&q).expect("runs").last().y.clone()
}

fn model(c: &mut Criterion) {
    let mut g = c.benchmark_group("model");
    for cells in [200usize, 1600] {
        let p = problem(cells, 1e-6);
        let y = state(&p);
        let mut out = vec![0.0; y.len()];
        g.bench_with_input(BenchmarkId::new("rhs", cells), &cells, |b, _| b.iter(|| p.disc.rhs(black_box(&y), &mut out)));
        // The Jacobian into a plain band array (the model's share of a Jacobian evaluation).
        let (u, l) = p.disc.bandwidths();
        let w = u + l + 1;
        let mut band = vec![0.0; w * y.len()];
        g.bench_with_input(BenchmarkId::new("jacobian", cells), &cells, |b, _| {
            b.iter(|| {
                band.fill(0.0);
                p.disc.jacobian_entries(black_box(&y), &mut |r, col, v| band[col * w + (r + u - col)] += v);
            })
        });
        // The Jacobian as CVODE's band path gets it: into a band matrix
        // without fill-in rows (the saved Jacobian of sundials-wrap's
        // cv_linsys), each cell's columns written once, not zeroed first.
        let mut saved = vec![0.0; w * y.len()];
        g.bench_with_input(BenchmarkId::new("jacobian-band", cells), &cells, |b, _| {
            b.iter(|| {
                let mut m = sundials_wrap::JacMatrix::Band { data: &mut saved, n: y.len(), ldim: w, smu: u, upper: u, lower: l };
                granstokes::integration::fill_jacobian(&p.disc, black_box(&y), &mut m);
            })
        });
    }
    g.finish();
}

fn solves(c: &mut Criterion) {
    let mut g = c.benchmark_group("solve-fig3-rd2-bdf-band-rtol1e-6");
    g.sample_size(10);
    for cells in [100usize, 200, 400, 800, 1600] {
        let p = problem(cells, 1e-6);
        g.bench_with_input(BenchmarkId::from_parameter(cells), &cells, |b, _| {
            b.iter(|| {
                let o = simulate_quiet(&p).expect("runs");
                assert!(o.ok());
                o.stats.steps
            })
        });
    }
    g.finish();
}

criterion_group!(benches, model, solves);
criterion_main!(benches);
