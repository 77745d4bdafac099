//! Writes a study's report folder: `report.md` (tables and figures), one CSV per
//! experiment, the figures, and one animated dig per machine; each experiment's files
//! as soon as it finishes.

use std::fmt::Write as _;
use std::path::Path;

use crate::animation::{film_dig_of, filmed_variant};
use crate::field::field_table;
use crate::findings::{findings, findings_markdown};
use crate::plots::plot_experiment;
use crate::run::{StudyError, run_study};
use crate::study::Study;
use crate::table::{csv, markdown};

/// Errors writing a report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The study is invalid.
    #[error(transparent)]
    Study(#[from] StudyError),
    /// A file could not be written.
    #[error("writing {path}: {message}")]
    Write {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
}

fn write(path: &Path, text: &str) -> Result<(), ReportError> {
    std::fs::write(path, text).map_err(|e| ReportError::Write { path: path.display().to_string(), message: e.to_string() })
}

/// Runs `study` on `threads` threads and writes the report into `out`; prints each
/// experiment's table to stdout as it finishes. Returns the Markdown report.
pub fn write_report(study: &Study, out: &Path, threads: usize) -> Result<String, ReportError> {
    std::fs::create_dir_all(out).map_err(|e| ReportError::Write { path: out.display().to_string(), message: e.to_string() })?;
    let mut md = format!(
        "# loader-gym: the field study's experiments\n\n{} digs per variant, seeds {} to {}, start {} m from the pile toe. \
         td: entry to breakout; Wd: actuator work (trapezoid rule, sensed forces); Md: weighed with the machine's \
         calibration; statistics over successful digs; Δ: change of the mean against the baseline.{}\n",
        study.episodes,
        study.seed,
        study.seed + study.episodes - 1,
        study.lip_to_toe_m,
        study.physics_step_s.map_or(String::new(), |dt| format!(" Physics step {} ms (not each machine's default).", dt * 1e3))
    );
    let mut failure = None;
    let mut filmed: Vec<String> = Vec::new();
    let results = run_study(study, threads, |r| {
        if failure.is_some() {
            return;
        }
        let id = &r.experiment.id;
        let table = markdown(r);
        println!("\n## {}\n\n{table}", r.experiment.title);
        let _ = write!(md, "\n## {}\n\n{table}\nPer-dig data: [{id}.csv]({id}.csv)\n\n", r.experiment.title);
        if let Some(field) = field_table(r) {
            println!("Field (the paper's Table 2) against this run:\n\n{field}");
            let _ = write!(
                md,
                "Field (the paper's Table 2) against this run. Simulated \"all digs\" are those that entered the pile: td to breakout \
                 or to the failure, Wd over it, Md weighed or, without weighing, the true mass in the bucket.\n\n{field}\n"
            );
        }
        if let Err(e) = write(&out.join(format!("{id}.csv")), &csv(r)) {
            failure = Some(e);
            return;
        }
        match plot_experiment(r, out) {
            Ok(_) => {
                let _ = write!(
                    md,
                    "![{id} scatter]({id}_scatter.png)\n\n![{id} traces]({id}_traces.png)\n\n![{id} histograms]({id}_histograms.png)\n"
                );
            }
            Err(e) => failure = Some(ReportError::Write { path: out.join(id).display().to_string(), message: e }),
        }
        // One animation per machine: its first experiment's ALC, nominal dig.
        if failure.is_none() && !filmed.contains(&r.experiment.machine) {
            filmed.push(r.experiment.machine.clone());
            let gif = format!("{id}_dig.gif");
            let v = filmed_variant(r);
            match film_dig_of(study, r, &out.join(&gif)) {
                Ok(_) => {
                    let _ = write!(
                        md,
                        "\n![{id}: {} digging its nominal dig, seed {}, at twice real time]({gif})\n",
                        v.variant.label, v.nominal_seed
                    );
                }
                Err(e) => failure = Some(ReportError::Write { path: out.join(&gif).display().to_string(), message: e }),
            }
        }
        if failure.is_none() {
            failure = write(&out.join("report.md"), &md).err();
        }
    })?;
    if let Some(e) = failure {
        return Err(e);
    }
    let f = findings(&results);
    if !f.is_empty() {
        let list = findings_markdown(&f);
        println!("\n## The field study's findings\n\n{list}");
        let _ = write!(md, "\n## The field study's findings\n\n{list}");
        write(&out.join("report.md"), &md)?;
    }
    Ok(md)
}
