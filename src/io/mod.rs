//! Layer 3, input and output: the case file (its schema, the `--set`
//! overrides, the checks, the input files, the resolution into a
//! `Scene`), the CSV and JSON files every command writes (whole or not at
//! all) and the charts. What the commands use is re-exported here, and
//! the modules are private.

mod case;
mod chart;
mod keys;
mod output;
mod schema;
mod tables;

pub use case::{builtin_cases, parse_set, read_input_file};
pub use keys::{is_integer_key, key, markdown_table, Key, KEYS, MAX_CELLS};
pub use tables::{stiff_limits_markdown, STIFF_Z};
pub use schema::{clip, Case, ModelKind, Number, Range};
pub use chart::{axis_for, save, uniq, Axis, Corner, Fill, GridChart, LineChart, Panel, Series, Style, H, W};
pub use output::{
    check_out_dir, read_columns, read_existing_rows, read_rows, write_columns, write_json, write_rows, write_whole, AtPath, HistoryWriter, OutputDir,
    ProfileWriter, RowStream, Summary,
};
