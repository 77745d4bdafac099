//! The comparison's statistics: per metric, each side's value and the paired
//! difference (a - b) with 95 % intervals over seeds, and which side is better at
//! that confidence: percentile-bootstrap intervals, and for success rates under
//! protocol v2 Wilson score intervals with Newcombe's paired interval for the
//! difference (`proportion`). Resampling is seeded, so the same digs give the same
//! intervals to the bit. The metrics are the protocol's (`protocol`).

use loader_gym_plant::Rng;

use super::proportion::{newcombe_paired, wilson};
use super::protocol::{BOOTSTRAP_RESAMPLES, CONFIDENCE, Protocol, RESAMPLING_SEED};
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
    /// "a better", "b better", "a higher", "b higher" or "no difference" at 95 %;
    /// "no pairs" when no seed has both sides' values (td, Wd and Md need both to
    /// have succeeded).
    pub fn verdict(&self, a: &str, b: &str) -> String {
        let (hi, lo) = (self.diff.lo > 0.0, self.diff.hi < 0.0);
        if self.n == 0 {
            return "no pairs".into();
        }
        if !(hi || lo) {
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

/// A side's value over some digs.
type Value = Box<dyn Fn(&[&Dig]) -> f64>;

/// A metric over pairs of digs: the per-side value of a set of pairs (a mean, or a
/// ratio of sums), as a function of the pairs' indices.
struct Metric {
    key: &'static str,
    name: String,
    better: Better,
    /// Keep pair i?
    keep: fn(&Dig, &Dig) -> bool,
    /// A side's value over the kept pairs' digs.
    value: Value,
    /// A proportion of successes, with score intervals rather than the bootstrap's.
    proportion: bool,
}

impl Metric {
    fn new(
        key: &'static str,
        name: impl Into<String>,
        better: Better,
        keep: fn(&Dig, &Dig) -> bool,
        value: impl Fn(&[&Dig]) -> f64 + 'static,
    ) -> Self {
        Metric { key, name: name.into(), better, keep, value: Box::new(value), proportion: false }
    }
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

fn weighed(x: &Dig) -> f64 {
    if x.success { x.payload_weighed_kg.unwrap_or(0.0) } else { 0.0 }
}

fn success() -> Metric {
    Metric::new("success", "success [%]", Better::Higher, all, |d| 100.0 * mean(d.iter().map(|x| f64::from(u8::from(x.success)))))
}

/// Both protocols' last metrics: the triple over the seeds where both succeeded, the
/// true payload, and the valve saturation.
fn triple(unit: &'static str) -> Vec<Metric> {
    vec![
        Metric::new("dig_time", "td, both succeeded [s]", Better::Lower, both, |d| mean(d.iter().filter_map(|x| x.dig_time_s))),
        Metric::new("dig_work", format!("Wd, both succeeded [{unit}]"), Better::Lower, both, |d| mean(d.iter().filter_map(|x| x.dig_work))),
        Metric::new("payload_weighed", "Md weighed, both succeeded [kg]", Better::Higher, both, |d| {
            mean(d.iter().filter_map(|x| x.payload_weighed_kg))
        }),
        Metric::new("payload_true", "Md true, both succeeded [kg]", Better::Higher, both, |d| mean(d.iter().map(|x| x.payload_true_kg))),
        Metric::new("saturation", "bucket valve saturated [% of dig]", Better::Neither, all, |d| {
            100.0 * mean(d.iter().map(|x| x.saturation_fraction))
        }),
    ]
}

/// Protocol v1's metrics, in its order (each metric's resampling stream is its index).
fn metrics_v1(unit: &'static str) -> Vec<Metric> {
    let mut m = vec![
        success(),
        Metric::new("payload_all", "Md weighed, failures as 0 [kg]", Better::Higher, all, |d| mean(d.iter().map(|x| weighed(x)))),
        Metric::new("score", "score: payload per dig time, failures counted [t/s]", Better::Higher, all, |d| {
            let pay: f64 = d.iter().map(|x| weighed(x)).sum();
            let time: f64 = d.iter().map(|x| x.digging_s).sum();
            if time > 0.0 { pay / 1000.0 / time } else { f64::NAN }
        }),
    ];
    m.extend(triple(unit));
    m
}

/// The weighed payloads of the successful digs among `d` [kg].
fn loads(d: &[&Dig]) -> Vec<f64> {
    d.iter().filter(|x| x.success).map(|x| weighed(x)).collect()
}

fn sd(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// A ratio of sums over the successful digs, NaN when any lacks the numerator.
fn per_tonne(d: &[&Dig], work: fn(&Dig) -> Option<f64>, scale: f64) -> f64 {
    let ok: Vec<&&Dig> = d.iter().filter(|x| x.success).collect();
    let w: Option<f64> = ok.iter().map(|x| work(x)).sum();
    let t: f64 = ok.iter().map(|x| weighed(x)).sum::<f64>() / 1000.0;
    match w {
        Some(w) if t > 0.0 => w / scale / t,
        _ => f64::NAN,
    }
}

/// Protocol v2's metrics: productivity first, then what a mine schedules by.
fn metrics_v2(unit: &'static str, cycle: super::protocol::Cycle, rated_kg: f64) -> Vec<Metric> {
    let (overhead, reapproach) = (cycle.overhead_s, cycle.reapproach_s);
    let mut m = vec![
        Metric::new(
            "productivity",
            format!("productivity: payload over dig time + {overhead:.0} s cycle per attempt (+ {reapproach:.0} s per failure) [t/h]"),
            Better::Higher,
            all,
            move |d| {
                let pay: f64 = d.iter().map(|x| weighed(x)).sum();
                let time: f64 = d.iter().map(|x| x.digging_s + overhead + if x.success { 0.0 } else { reapproach }).sum();
                if time > 0.0 { pay / 1000.0 / time * 3600.0 } else { f64::NAN }
            },
        ),
        Metric { proportion: true, ..success() },
        Metric::new(
            "fill_factor",
            format!("fill factor: Md over the rated {rated_kg:.0} kg, successes [-]"),
            Better::Higher,
            all,
            move |d| mean(loads(d).into_iter().map(|m| m / rated_kg)),
        ),
        Metric::new("payload_sd", "Md sd, successes [kg]", Better::Lower, all, |d| sd(&loads(d))),
        Metric::new("payload_cv", "Md coefficient of variation, successes [%]", Better::Lower, all, |d| {
            let v = loads(d);
            100.0 * sd(&v) / mean(v.iter().copied())
        }),
        Metric::new("work_per_tonne", format!("Wd per tonne, successes [{unit}/t]"), Better::Lower, all, |d| {
            per_tonne(d, |x| x.dig_work, 1.0)
        }),
        Metric::new("work_per_tonne_true", "physical work per tonne, successes [kJ/t]", Better::Lower, all, |d| {
            per_tonne(d, |x| x.dig_work_true_j, 1e3)
        }),
        Metric::new("wheel_slip", "wheel slip, digs that entered [% of dig]", Better::Lower, all, |d| {
            100.0 * mean(d.iter().filter_map(|x| x.wheel_slip_fraction))
        }),
    ];
    m.extend(triple(unit));
    m
}

fn metrics(work_unit: (f64, &'static str), protocol: &Protocol) -> Vec<Metric> {
    match *protocol {
        Protocol::V1 => metrics_v1(work_unit.1),
        Protocol::V2 { cycle, rated_payload_kg } => metrics_v2(work_unit.1, cycle, rated_payload_kg),
    }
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

/// Compares `a` with `b` (same seeds, in order) on every metric of `protocol`.
/// `work_unit` scales Wd into the machine's unit (kJ, or MJ of vehicle units).
pub fn compare(a: &Side, b: &Side, work_unit: (f64, &'static str), protocol: &Protocol) -> Vec<MetricRow> {
    let scaled =
        |s: &Side| -> Vec<Dig> { s.digs.iter().map(|d| Dig { dig_work: d.dig_work.map(|w| w / work_unit.0), ..d.clone() }).collect() };
    let (da, db) = (scaled(a), scaled(b));
    metrics(work_unit, protocol)
        .into_iter()
        .enumerate()
        .map(|(k, m)| {
            let pairs: Vec<usize> = (0..da.len()).filter(|&i| (m.keep)(&da[i], &db[i])).collect();
            let value = |side: &[Dig], idx: &[usize]| (m.value)(&idx.iter().map(|&i| &side[i]).collect::<Vec<_>>());
            let (va, vb) = (value(&da, &pairs), value(&db, &pairs));
            if m.proportion {
                let ok = |d: &[Dig]| pairs.iter().map(|&i| d[i].success).collect::<Vec<bool>>();
                let (sa, sb) = (ok(&da), ok(&db));
                let pct = |(lo, hi): (f64, f64)| (100.0 * lo, 100.0 * hi);
                let side = |s: &[bool], v: f64| {
                    let (lo, hi) = pct(wilson(s.iter().filter(|&&x| x).count(), s.len()));
                    Estimate { value: v, lo, hi }
                };
                let (lo, hi) = pct(newcombe_paired(&sa, &sb));
                return MetricRow {
                    key: m.key,
                    name: m.name,
                    better: m.better,
                    n: pairs.len(),
                    a: side(&sa, va),
                    b: side(&sb, vb),
                    diff: Estimate { value: va - vb, lo, hi },
                };
            }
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
