//! The field study's experiments on loader-gym: run them with seeded digs, tabulate
//! them as the paper does, save per-dig CSV and draw the figures.

mod animation;
mod calibrate;
pub mod compare;
mod field;
mod findings;
mod plots;
mod report;
mod run;
mod study;
mod table;

pub use animation::{film_dig_of, filmed_variant};
pub use calibrate::{Calibration, FILL_GRID, PolicyRun, RESISTANCE_GRID, calibrate, write_calibration};
pub use field::{FIELD_R520S, FieldRow, SimRow, field_table};
pub use findings::{Finding, Verdict, findings, findings_markdown};
pub use plots::plot_experiment;
pub use report::{ReportError, write_report};
pub use run::{ExperimentResult, StudyError, VariantResult, plant_params, run_study, validate};
pub use study::{Experiment, Study, Variant, study};
pub use table::{CSV_HEADER, SUMMARY_HEADER, csv, csv_row, markdown, summary_row};
