//! `granstokes cases`: the built-in cases (compiled into the binary from
//! `data/cases/`), one line each with its description, on stdout; with
//! `--keys`, every key a case may set (the table of docs/cases.md, from
//! the one table of keys); with `--tables`, the DIRK tables' stiff limits
//! (the table of docs/numerics.md).

use super::emit;
use crate::integration::RunError;
use crate::io::{builtin_cases, markdown_table, stiff_limits_markdown, Case};

/// `granstokes cases`' options.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print every case key, its default, its admissible values and its
    /// meaning (a Markdown table: the one of docs/cases.md) instead.
    #[arg(long, conflicts_with = "tables")]
    pub keys: bool,
    /// Print every implicit Runge–Kutta table the `dirk` integrator takes,
    /// with its stability function and its embedded error estimate, raw and
    /// filtered, at z = hλ = −1e2, −1e4 and −1e6 (a Markdown table: the one
    /// of docs/numerics.md) instead.
    #[arg(long)]
    pub tables: bool,
}

/// Where a one-step method was measured faster than the default `bdf-band`
/// on a built-in case (docs/performance.md, "One-step methods against their
/// counterparts"): the case and the note printed beside it.
const FASTER: &[(&str, &str)] = &[(
    "fig2b-lithostatic",
    "at errors near 1e-6 try dirk-band:ARKODE_ESDIRK325L2SA_5_2_3: 0.55-0.89 of bdf-band's time (AMD EPYC; docs/performance.md)",
)];

/// Runs the command.
pub fn execute(args: &Args) -> Result<(), RunError> {
    if args.keys {
        emit(&markdown_table());
        return Ok(());
    }
    if args.tables {
        emit(&stiff_limits_markdown());
        return Ok(());
    }
    for name in builtin_cases() {
        let d = Case::load(&name, &[]).map(|c| c.description).unwrap_or_else(|e| format!("(invalid: {e})"));
        emit(&format!("{name:<22} {d}\n"));
        if let Some((_, note)) = FASTER.iter().find(|(c, _)| *c == name) {
            emit(&format!("{:<22} {note}\n", ""));
        }
    }
    Ok(())
}
