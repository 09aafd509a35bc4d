//! The filtered step control is honest on the model: on fig3-rd2 and
//! fig2b-lithostatic (N = 50), every DIRK table it is recommended with —
//! Jørgensen et al.'s ESDIRK34 and ARKODE's L2SA family — at rtol 1e-5,
//! 1e-7 and 1e-9 (atol 1e-2 rtol, phi's 1e-3 rtol, as the peer benchmark
//! sets them) stays within 20 times rtol of CVODE BDF + band at rtol 1e-12
//! at every output time (so it reaches the reference's final state, the
//! discrete steady state), and conserves the mean of phi to 1e-12.
//! Where a table's error goes beyond that bound it finishes and conserves
//! too, is held to the bound at the looser tolerances only, and
//! docs/numerics.md names it with its error: TR-BDF2 from rtol 1e-7 on,
//! ESDIRK34 and ESDIRK4(3)7 at rtol 1e-9. The achieved error is measured,
//! never taken from the estimate.

mod common;
use common::case;
use granstokes::integration::{simulate_quiet, Problem};

const RTOLS: [f64; 3] = [1e-5, 1e-7, 1e-9];

/// Each table and the tolerances at which it is held to 20 rtol: all but
/// where docs/numerics.md names its estimate as underestimating.
const TABLES: &[(&str, &[f64])] = &[
    ("ARKODE_TRBDF2_3_3_2", &[1e-5]),
    ("JKT_ESDIRK_4_4_3", &[1e-5, 1e-7]),
    ("ARKODE_ESDIRK324L2SA_4_2_3", &RTOLS),
    ("ARKODE_ESDIRK325L2SA_5_2_3", &RTOLS),
    ("ARKODE_ESDIRK436L2SA_6_3_4", &RTOLS),
    ("ARKODE_ESDIRK43I6L2SA_6_3_4", &RTOLS),
    ("ARKODE_QESDIRK436L2SA_6_3_4", &RTOLS),
    ("ARKODE_ESDIRK437L2SA_7_3_4", &[1e-5, 1e-7]),
    ("ARKODE_ESDIRK547L2SA_7_4_5", &RTOLS),
];

#[test]
fn every_recommended_table_reaches_the_reference_within_twenty_tolerances() {
    let mut over = Vec::new();
    for name in ["fig3-rd2", "fig2b-lithostatic"] {
        let r = case(name, &["grid.cells=50", "solver.rtol=1e-12", "solver.atol=1e-14"]);
        let rp = Problem::new(&r.scene().unwrap());
        let reference = simulate_quiet(&rp).unwrap();
        assert!(reference.ok());
        let d = &rp.disc;
        let mean = |y: &[f64]| (0..d.n).map(|i| d.phi(y, i)).sum::<f64>() / d.n as f64;
        let m0 = mean(&reference.snapshots[0].y);
        for (table, held) in TABLES {
            for rtol in RTOLS {
                let sets = [
                    "grid.cells=50".to_string(),
                    "solver.integrator=dirk".into(),
                    format!("solver.table=\"{table}\""),
                    format!("solver.rtol={rtol:e}"),
                    format!("solver.atol={:e}", 1e-2 * rtol),
                    format!("solver.atol_phi={:e}", 1e-3 * rtol),
                ];
                let refs: Vec<&str> = sets.iter().map(String::as_str).collect();
                let c = case(name, &refs);
                let p = Problem::new(&c.scene().unwrap());
                let o = simulate_quiet(&p).unwrap();
                assert!(o.ok(), "{name} {table} rtol {rtol:e}: {:?}", o.error);
                assert_eq!(o.snapshots.len(), reference.snapshots.len());
                let mut worst = 0.0f64;
                for (a, b) in o.snapshots.iter().zip(&reference.snapshots) {
                    for i in 0..d.n {
                        worst = worst.max((d.u(&a.y, i) - d.u(&b.y, i)).abs()).max((d.phi(&a.y, i) - d.phi(&b.y, i)).abs());
                    }
                    assert!((mean(&a.y) - m0).abs() < 1e-12, "{name} {table}: mean phi moved at t_hat {}", a.t_hat);
                }
                eprintln!("{name} {table} rtol {rtol:e}: {} steps ({} rejected), error {:.2} rtol", o.stats.steps, o.stats.err_test_fails, worst / rtol);
                if held.contains(&rtol) && worst > 20.0 * rtol {
                    over.push(format!("{name} {table} rtol {rtol:e}: {worst:e} from the reference ({:.1} rtol)", worst / rtol));
                }
            }
        }
    }
    assert!(over.is_empty(), "beyond 20 rtol:\n{}", over.join("\n"));
}
