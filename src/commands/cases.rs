//! `granstokes cases`: the built-in cases (compiled into the binary from
//! `data/cases/`), one line each with its description, on stdout.

use super::emit;
use crate::io::{builtin_cases, Case};
use crate::integration::RunError;

/// Runs the command.
pub fn execute() -> Result<(), RunError> {
    for name in builtin_cases() {
        let d = Case::load(&name, &[]).map(|c| c.description).unwrap_or_else(|e| format!("(invalid: {e})"));
        emit(&format!("{name:<22} {d}\n"));
    }
    Ok(())
}
