//! The per-step pieces of a sensitivity run, timed one by one on a
//! sheared state of fig3-rd2 (docs/performance.md, "Sensitivities and
//! fitting"):
//!
//!     cargo run --release --example sensitivity_kernels -- [CASE] [CALLS]
//!
//! A right-hand side, the analytic Jacobian into the band array, the
//! closed-form `df/dp` for `mixture.chi_mu` alone and with
//! `segregation.diffusion` and `wall.pressure`, the same with `J` kept by
//! faces in the same pass (what a sensitivity run forms once per step),
//! and `J v` from the faces: each the median over three passes of the
//! mean time per call.

use std::sync::Arc;
use std::time::Instant;

use granstokes::integration::{ModelSystem, Problem, Unwatched};
use granstokes::io::Case;
use granstokes::physics::{ClosedForm, Linearisation};

fn per_call(calls: usize, mut f: impl FnMut()) -> f64 {
    let mut passes: Vec<f64> = (0..3)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..calls {
                f();
            }
            t.elapsed().as_secs_f64() / calls as f64 * 1e6
        })
        .collect();
    passes.sort_by(f64::total_cmp);
    passes[1]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("fig3-rd2", String::as_str);
    let calls: usize = args.get(1).map_or(Ok(20_000), |s| s.parse())?;
    let case = Case::load(name, &[])?;
    let problem = Problem::new(&case.scene()?);
    let d = &problem.disc;
    // Sheared and graded, on both branches of mu(I).
    let mut y = problem.y0.clone();
    for (k, v) in y.iter_mut().enumerate() {
        let z = (d.cell_of(k) as f64 + 0.5) / d.n as f64;
        *v = if d.is_velocity(k) { (1.0 - z).powi(3) } else { 0.2 + 0.6 * z };
    }
    let system = ModelSystem::new(d, Arc::new(Unwatched));
    let mut band = sundials_wrap::BandJacobian::new(&*system);
    let mut f = vec![0.0; d.len()];
    let one = [(0, ClosedForm::ChiMu)];
    let three = [(0, ClosedForm::ChiMu), (1, ClosedForm::Diffusion), (2, ClosedForm::WallPressure)];
    let (mut out1, mut out3) = (vec![vec![0.0; d.len()]; 1], vec![vec![0.0; d.len()]; 3]);
    println!("{name}: {} cells, {calls} calls per pass, median of 3 passes", d.n);
    println!("{:<48} {:>8.2} us", "right-hand side", per_call(calls, || d.rhs(&y, &mut f)));
    println!("{:<48} {:>8.2} us", "Jacobian into the band array", per_call(calls, || band.fill(&*system, 0.0, &y).expect("Jacobian")));
    println!("{:<48} {:>8.2} us", "df/dp, mixture.chi_mu", per_call(calls, || d.df_dp_closed(&y, &one, &mut out1)));
    println!("{:<48} {:>8.2} us", "df/dp, chi_mu, diffusion, wall.pressure", per_call(calls, || d.df_dp_closed(&y, &three, &mut out3)));
    let mut lin = Linearisation::for_cells(d.n);
    println!("{:<48} {:>8.2} us", "J by faces and df/dp, mixture.chi_mu", per_call(calls, || d.linearise(&y, &one, &mut out1, &mut lin)));
    println!("{:<48} {:>8.2} us", "J by faces and df/dp, the three", per_call(calls, || d.linearise(&y, &three, &mut out3, &mut lin)));
    let v: Vec<f64> = (0..d.len()).map(|k| (k % 7) as f64 - 3.0).collect();
    let base = f.clone();
    println!("{:<48} {:>8.2} us", "J v + df/dp from the faces", per_call(calls, || d.linearised_times_plus(&lin, &v, &base, &mut f)));
    Ok(())
}
