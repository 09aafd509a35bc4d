//! Helpers shared by the integration tests: build a case from `--set`-style
//! overrides, run it, and measure its distance from the exact solutions.
#![allow(dead_code)]

use granstokes::case::{parse_set, Case};
use granstokes::solve::{simulate_quiet, Outcome, Problem};

/// A built-in case (or the defaults when `name` is empty) with overrides.
pub fn case(name: &str, sets: &[&str]) -> Case {
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    if name.is_empty() {
        let mut t = toml::Table::new();
        t.insert("name".into(), "test".into());
        Case::from_table(t, &sets, std::path::Path::new(".")).unwrap()
    } else {
        Case::load(name, &sets).unwrap()
    }
}

pub fn run(c: &Case) -> (Problem, Outcome) {
    let p = Problem::new(c).unwrap();
    let o = simulate_quiet(&p).unwrap();
    assert!(o.ok(), "{}: solver failed: {:?}", c.name, o.error);
    (p, o)
}

/// Max-norm errors of the final state against MODEL.md §4.1–4.2:
/// (phi, u_hat), at the cell centres.
pub fn steady_errors(c: &Case) -> (f64, f64) {
    let (ep, eu, _, _) = granstokes::run::steady_errors(c).unwrap_or_else(|e| panic!("{}: {e}", c.name));
    (ep, eu)
}

/// Observed orders between successive errors of a grid-doubling sequence.
pub fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}
