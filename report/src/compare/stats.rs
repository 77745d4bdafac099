//! The comparison's statistics: per metric, each side's mean and the paired
//! difference (a - b) with 95 % percentile-bootstrap intervals over seeds, and which
//! side is better at that confidence. Resampling is seeded, so the same digs give
//! the same intervals to the bit.

use loader_gym_plant::Rng;

use super::protocol::{BOOTSTRAP_RESAMPLES, CONFIDENCE, RESAMPLING_SEED};
use super::rows::{Dig, Side};

/// Which way a metric is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Better {
    /// Higher is better.
    Higher,
    /// Lower is better.
    Lower,
    /// Neither (reported, not judged).
    Neither,
}

/// A point estimate and its interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The estimate on the digs themselves.
    pub value: f64,
    /// Lower end of the 95 % interval.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// One metric compared.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricRow {
    /// Machine-readable name.
    pub key: &'static str,
    /// What it is, with its unit.
    pub name: String,
    /// Which way is better.
    pub better: Better,
    /// Seeds it is computed over.
    pub n: usize,
    /// Side a.
    pub a: Estimate,
    /// Side b.
    pub b: Estimate,
    /// a - b, paired.
    pub diff: Estimate,
}

impl MetricRow {
    /// "a better", "b better", "a higher", "b higher" or "no difference" at 95 %.
    pub fn verdict(&self, a: &str, b: &str) -> String {
        let (hi, lo) = (self.diff.lo > 0.0, self.diff.hi < 0.0);
        if self.n == 0 || !(hi || lo) {
            return "no difference at 95 %".into();
        }
        let higher = if hi { a } else { b };
        let lower = if hi { b } else { a };
        match self.better {
            Better::Higher => format!("{higher} better (higher)"),
            Better::Lower => format!("{lower} better (lower)"),
            Better::Neither => format!("{higher} higher"),
        }
    }
}

/// A metric over pairs of digs: the per-side value of a set of pairs (a mean, or a
/// ratio of sums), as a function of the pairs' indices.
struct Metric {
    key: &'static str,
    name: String,
    better: Better,
    /// Keep pair i?
    keep: fn(&Dig, &Dig) -> bool,
    /// A side's value over the kept pairs' digs.
    value: fn(&[&Dig]) -> f64,
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

fn both(a: &Dig, b: &Dig) -> bool {
    a.success && b.success
}

fn all(_: &Dig, _: &Dig) -> bool {
    true
}

fn metrics(work_unit: (f64, &'static str)) -> Vec<Metric> {
    let unit = work_unit.1;
    vec![
        Metric {
            key: "success",
            name: "success [%]".into(),
            better: Better::Higher,
            keep: all,
            value: |d| 100.0 * mean(d.iter().map(|x| f64::from(u8::from(x.success)))),
        },
        Metric {
            key: "payload_all",
            name: "Md weighed, failures as 0 [kg]".into(),
            better: Better::Higher,
            keep: all,
            value: |d| mean(d.iter().map(|x| if x.success { x.payload_weighed_kg.unwrap_or(0.0) } else { 0.0 })),
        },
        Metric {
            key: "score",
            name: "score: payload per dig time, failures counted [t/s]".into(),
            better: Better::Higher,
            keep: all,
            value: |d| {
                let pay: f64 = d.iter().map(|x| if x.success { x.payload_weighed_kg.unwrap_or(0.0) } else { 0.0 }).sum();
                let time: f64 = d.iter().map(|x| x.digging_s).sum();
                if time > 0.0 { pay / 1000.0 / time } else { f64::NAN }
            },
        },
        Metric {
            key: "dig_time",
            name: "td, both succeeded [s]".into(),
            better: Better::Lower,
            keep: both,
            value: |d| mean(d.iter().filter_map(|x| x.dig_time_s)),
        },
        Metric {
            key: "dig_work",
            name: format!("Wd, both succeeded [{unit}]"),
            better: Better::Lower,
            keep: both,
            value: |d| mean(d.iter().filter_map(|x| x.dig_work)),
        },
        Metric {
            key: "payload_weighed",
            name: "Md weighed, both succeeded [kg]".into(),
            better: Better::Higher,
            keep: both,
            value: |d| mean(d.iter().filter_map(|x| x.payload_weighed_kg)),
        },
        Metric {
            key: "payload_true",
            name: "Md true, both succeeded [kg]".into(),
            better: Better::Higher,
            keep: both,
            value: |d| mean(d.iter().map(|x| x.payload_true_kg)),
        },
        Metric {
            key: "saturation",
            name: "bucket valve saturated [% of dig]".into(),
            better: Better::Neither,
            keep: all,
            value: |d| 100.0 * mean(d.iter().map(|x| x.saturation_fraction)),
        },
    ]
}

fn interval(mut v: Vec<f64>) -> (f64, f64) {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    let tail = (1.0 - CONFIDENCE) / 2.0;
    (q(tail), q(1.0 - tail))
}

/// Compares `a` with `b` (same seeds, in order) on every metric. `work_unit` scales
/// Wd into the machine's unit (kJ, or MJ of vehicle units).
pub fn compare(a: &Side, b: &Side, work_unit: (f64, &'static str)) -> Vec<MetricRow> {
    let scaled =
        |s: &Side| -> Vec<Dig> { s.digs.iter().map(|d| Dig { dig_work: d.dig_work.map(|w| w / work_unit.0), ..d.clone() }).collect() };
    let (da, db) = (scaled(a), scaled(b));
    metrics(work_unit)
        .into_iter()
        .enumerate()
        .map(|(k, m)| {
            let pairs: Vec<usize> = (0..da.len()).filter(|&i| (m.keep)(&da[i], &db[i])).collect();
            let value = |side: &[Dig], idx: &[usize]| (m.value)(&idx.iter().map(|&i| &side[i]).collect::<Vec<_>>());
            let (va, vb) = (value(&da, &pairs), value(&db, &pairs));
            // One resampling stream per metric, so adding a metric changes no other.
            let mut rng = Rng::stream(RESAMPLING_SEED, k as u64);
            let mut ra = Vec::with_capacity(BOOTSTRAP_RESAMPLES);
            let mut rb = Vec::with_capacity(BOOTSTRAP_RESAMPLES);
            let mut rd = Vec::with_capacity(BOOTSTRAP_RESAMPLES);
            if !pairs.is_empty() {
                let mut idx = vec![0usize; pairs.len()];
                for _ in 0..BOOTSTRAP_RESAMPLES {
                    for slot in idx.iter_mut() {
                        *slot = pairs[(rng.next_u64() % pairs.len() as u64) as usize];
                    }
                    let (x, y) = (value(&da, &idx), value(&db, &idx));
                    ra.push(x);
                    rb.push(y);
                    rd.push(x - y);
                }
            }
            let est = |v: f64, r: Vec<f64>| {
                let (lo, hi) = interval(r);
                Estimate { value: v, lo, hi }
            };
            MetricRow { key: m.key, name: m.name, better: m.better, n: pairs.len(), a: est(va, ra), b: est(vb, rb), diff: est(va - vb, rd) }
        })
        .collect()
}

/// Digs per outcome ("success", each failure with its mechanism), in order of count.
pub fn outcomes(s: &Side) -> Vec<(String, usize)> {
    let mut counts: Vec<(String, usize)> = Vec::new();
    for d in &s.digs {
        match counts.iter_mut().find(|(o, _)| *o == d.outcome) {
            Some((_, n)) => *n += 1,
            None => counts.push((d.outcome.clone(), 1)),
        }
    }
    counts.sort_by(|x, y| y.1.cmp(&x.1).then(x.0.cmp(&y.0)));
    counts
}
