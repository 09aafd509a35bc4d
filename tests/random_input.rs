//! No input reaches a panic: random `--set` assignments over every
//! documented key — valid, out of range, NaN, infinite, huge, of the wrong
//! type — and random `--grid`, `--shard` and `--rtol` strings. Every run
//! exits 0, 1 or 2 (never 101 or a signal); exit 2 writes nothing; a run
//! that exits 0 wrote only finite numbers.

use std::path::PathBuf;
use std::process::Command;

use proptest::prelude::*;

/// Every key of the table of keys (docs/cases.md), and two that are none.
fn keys() -> Vec<&'static str> {
    granstokes::io::KEYS.iter().map(|k| k.name).chain(["bogus.key", "wall.bogus"]).collect()
}

/// Keys whose valid values can make a run long: only invalid values are drawn for them.
const COSTLY: &[&str] = &["grid.cells", "output.times", "solver.max_steps", "output.per_decade", "solver.rtol", "solver.atol", "solver.atol_u", "solver.atol_phi", "solver.init_step", "domain.depth", "solver.max_order", "solver.recoveries"];

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        (-3.0f64..3.0).prop_map(|v| format!("{v}")),
        (0.0f64..1.0).prop_map(|v| format!("{v}")),
        (1u32..20).prop_map(|v| format!("{v}")),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e300".to_string()),
        Just("-1e-300".to_string()),
        Just("0".to_string()),
        Just("-7".to_string()),
        Just("999999999999".to_string()),
        Just("true".to_string()),
        Just("[1.0, 2.0]".to_string()),
        Just("[]".to_string()),
        Just("{ a = 1 }".to_string()),
        Just("\"\"".to_string()),
        Just("\"../x\"".to_string()),
        prop::sample::select(vec![
            "coupled", "momentum", "segregation", "quasi-static", "auto", "jop", "regularised", "chord", "smooth", "stress",
            "velocity", "lithostatic", "constant", "mixed", "inverse", "graded", "file", "bdf", "adams", "ida", "band",
            "dense", "klu", "gmres", "dq", "analytic", "fixed-point", "newton", "none", "sundials", "optimised", "x-y",
        ])
        .prop_map(String::from),
    ]
}

fn is_invalid_number(v: &str) -> bool {
    match v.parse::<f64>() {
        Ok(x) => !x.is_finite() || x <= 0.0 || x > 1e12,
        Err(_) => true,
    }
}

fn assignment() -> impl Strategy<Value = (String, String)> {
    (prop::sample::select(keys()), value()).prop_filter("costly keys get invalid values only", |(k, v)| !COSTLY.contains(k) || is_invalid_number(v)).prop_map(|(k, v)| (k.to_string(), v))
}

fn dir(tag: &str, k: u64) -> PathBuf {
    std::env::temp_dir().join(format!("granstokes-random-{tag}-{}-{k}", std::process::id()))
}

fn granstokes(args: &[String]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_granstokes")).args(args).output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn check_exit(code: Option<i32>, err: &str, args: &[String]) {
    assert!(matches!(code, Some(0 | 1 | 2)), "exit {code:?} for {args:?}: {err}");
    assert!(!err.contains("panicked"), "a panic for {args:?}: {err}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_sets_never_panic(sets in prop::collection::vec(assignment(), 1..4), k in any::<u64>()) {
        let out = dir("run", k);
        let _ = std::fs::remove_dir_all(&out);
        // Cheap by default: the random assignments come after and win.
        let mut args: Vec<String> = ["run", "fig3-rd2", "--set", "grid.cells=8", "--set", "output.times=[1e-3, 1e-1]", "--set", "solver.max_steps=300"]
            .iter().map(|s| s.to_string()).collect();
        for (key, v) in &sets {
            args.extend(["--set".to_string(), format!("{key}={v}")]);
        }
        args.extend(["--out".to_string(), out.display().to_string()]);
        let (code, err) = granstokes(&args);
        check_exit(code, &err, &args);
        if code == Some(2) {
            prop_assert!(!out.exists(), "exit 2 wrote {} for {:?}", out.display(), args);
            prop_assert_eq!(err.trim().lines().count(), 1, "one line for {:?}: {}", args, err);
        }
        if code == Some(0) {
            let text = std::fs::read_to_string(out.join("profiles.csv")).unwrap();
            for line in text.lines().skip(1) {
                for v in line.split(',') {
                    let x: f64 = v.parse().unwrap();
                    prop_assert!(x.is_finite(), "status ok with {} in profiles.csv for {:?}", v, args);
                }
            }
            let rec: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
            prop_assert_eq!(&rec["status"], "ok");
        }
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn random_axes_shards_and_tolerances_never_panic(
        axis in "[a-z_.]{0,20}(=[-0-9.e]{0,6}(\\.\\.[-0-9.eainf]{0,6})?(:[0-9]{0,3}(:log)?)?)?",
        key in prop::sample::select(vec!["wall.friction", "mixture.chi_mu", "grid.cells", "initial.phi", "solver.rtol", "bogus"]),
        from in prop::sample::select(vec!["0.4", "-1", "0", "nan", "inf", "1e9", "x"]),
        to in prop::sample::select(vec!["1.2", "0.4", "-0.5", "nan", "1e-300", ""]),
        count in prop::sample::select(vec!["1", "2", "3", "0", "100000", "x", ""]),
        shard in "[0-9/x-]{0,5}",
        rtol in "[-0-9.e:]{0,12}",
        k in any::<u64>(),
    ) {
        let out = dir("scales", k);
        let _ = std::fs::remove_dir_all(&out);
        for grid in [axis.clone(), format!("{key}={from}..{to}:{count}")] {
            let args: Vec<String> = ["scales", "fig3-rd2", "--grid", &grid, "--out", &out.display().to_string()].iter().map(|s| s.to_string()).collect();
            let (code, err) = granstokes(&args);
            check_exit(code, &err, &args);
            if code == Some(2) {
                prop_assert!(!out.exists(), "exit 2 wrote {} for {:?}", out.display(), args);
            }
            let _ = std::fs::remove_dir_all(&out);
        }
        let args: Vec<String> = ["sweep", "fig3-rd2", "--set", "grid.cells=8", "--set", "output.times=[1e-2]", "--methods", "bdf-band",
            "--repeat", "0", "--jobs", "1", "--rtol", &rtol, "--shard", &shard, "--out", &out.display().to_string()]
            .iter().map(|s| s.to_string()).collect();
        let (code, err) = granstokes(&args);
        check_exit(code, &err, &args);
        if code == Some(2) {
            prop_assert!(!out.exists(), "exit 2 wrote {} for {:?}", out.display(), args);
        }
        let _ = std::fs::remove_dir_all(&out);
    }
}
