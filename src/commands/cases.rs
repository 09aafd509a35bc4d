//! `granstokes cases`: the built-in cases (compiled into the binary from
//! `data/cases/`), one line each with its description, on stdout; with
//! `--keys`, every key a case may set (the table of docs/cases.md, from
//! the one table of keys).

use super::emit;
use crate::integration::RunError;
use crate::io::{builtin_cases, markdown_table, Case};

/// `granstokes cases`' options.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print every case key, its default, its admissible values and its
    /// meaning (a Markdown table: the one of docs/cases.md) instead.
    #[arg(long)]
    pub keys: bool,
}

/// Runs the command.
pub fn execute(args: &Args) -> Result<(), RunError> {
    if args.keys {
        emit(&markdown_table());
        return Ok(());
    }
    for name in builtin_cases() {
        let d = Case::load(&name, &[]).map(|c| c.description).unwrap_or_else(|e| format!("(invalid: {e})"));
        emit(&format!("{name:<22} {d}\n"));
    }
    Ok(())
}
