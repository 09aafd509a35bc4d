//! The one table of keys (`io::KEYS`) is the case's schema: every key of
//! a serialised case is in it and every key in it is a case key (setting
//! it never says "unknown field"); its numbers read and write the typed
//! case; its ranges are the ones `validate` applies; and docs/cases.md
//! holds its table, verbatim.

use granstokes::io::{parse_set, Case, KEYS};

/// The dotted keys of a TOML tree.
fn leaves(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                leaves(&if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, x, out);
            }
        }
        _ => out.push(prefix.to_string()),
    }
}

#[test]
fn the_table_is_the_schema() {
    // Every key a case serialises, with every optional key set.
    let sets = [
        "rheology.a_reg=16000.0", "rheology.blend=0.1", "domain.depth=0.003", "solver.atol_u=1e-12", "solver.atol_phi=1e-12", "solver.max_order=3",
        "solver.init_step=1e-9", "solver.nonlin_conv_coef=0.2", "solver.eps_lin=0.05", "description=\"x\"", "solver.step_safety=0.8",
        "solver.step_bias=1.5", "solver.step_growth=5.0", "solver.step_shrink=0.25", "solver.step_hold=1.2", "solver.step_k_i=0.8", "solver.step_k_p=0.3",
        "solver.step_max_rejects=10", "solver.predictor=2", "solver.max_nonlin_iters=4",
    ];
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    let c = Case::load("fig3-rd2", &sets).unwrap();
    let mut keys = Vec::new();
    leaves("", &toml::Value::try_from(&c).unwrap(), &mut keys);
    let table: Vec<&str> = KEYS.iter().map(|k| k.name).collect();
    for k in &keys {
        assert!(table.contains(&k.as_str()), "`{k}` is a case key missing from the table of keys");
    }
    for k in &table {
        // initial.file goes with initial.kind = "file", solver.table with a
        // one-step integrator (which takes no max_order), solver.coupling
        // with mri: set below.
        let later = ["initial.file", "solver.table", "solver.coupling"];
        assert!(keys.iter().any(|x| x == k) || later.contains(k), "`{k}` is in the table but not a case key");
        let (key, v) = parse_set(&format!("{k}=1")).unwrap();
        if let Err(e) = Case::load("fig3-rd2", &[(key, v)]) {
            assert!(!e.reason.contains("unknown field"), "`{k}`: {}", e.reason);
        }
    }
    assert_eq!(table.len(), keys.len() + 3, "one row per key (and initial.file, solver.table, solver.coupling)");
    let dirk = [parse_set("solver.integrator=dirk").unwrap(), parse_set("solver.table=\"ARKODE_TRBDF2_3_3_2\"").unwrap()];
    let c = Case::load("fig3-rd2", &dirk).unwrap();
    let mut keys = Vec::new();
    leaves("", &toml::Value::try_from(&c).unwrap(), &mut keys);
    assert!(keys.iter().any(|k| k == "solver.table"));
    let mri = [parse_set("solver.integrator=mri").unwrap(), parse_set("solver.coupling=\"ARKODE_MRI_GARK_IRK21a\"").unwrap()];
    let c = Case::load("fig3-rd2", &mri).unwrap();
    let mut keys = Vec::new();
    leaves("", &toml::Value::try_from(&c).unwrap(), &mut keys);
    assert!(keys.iter().any(|k| k == "solver.coupling"));
}

#[test]
fn numbers_read_and_write_the_typed_case_and_their_ranges_are_checked() {
    let c = Case::load("fig3-rd2", &[]).unwrap();
    let mut checked = 0;
    for k in KEYS {
        let Some(n) = &k.numeric else { continue };
        let mut d = c.clone();
        (n.set)(&mut d, granstokes::io::Number::Float(3.0));
        let got = (n.get)(&d).unwrap_or_else(|| panic!("`{}`: set, then unset", k.name)).value();
        assert_eq!(got, 3.0, "`{}`", k.name);
        if let Some(range) = n.range {
            // Far outside every range: refused by validate, naming the key.
            let e = c.with_numbers(&[(k.name, -1e307)]).unwrap_err();
            assert_eq!(e.key, k.name, "{range:?}");
            checked += 1;
        }
    }
    assert!(checked >= 25, "{checked} ranges");
}

#[test]
fn docs_cases_md_holds_the_table() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/cases.md")).unwrap();
    assert!(doc.contains(&granstokes::io::markdown_table()), "docs/cases.md's table is not `granstokes cases --keys`: regenerate it");
}
