//! Comparing two policies under the evaluation protocol (`protocol`): the digs of
//! both sides on the same seeds (`rows`), paired statistics with bootstrap intervals
//! (`stats`), and the report folder (`write`, `figures`). The command line compares
//! built-in policies and policy files server-side; the Python client runs an agent
//! and the ALC and hands its digs to the same report (`loader-gym compare-report`).

mod figures;
pub mod proportion;
pub mod protocol;
mod rows;
mod stats;
mod write;

pub use rows::{
    CsvError, DIGS_HEADER, DIGS_HEADER_V1, Dig, Side, TRACES_HEADER, TracePoint, dig_line, dig_line_v1, digs_csv, digs_format, read_sides,
};
pub use stats::{Better, Estimate, MetricRow, compare, outcomes};
pub use write::{Context, markdown_table, write_comparison};
