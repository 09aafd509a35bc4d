//! The granstokes side of `make bench-peers` (docs/performance.md).
//!
//!     cargo run --release --example peers -- [CASE] [CELLS] [OUT_DIR] [TARGET]
//!
//! Writes `OUT_DIR/problem.json` — the resolved parameters, grid, initial
//! state, output times, absolute-tolerance rule and the reference states
//! (CVODE BDF + band at rtol 1e-12, checked against IDA) that the SciPy and
//! diffsol peers read, with a check vector (`y`, `f(y)`, `v`, `J(y) v`) each
//! peer must reproduce before it is timed — and `OUT_DIR/granstokes.json`:
//! granstokes' own runs, walking the tolerance ladder from loose to tight
//! until the error reaches TARGET, then timing that tolerance REPEATS times
//! (median), and EXTRA_RUNGS tighter rungs (one run each) for the fit of
//! time against error that `bench/peers/table.py` prints.

use std::path::PathBuf;
use std::time::Instant;

use granstokes::io::Case;
use granstokes::integration::{simulate_quiet, velocity_atol_cap, Problem};
use granstokes::commands::sweep::reference;
use granstokes::integration::errors_against;
use sundials_wrap::MethodChoice;
use serde_json::json;

const ATOL_FACTOR: f64 = 1e-2;
/// The concentration's absolute tolerance per rtol (PEER_PHI_ATOL_FACTOR overrides it):
/// a tenth of the others', which every solver here reaches the target with sooner
/// (docs/performance.md, "How the peers are compared").
const PHI_ATOL_FACTOR: f64 = 1e-3;
const REPEATS: usize = 5;
/// granstokes' methods compared (PEER_METHODS overrides the list): the
/// multistep ones, and ARKODE's one-step ones with the peers' tables —
/// TR-BDF2 (diffsol's, ARKODE's own table), Jørgensen et al.'s ESDIRK34 and
/// Tsitouras' 5(4) (diffsol's, as user tables), Dormand–Prince 5(4)
/// (SciPy's RK45) — ARKODE's L2SA family of ESDIRKs (against SciPy's
/// Radau) and MRI, each DIRK under the filtered step control and ARKODE's
/// own (`-arkode`). `imex` is left out: its explicit segregation rows hold
/// it to the diffusion limit (600 000 steps at N = 200, docs/numerics.md).
const METHODS: &[&str] = &[
    "bdf-band",
    "bdf-klu",
    "ida-band",
    "bdf-band-dq",
    "dirk-band:ARKODE_TRBDF2_3_3_2",
    "dirk-band-arkode:ARKODE_TRBDF2_3_3_2",
    "dirk-band:JKT_ESDIRK_4_4_3",
    "dirk-band-arkode:JKT_ESDIRK_4_4_3",
    "dirk-band:ARKODE_ESDIRK324L2SA_4_2_3",
    "dirk-band-arkode:ARKODE_ESDIRK324L2SA_4_2_3",
    "dirk-band:ARKODE_ESDIRK325L2SA_5_2_3",
    "dirk-band-arkode:ARKODE_ESDIRK325L2SA_5_2_3",
    "dirk-band:ARKODE_ESDIRK436L2SA_6_3_4",
    "dirk-band-arkode:ARKODE_ESDIRK436L2SA_6_3_4",
    "dirk-band:ARKODE_ESDIRK43I6L2SA_6_3_4",
    "dirk-band-arkode:ARKODE_ESDIRK43I6L2SA_6_3_4",
    "dirk-band:ARKODE_QESDIRK436L2SA_6_3_4",
    "dirk-band-arkode:ARKODE_QESDIRK436L2SA_6_3_4",
    "dirk-band:ARKODE_ESDIRK437L2SA_7_3_4",
    "dirk-band-arkode:ARKODE_ESDIRK437L2SA_7_3_4",
    "dirk-band:ARKODE_ESDIRK547L2SA_7_4_5",
    "dirk-band-arkode:ARKODE_ESDIRK547L2SA_7_4_5",
    "mri-band",
    "mri-band-arkode",
    "erk:TSITOURAS_7_4_5",
    "erk",
];
/// Rungs walked past the one that reaches the target (every peer reads it
/// from problem.json), so that a fit of time against error brackets it.
const EXTRA_RUNGS: usize = 2;

/// The tolerance ladder: quarter decades from a hundred times the target
/// error (rounded to a quarter decade) down to 1e-11 — fine enough that every
/// solver lands within a factor 1.8 of the target error, and starting where
/// every solver here is still off the target (by 3.2 times or more on the
/// four cases of `make bench-peers`; the loosest rung any lands on is 1e-5
/// at target 1e-6), so that the walk spends little on rungs no fit uses.
fn ladder(target: f64) -> Vec<f64> {
    let top = (4.0 * (100.0 * target).log10()).round() / 4.0;
    let rungs = (4.0 * (top + 11.0)).round().max(0.0) as usize + 1;
    (0..rungs).map(|k| 10f64.powf(top - 0.25 * k as f64)).collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map(String::as_str).unwrap_or("fig3-rd2");
    let cells: usize = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(200);
    let out = PathBuf::from(args.get(2).map(String::as_str).unwrap_or("bench/out"));
    let target: f64 = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(1e-6);
    // phi's absolute tolerance as a multiple of rtol (every peer reads it).
    let phi_af: f64 = std::env::var("PEER_PHI_ATOL_FACTOR").ok().map(|s| s.parse()).transpose()?.unwrap_or(PHI_ATOL_FACTOR);
    std::fs::create_dir_all(&out)?;
    let case = Case::load(name, &[("grid.cells".into(), toml::Value::Integer(cells as i64))])?;

    eprintln!("peers: reference for {name}, N = {cells} (BDF + band at rtol 1e-12, checked with IDA) ...");
    let scene = case.scene()?;
    let (problem, refo, rec) = reference(&case, &scene, 1e-12, ATOL_FACTOR)?;
    eprintln!("peers: reference {} steps, {:.2} s; IDA check differs by {:.1e} (u_hat), {:.1e} (phi)", rec.steps, rec.wall_seconds, rec.difference_u_hat, rec.difference_phi);
    let d = &problem.disc;
    // A check state: the reference at the second output time, and a smooth v.
    let y = refo.snapshots[2.min(refo.snapshots.len() - 1)].y.clone();
    let mut f = vec![0.0; d.len()];
    d.rhs(&y, &mut f);
    let v: Vec<f64> = (0..d.len()).map(|k| (0.37 * k as f64).sin()).collect();
    let mut jv = vec![0.0; d.len()];
    d.jacobian_times(&y, &v, &mut jv);
    let p_face: Vec<f64> = (0..=d.n).map(|k| problem.scene.params.pressure(k as f64 * d.dz)).collect();
    let problem_json = json!({
        "case": name,
        "cells": d.n,
        "unknowns": d.len(),
        "layout": "interleaved (u_hat_0, phi_0, u_hat_1, phi_1, ...)",
        "params": &problem.scene.params,
        "dz": d.dz,
        "p_face": p_face,
        "y0": &problem.y0,
        "times": &case.output.times,
        "atol_factor": ATOL_FACTOR,
        "phi_atol_factor": phi_af,
        "velocity_atol_cap": velocity_atol_cap(d),
        "target_error": target,
        "ladder": ladder(target),
        "repeats": REPEATS,
        "extra_rungs": EXTRA_RUNGS,
        "reference": &rec,
        "reference_states": refo.snapshots.iter().map(|s| &s.y).collect::<Vec<_>>(),
        "check": { "y": y, "f": f, "v": v, "jv": jv },
        "paths": paths(),
    });
    std::fs::write(out.join("problem.json"), serde_json::to_string(&problem_json)?)?;

    let mut rows = Vec::new();
    let methods = std::env::var("PEER_METHODS").unwrap_or_else(|_| METHODS.join(","));
    for m in methods.split(',').filter(|m| !m.is_empty()) {
        let method = MethodChoice::parse(m)?;
        let (mut chosen, mut past) = (None, 0);
        for rtol in ladder(target) {
            if chosen.is_some() {
                if past == EXTRA_RUNGS {
                    break;
                }
                past += 1;
            }
            let mut c = scene.with_method(&method)?;
            c.solver.rtol = rtol;
            c.solver.atol = ATOL_FACTOR * rtol;
            c.atol_phi = Some(phi_af * rtol);
            c.solver.max_steps = if method.integrator.implicit() { 200_000 } else { 20_000 };
            let p = Problem::new(&c);
            let t0 = Instant::now();
            let o = simulate_quiet(&p)?;
            let wall = t0.elapsed().as_secs_f64();
            let (eu, ep, _, _) = errors_against(&p, &o.snapshots, &refo.snapshots);
            let row = json!({
                "peer": "granstokes", "variant": m, "rtol": rtol, "ok": o.ok(),
                "flag": o.error.as_ref().and_then(|e| e.flag_name().map(str::to_string)),
                "t_reached": o.t_hat_reached, "error_u_hat": eu, "error_phi": ep,
                "wall_seconds": wall, "rhs_evals": o.stats.rhs_evals + o.stats.rhs_evals_jac,
                "jac_evals": o.stats.jac_evals, "steps": o.stats.steps, "timed": false,
            });
            eprintln!("peers: granstokes {m:<12} rtol {rtol:.2e}: error u {eu:.2e} phi {ep:.2e}, {wall:.3} s, {} steps", o.stats.steps);
            rows.push(row);
            if !o.ok() {
                break; // tighter tolerances fail at least as surely and cost more
            }
            if chosen.is_none() && eu.max(ep) <= target {
                chosen = Some((rows.len() - 1, c, p));
            }
        }
        if let Some((at, c, p)) = chosen {
            let times: Vec<f64> = (0..REPEATS)
                .map(|_| {
                    let t0 = Instant::now();
                    let _ = simulate_quiet(&p);
                    t0.elapsed().as_secs_f64()
                })
                .collect();
            let row = &mut rows[at];
            row["timed"] = json!(true);
            row["wall_seconds"] = json!(median(times.clone()));
            row["wall_all"] = json!(times);
            eprintln!("peers: granstokes {m}: rtol {:.2e} reaches the target; median of {REPEATS}: {:.4} s", c.solver.rtol, row["wall_seconds"]);
        }
    }
    std::fs::write(out.join("granstokes.json"), serde_json::to_string_pretty(&rows)?)?;
    eprintln!("peers: wrote {}/problem.json and granstokes.json", out.display());
    Ok(())
}

/// Which of granstokes' fast paths this machine ran: the AVX2/FMA face loops
/// (x86-64 with both) and sundials-wrap's kernels.
fn paths() -> serde_json::Value {
    #[cfg(target_arch = "x86_64")]
    let simd = granstokes::physics::avx2_fma();
    #[cfg(not(target_arch = "x86_64"))]
    let simd = false;
    json!({ "avx2_fma_face_loops": simd, "kernels": format!("{:?}", sundials_wrap::Kernels::Optimised.effective()) })
}
