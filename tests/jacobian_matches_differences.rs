//! The analytic Jacobian of the finite-volume system equals a central
//! difference quotient of the right-hand side at random states, including
//! states near rest (tiny shear rates, in the chord region I < I_min of
//! docs/model.md §2 and just above it), for every model and wall condition.

use granstokes::io::{parse_set, Case, ModelKind};
use granstokes::integration::Problem;
use sundials_wrap::JacMatrix;

/// A small deterministic generator (no dependency needed).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
}

fn case(sets: &[&str]) -> Case {
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    let mut table = toml::Table::new();
    table.insert("name".into(), "jac".into());
    Case::from_table(table, &sets, std::path::Path::new(".")).unwrap()
}

/// Max over entries of |analytic - FD| / (|row scale| + tiny), where the row
/// scale is the largest analytic entry in that row.
fn compare(c: &Case, scale_u: f64, rng: &mut Lcg) -> f64 {
    let p = Problem::new(&c.scene().unwrap());
    let d = &p.disc;
    let n = d.len();
    let mut y = p.y0.clone();
    for i in 0..d.n {
        // Velocities decreasing with depth, with gradients of random size:
        // scale_u sets how close to rest the state is.
        let base = (1.0 - (i as f64 + 0.5) / d.n as f64) * scale_u;
        if let Some(k) = (d.len() == 2 * d.n).then_some(2 * i).or((c.model == ModelKind::Momentum).then_some(i)) {
            y[k] = base * (1.0 + 0.3 * (rng.next() - 0.5));
        }
        if d.len() == 2 * d.n {
            y[2 * i + 1] = 0.05 + 0.9 * rng.next();
        } else if c.model == ModelKind::Segregation {
            y[i] = 0.05 + 0.9 * rng.next();
        }
    }
    let mut data = vec![0.0; n * n];
    {
        let mut jm = JacMatrix::Dense { data: &mut data, n };
        granstokes::integration::fill_jacobian(d, &y, &mut jm);
    }
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    let mut worst: f64 = 0.0;
    let mut fd = vec![0.0; n * n];
    for j in 0..n {
        let h = 1e-7 * y[j].abs().max(1e-6 * scale_u.max(1e-3));
        let mut yp = y.clone();
        yp[j] += h;
        let mut ym = y.clone();
        ym[j] -= h;
        d.rhs(&yp, &mut fp);
        d.rhs(&ym, &mut fm);
        for i in 0..n {
            fd[j * n + i] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    for i in 0..n {
        let row_scale = (0..n).map(|j| data[j * n + i].abs()).fold(0.0, f64::max).max(1e-300);
        for j in 0..n {
            worst = worst.max((data[j * n + i] - fd[j * n + i]).abs() / row_scale);
        }
    }
    worst
}

#[test]
fn analytic_jacobian_matches_central_differences() {
    let mut rng = Lcg(42);
    let variants: &[&[&str]] = &[
        &["grid.cells=8", "model=coupled"],
        &["grid.cells=8", "model=coupled", "wall.condition=stress", "pressure.profile=lithostatic", "mixture.chi_mu=0.02"],
        &["grid.cells=8", "model=coupled", "mixture.size_ratio=10", "mixture.chi_mu=-0.03"],
        &["grid.cells=8", "model=coupled", "rheology.law=jop"],
        &["grid.cells=8", "model=coupled", "rheology.joint=chord", "pressure.profile=lithostatic"],
        &["grid.cells=8", "model=momentum", "initial.kind=mixed", "initial.phi=0.0", "pressure.profile=lithostatic"],
        &["grid.cells=8", "model=segregation", "segregation.e=0"],
    ];
    // Velocity scales from ordinary flow (1) down to near rest, where the
    // face inertial numbers straddle I_min = 1e-8 (scale ~1e-7) or lie below it.
    for v in variants {
        // Jop's law and the chord joint have a kink at I_min (slope ratio
        // mu1/I_min : 3, or about 56): a difference quotient straddling it
        // is meaningless, so their near-rest checks stay clear of it (all
        // faces below I_min).
        let kinked = v.contains(&"rheology.law=jop") || v.contains(&"rheology.joint=chord");
        let scales: &[f64] = if kinked { &[1.0, 1e-2, 1e-9] } else { &[1.0, 1e-2, 1e-5, 3e-7, 1e-9] };
        for &scale in scales {
            let c = case(v);
            let err = compare(&c, scale, &mut rng);
            // Central differences with h ~ 1e-7 relative are accurate to
            // about 1e-7 of the row scale away from kinks; 1e-4 leaves room
            // for a kink (the chord joint, I1) falling inside one stencil.
            assert!(err < 1e-4, "{v:?} at velocity scale {scale}: relative Jacobian error {err:e}");
        }
    }
}

/// The band path of `jacobian` (each cell's two columns written at once)
/// writes exactly the entries of the generic path (4x4 blocks added face by
/// face), for both wall conditions, and wherever the face chunks end (N - 1
/// interior faces: 8, 64, 65, 129); into a matrix holding NaNs where it
/// declares that it assigns every band entry (`jacobian_fills_band`: CVODE's
/// band path then does not zero the matrix first).
#[test]
fn band_jacobian_equals_dense_jacobian() {
    let mut rng = Lcg(7);
    let mut variants: Vec<Vec<String>> = Vec::new();
    for cells in [9, 65, 66, 130] {
        variants.push(vec![format!("grid.cells={cells}"), "model=coupled".into()]);
        variants.push(vec![format!("grid.cells={cells}"), "model=coupled".into(), "wall.condition=stress".into(), "pressure.profile=lithostatic".into()]);
    }
    for v in variants.iter().map(|v| v.iter().map(String::as_str).collect::<Vec<_>>()) {
        let v = &v[..];
        let c = case(v);
        let p = Problem::new(&c.scene().unwrap());
        let d = &p.disc;
        let n = d.len();
        let mut y = p.y0.clone();
        for i in 0..d.n {
            y[2 * i] = (1.0 - i as f64 / d.n as f64) * (0.5 + rng.next());
            y[2 * i + 1] = rng.next();
        }
        let mut dense = vec![0.0; n * n];
        granstokes::integration::fill_jacobian(d, &y, &mut JacMatrix::Dense { data: &mut dense, n });
        let (upper, lower) = d.bandwidths();
        let (smu, ldim) = (upper + lower, upper + 2 * lower + 1);
        // Where it assigns every band entry, it must not read what the matrix held.
        let mut band = vec![if d.jacobian_fills_band() { f64::NAN } else { 0.0 }; n * ldim];
        granstokes::integration::fill_jacobian(d, &y, &mut JacMatrix::Band { data: &mut band, n, ldim, smu, upper, lower });
        for j in 0..n {
            for i in 0..n {
                let b = if i + upper >= j && i <= j + lower { band[j * ldim + smu + i - j] } else { 0.0 };
                assert_eq!(b, dense[j * n + i], "{v:?}: entry ({i}, {j})");
            }
        }
    }
}
