//! The field study's R520S comparison (the paper's Table 2) beside the simulation's:
//! digs and failures, td, Wd and Md over all digs and over successful digs.
//!
//! "All digs" in the simulation are the digs that entered the pile: td is the time
//! spent digging (to breakout or to the failure), Wd the work over it, Md the weighed
//! payload, or the true mass in the bucket when no weighing followed. Digs that never
//! reached the entry force count as failed digs and have no td, Wd or Md.

use loader_gym_controllers::{DigMetrics, Stat};

use crate::run::ExperimentResult;

/// One policy's field figures: mean and standard deviation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldRow {
    /// Policy preset (and the variant's label in the R520S experiment).
    pub policy: &'static str,
    /// Digs in the field.
    pub digs: u32,
    /// Failed digs.
    pub failed: u32,
    /// td over all digs [s].
    pub td_all: (f64, f64),
    /// Wd over all digs [N m].
    pub wd_all: (f64, f64),
    /// Md over all digs [kg].
    pub md_all: (f64, f64),
    /// td over successful digs [s].
    pub td_ok: (f64, f64),
    /// Wd over successful digs [N m].
    pub wd_ok: (f64, f64),
    /// Md over successful digs [kg].
    pub md_ok: (f64, f64),
}

/// The paper's Table 2 (R520S on the Queen's limestone pile), mean +- sd.
pub const FIELD_R520S: [FieldRow; 3] = [
    FieldRow {
        policy: "saturated",
        digs: 23,
        failed: 5,
        td_all: (6.5, 12.1),
        wd_all: (24_458.0, 8_495.0),
        md_all: (721.0, 326.0),
        td_ok: (6.2, 12.6),
        wd_ok: (25_658.0, 8_697.0),
        md_ok: (784.0, 254.0),
    },
    FieldRow {
        policy: "case1",
        digs: 21,
        failed: 2,
        td_all: (24.5, 11.3),
        wd_all: (28_145.0, 6_711.0),
        md_all: (719.0, 170.0),
        td_ok: (25.7, 10.1),
        wd_ok: (29_551.0, 1_929.0),
        md_ok: (755.0, 40.0),
    },
    FieldRow {
        policy: "case2",
        digs: 13,
        failed: 2,
        td_all: (8.1, 5.0),
        wd_all: (27_287.0, 14_511.0),
        md_all: (792.0, 335.0),
        td_ok: (9.6, 3.8),
        wd_ok: (32_246.0, 8_766.0),
        md_ok: (924.0, 85.0),
    },
];

/// The simulation's figures of one policy, in the field's layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimRow {
    /// Digs.
    pub digs: usize,
    /// Failed digs.
    pub failed: usize,
    /// td, Wd, Md over the digs that entered the pile.
    pub all: [Stat; 3],
    /// td, Wd, Md over successful digs.
    pub ok: [Stat; 3],
}

impl SimRow {
    /// The figures of some digs (Wd in N m: the R520S's sensed force is physical).
    pub fn of(digs: &[DigMetrics]) -> SimRow {
        let entered: Vec<&DigMetrics> = digs.iter().filter(|d| d.digging_s > 0.0).collect();
        let ok: Vec<&DigMetrics> = digs.iter().filter(|d| d.success()).collect();
        let md = |d: &DigMetrics| d.payload_weighed_kg.unwrap_or(d.payload_true_kg);
        SimRow {
            digs: digs.len(),
            failed: digs.len() - ok.len(),
            all: [
                Stat::of(entered.iter().map(|d| d.dig_time_s.unwrap_or(d.digging_s))),
                Stat::of(entered.iter().map(|d| d.dig_work.unwrap_or(d.digging_work))),
                Stat::of(entered.iter().map(|d| md(d))),
            ],
            ok: [
                Stat::of(ok.iter().filter_map(|d| d.dig_time_s)),
                Stat::of(ok.iter().filter_map(|d| d.dig_work)),
                Stat::of(ok.iter().filter_map(|d| d.payload_weighed_kg)),
            ],
        }
    }
}

fn pm(s: Stat, digits: usize) -> String {
    if s.n == 0 { "-".into() } else { format!("{:.*} ± {:.*}", digits, s.mean, digits, s.sd) }
}

fn pm_field((m, sd): (f64, f64), digits: usize) -> String {
    format!("{m:.digits$} ± {sd:.digits$}")
}

/// The field-vs-simulation table of the R520S policies experiment, if `r` is it.
pub fn field_table(r: &ExperimentResult) -> Option<String> {
    if r.experiment.id != "r520s_policies" {
        return None;
    }
    let rows: Vec<(FieldRow, SimRow)> = FIELD_R520S
        .iter()
        .filter_map(|f| r.variants.iter().find(|v| v.variant.label == f.policy).map(|v| (*f, SimRow::of(&v.digs))))
        .collect();
    let mut t = String::from("| |");
    for (f, _) in &rows {
        t += &format!(" {} field | {} sim |", f.policy, f.policy);
    }
    t += "\n|---|";
    t += &"---|---|".repeat(rows.len());
    t.push('\n');
    let mut line = |name: &str, field: &dyn Fn(&FieldRow) -> String, sim: &dyn Fn(&SimRow) -> String| {
        t += &format!("| {name} |");
        for (f, s) in &rows {
            t += &format!(" {} | {} |", field(f), sim(s));
        }
        t.push('\n');
    };
    line("digs (failed)", &|f| format!("{} ({})", f.digs, f.failed), &|s| format!("{} ({})", s.digs, s.failed));
    line("td [s], all digs", &|f| pm_field(f.td_all, 1), &|s| pm(s.all[0], 1));
    line("Wd [N m], all digs", &|f| pm_field(f.wd_all, 0), &|s| pm(s.all[1], 0));
    line("Md [kg], all digs", &|f| pm_field(f.md_all, 0), &|s| pm(s.all[2], 0));
    line("td [s], successful", &|f| pm_field(f.td_ok, 1), &|s| pm(s.ok[0], 1));
    line("Wd [N m], successful", &|f| pm_field(f.wd_ok, 0), &|s| pm(s.ok[1], 0));
    line("Md [kg], successful", &|f| pm_field(f.md_ok, 0), &|s| pm(s.ok[2], 0));
    Some(t)
}
