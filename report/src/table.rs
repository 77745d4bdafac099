//! Tables of an experiment: mean +- standard deviation of td, Wd, Md, success rate
//! and valve saturation, and the change against the baseline in percent, as the
//! field study tabulates; and the per-dig CSV.

use loader_gym_controllers::{DigMetrics, Stat, Summary, work_unit};

use crate::run::ExperimentResult;

fn stat(s: Stat, scale: f64, digits: usize) -> String {
    if s.n == 0 { "-".into() } else { format!("{:.*} ± {:.*}", digits, s.mean / scale, digits, s.sd / scale) }
}

fn change(s: Stat, base: Stat) -> String {
    if s.n == 0 || base.n == 0 || base.mean == 0.0 { "-".into() } else { format!("{:+.0} %", 100.0 * (s.mean - base.mean) / base.mean) }
}

/// The experiment's table in Markdown.
pub fn markdown(r: &ExperimentResult) -> String {
    let (unit, unit_name) = work_unit(r.force_scale);
    let base = Summary::of(&r.variants[r.experiment.baseline].digs);
    let mut t = format!(
        "| variant | digs | success | td [s] | Wd [{unit_name}] | Md weighed [kg] | true payload [kg] | valve saturated | Δtd | ΔWd | ΔMd |\n|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for (i, v) in r.variants.iter().enumerate() {
        let s = Summary::of(&v.digs);
        let label = if i == r.experiment.baseline { format!("{} (baseline)", v.variant.label) } else { v.variant.label.clone() };
        t += &format!(
            "| {label} | {} | {:.0} % | {} | {} | {} | {} | {:.0} % | {} | {} | {} |\n",
            s.digs,
            100.0 * s.success_rate,
            stat(s.dig_time_s, 1.0, 2),
            stat(s.dig_work, unit, 2),
            stat(s.payload_weighed_kg, 1.0, 0),
            stat(s.payload_true_kg, 1.0, 0),
            100.0 * s.saturation_fraction.mean,
            change(s.dig_time_s, base.dig_time_s),
            change(s.dig_work, base.dig_work),
            change(s.payload_weighed_kg, base.payload_weighed_kg),
        );
    }
    t
}

/// Header of `summary_row`'s one-line summaries (the command line's `run`).
pub const SUMMARY_HEADER: &str = "| policy | success | td s | Wd (sensed units m) | true Wd kJ | Md weighed kg | true kg | valve saturated | failures |\n|---|---|---|---|---|---|---|---|---|";

/// One line summarising a policy's digs: success rate, td, Wd, Md weighed and true
/// (mean ± sd over successful digs), valve saturation, and the failures by outcome.
pub fn summary_row(label: &str, digs: &[DigMetrics], force_scale: f64) -> String {
    let s = Summary::of(digs);
    let (unit, unit_name) = work_unit(force_scale);
    let unit_name = unit_name.split(' ').next().unwrap_or(unit_name);
    let mut failures = std::collections::BTreeMap::<String, usize>::new();
    for d in digs.iter().filter(|d| !d.success()) {
        *failures.entry(d.outcome_label()).or_default() += 1;
    }
    let failures: Vec<String> = failures.into_iter().map(|(k, v)| format!("{v} {k}")).collect();
    format!(
        "| {label} | {:.0} % | {} | {} {unit_name} | {} | {} | {} | {:.0} % | {} |",
        100.0 * s.success_rate,
        stat(s.dig_time_s, 1.0, 2),
        stat(s.dig_work, unit, 1),
        stat(s.dig_work_true_j, 1e3, 1),
        stat(s.payload_weighed_kg, 1.0, 0),
        stat(s.payload_true_kg, 1.0, 0),
        100.0 * s.saturation_fraction.mean,
        if failures.is_empty() { "-".to_string() } else { failures.join(", ") }
    )
}

/// CSV header of per-dig rows.
pub const CSV_HEADER: &str = "variant,seed,outcome,cause,dig_time_s,digging_s,dig_work,payload_weighed_kg,payload_true_kg,saturation_fraction,peak_boom_force,stuck_loops,dig_work_true_j";

/// One CSV row of a dig.
pub fn csv_row(variant: &str, d: &DigMetrics) -> String {
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    format!(
        "{variant},{},{},{},{},{},{},{},{},{},{},{},{}",
        d.seed,
        d.outcome,
        d.cause.map_or(String::new(), |c| c.to_string()),
        opt(d.dig_time_s),
        d.digging_s,
        opt(d.dig_work),
        opt(d.payload_weighed_kg),
        d.payload_true_kg,
        d.saturation_fraction,
        d.peak_boom_force,
        d.stuck_loops,
        opt(d.dig_work_true_j)
    )
}

/// Every dig of the experiment as CSV.
pub fn csv(r: &ExperimentResult) -> String {
    let mut out = format!("{CSV_HEADER}\n");
    for v in &r.variants {
        for d in &v.digs {
            out += &csv_row(&v.variant.label, d);
            out.push('\n');
        }
    }
    out
}
