//! Every integrator × linear solver × Jacobian on one case, side by side:
//! steps, RHS evaluations (and those for difference-quotient Jacobians),
//! Jacobian evaluations, wall time, and the max error over the output times
//! against CVODE BDF + band + analytic at rtol 1e-10 — or the failure and
//! its flag. Prints a Markdown table (the one in docs/numerics.md).
//!
//!     cargo run --release --example method_table -- [CASE] [KEY=VALUE ...]
//!     (default: fig3-rd2 grid.cells=200 solver.rtol=1e-6 solver.atol=1e-8
//!      solver.max_steps=50000: a method that needs more is reported as
//!      failing with CV_TOO_MUCH_WORK)

use granstokes::io::{parse_set, Case};
use granstokes::integration::{simulate_quiet, Outcome, Problem};

fn run(name: &str, sets: &[String]) -> (Problem, Outcome) {
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).expect("KEY=VALUE")).collect();
    let c = Case::load(name, &sets).unwrap_or_else(|e| panic!("{e}"));
    let p = Problem::new(&c.scene().unwrap_or_else(|e| panic!("{e}")));
    let o = simulate_quiet(&p).unwrap();
    (p, o)
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let name = if args.first().is_some_and(|a| !a.contains('=')) { args.remove(0) } else { "fig3-rd2".into() };
    let mut base: Vec<String> = vec!["grid.cells=200".into(), "solver.rtol=1e-6".into(), "solver.atol=1e-8".into(), "solver.max_steps=50000".into()];
    base.extend(args);
    let mut reference = base.clone();
    reference.extend(["solver.max_steps=500000".into(), "solver.rtol=1e-10".into(), "solver.atol=1e-12".into(), "solver.integrator=bdf".into(), "solver.linear_solver=band".into(), "solver.jacobian=analytic".into()]);
    let (_, r) = run(&name, &reference);
    assert!(r.ok(), "reference failed: {:?}", r.error);
    let matrix: [(&str, &str, &str); 9] = [
        ("band", "analytic", ""),
        ("band", "dq", ""),
        ("dense", "analytic", ""),
        ("dense", "dq", ""),
        ("klu", "analytic", ""),
        ("gmres", "dq", "band"),
        ("gmres", "dq", "none"),
        ("gmres", "analytic", "band"),
        ("gmres", "analytic", "none"),
    ];
    println!("| integrator | nonlinear | linear solver | Jacobian | steps | RHS evals (+ for Jacobians) | Jacobian evals | wall time (s) | max error vs reference |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut combos: Vec<(String, String, String, String, String)> = Vec::new();
    for integ in ["bdf", "adams", "ida"] {
        for (ls, jac, pre) in matrix {
            if integ == "ida" && pre == "band" {
                continue;
            }
            combos.push((integ.into(), "newton".into(), ls.into(), jac.into(), pre.into()));
        }
    }
    combos.push(("adams".into(), "fixed-point".into(), "-".into(), "-".into(), "".into()));
    combos.push(("bdf".into(), "fixed-point".into(), "-".into(), "-".into(), "".into()));
    for (integ, nl, ls, jac, pre) in combos {
        let mut sets = base.clone();
        sets.push(format!("solver.integrator={integ}"));
        sets.push(format!("solver.nonlinear={nl}"));
        if ls != "-" {
            sets.push(format!("solver.linear_solver={ls}"));
            sets.push(format!("solver.jacobian={jac}"));
        }
        if !pre.is_empty() {
            sets.push(format!("solver.preconditioner={pre}"));
        } else if ls == "gmres" {
            sets.push("solver.preconditioner=none".into());
        }
        let (p, o) = run(&name, &sets);
        let d = &p.disc;
        let s = &o.stats;
        let err = o
            .snapshots
            .iter()
            .zip(&r.snapshots)
            .skip(1)
            .map(|(a, b)| (0..d.n).map(|i| (d.u(&a.y, i) - d.u(&b.y, i)).abs().max((d.phi(&a.y, i) - d.phi(&b.y, i)).abs())).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        let outcome = match &o.error {
            None => format!("{err:.2e}"),
            Some(e) => format!("failed: {} at t_hat {:.3e}", e.flag_name().unwrap_or("?"), o.t_hat_reached),
        };
        let lsname = match (ls.as_str(), pre.as_str()) {
            ("gmres", "" | "none") => "gmres (no prec.)".to_string(),
            ("gmres", _) => format!("{ls} ({pre} prec.)"),
            _ => ls.clone(),
        };
        println!(
            "| {integ} | {nl} | {lsname} | {jac} | {} | {} (+{}) | {} | {:.2} | {outcome} |",
            s.steps, s.rhs_evals, s.rhs_evals_jac + s.rhs_evals_precond, s.jac_evals, o.integrate_seconds
        );
    }
}
