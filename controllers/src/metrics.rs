//! Dig efficiency, as the field study defines it: the point d = (td, Wd, Md).
//!
//! - td: from entry (entry force reached) to breakout (bucket past the breakout extension);
//! - Wd: actuator work over the same span by the trapezoid rule over the n samples of
//!   hoist force Fh, curl force Fc and their extensions dh, dc:
//!   `Wd = 1/2 sum_{i=1}^{n-1} [(Fh_i + Fh_{i+1}) |dh_i - dh_{i+1}| + (Fc_i + Fc_{i+1}) |dc_i - dc_{i+1}|]`
//!   (sensed forces, so in vehicle units on the ST14);
//! - Md: payload weighed in the weighing pose with the machine's calibration; the
//!   simulator's true mass is reported beside it.

use serde::Serialize;

use crate::policy::Failure;

/// One sample of what the work integral needs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WorkSample {
    /// Hoist (boom) force [sensed units].
    pub hoist_force: f64,
    /// Curl (bucket) force [sensed units].
    pub curl_force: f64,
    /// Hoist extension [m].
    pub hoist_extension: f64,
    /// Curl extension [m].
    pub curl_extension: f64,
}

/// The unit Wd is reported in: kJ on a machine whose sensed force is physical,
/// MJ of vehicle units otherwise (the ST14). Returns (divisor, name).
pub fn work_unit(force_scale: f64) -> (f64, &'static str) {
    if force_scale == 1.0 { (1e3, "kJ") } else { (1e6, "MJ (vehicle units)") }
}

/// Wd by the paper's trapezoid rule [sensed units * m].
pub fn dig_work(samples: &[WorkSample]) -> f64 {
    samples
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            0.5 * ((a.hoist_force + b.hoist_force) * (a.hoist_extension - b.hoist_extension).abs()
                + (a.curl_force + b.curl_force) * (a.curl_extension - b.curl_extension).abs())
        })
        .sum()
}

/// The physical mechanism behind a failed dig, as a simulator can tell from its
/// ground truth (the controller itself knows only its `Failure`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Cause {
    /// The bucket pressed on the floor on the way in, unloading the front axle.
    FloorStrike,
    /// The bucket rode on material spilled in front of the toe.
    Spillage,
    /// The boom force fell short without the floor's help: too little thrust, or
    /// the bucket too high.
    ShortThrust,
    /// The bucket stalled with its cylinder (or the boom's) at a relief.
    ReliefStall,
    /// The bucket stalled against an oversize fragment.
    Oversize,
    /// The dig law asked for no curl (its demand under a tenth of full scale most of
    /// the last seconds): the admittance error driven to zero.
    LawStall,
    /// The bucket stood still while the law asked it to curl, below every relief and
    /// clear of oversize: held by the pile against what the valve's opening passes.
    Held,
    /// The dig outlasted its time limit.
    Timeout,
    /// The boom could not lift the load to the weighing pose.
    LiftCapacity,
    /// The plant ended the episode (non-finite or diverged state).
    PlantEnded,
}

impl std::fmt::Display for Cause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Cause::FloorStrike => "bucket struck the floor",
            Cause::Spillage => "spillage before entry",
            Cause::ShortThrust => "too little thrust",
            Cause::ReliefStall => "stalled at the relief",
            Cause::Oversize => "oversize fragment",
            Cause::LawStall => "admittance error driven to zero",
            Cause::Held => "held below the relief under the law's demand",
            Cause::Timeout => "timeout",
            Cause::LiftCapacity => "lift capacity",
            Cause::PlantEnded => "plant ended",
        })
    }
}

/// How a dig ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Outcome {
    /// Weighed a load.
    Success,
    /// Failed, with the reason.
    Failed(Failure),
    /// The episode's time limit came first.
    TimeLimit,
}

/// One dig's efficiency and outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DigMetrics {
    /// Seed of the episode.
    pub seed: u64,
    /// How it ended.
    pub outcome: Outcome,
    /// td [s], when the dig reached breakout.
    pub dig_time_s: Option<f64>,
    /// Time spent digging, from entry to breakout or to the dig's failure [s].
    pub digging_s: f64,
    /// Wd [sensed units * m], when the dig reached breakout.
    pub dig_work: Option<f64>,
    /// Work from entry to breakout or to the dig's failure [sensed units * m].
    pub digging_work: f64,
    /// The physical actuator work over td, from the simulator's true forces and rod
    /// velocities at every physics step [J], when the dig reached breakout.
    pub dig_work_true_j: Option<f64>,
    /// Md, weighed [kg], when weighing finished.
    pub payload_weighed_kg: Option<f64>,
    /// True mass in the bucket at the end [kg].
    pub payload_true_kg: f64,
    /// The bucket's contents at the end over what it holds at its pitch then [-]:
    /// 1 when the geometry (or the cap), not the dig, set the payload.
    pub fill_fraction: f64,
    /// Fraction of digging time the bucket valve command was saturated [-].
    pub saturation_fraction: f64,
    /// Fraction of digging time the tyres slipped [-], when the dig started.
    pub wheel_slip_fraction: Option<f64>,
    /// Peak sensed boom force while digging [sensed units].
    pub peak_boom_force: f64,
    /// Stuck-handling loops used.
    pub stuck_loops: u32,
    /// The physical mechanism of a failure, when known.
    pub cause: Option<Cause>,
}

impl std::fmt::Display for Outcome {
    /// "success", the failure's words, or "time limit" (as in tables and CSV).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Outcome::Success => f.write_str("success"),
            Outcome::Failed(failure) => write!(f, "{failure}"),
            Outcome::TimeLimit => f.write_str("time limit"),
        }
    }
}

impl DigMetrics {
    /// True for a weighed load.
    pub fn success(&self) -> bool {
        self.outcome == Outcome::Success
    }

    /// The outcome with its mechanism: "dig stalled (oversize fragment)".
    pub fn outcome_label(&self) -> String {
        match self.cause {
            Some(c) if !self.success() => format!("{} ({c})", self.outcome),
            _ => self.outcome.to_string(),
        }
    }
}

/// Mean and standard deviation (sample, n - 1) of some values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for fewer than two values).
    pub sd: f64,
    /// Number of values.
    pub n: usize,
}

impl Stat {
    /// Statistics of `values`.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Stat {
        let v: Vec<f64> = values.into_iter().collect();
        let n = v.len();
        if n == 0 {
            return Stat { mean: f64::NAN, sd: f64::NAN, n };
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let sd = if n > 1 { (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt() } else { 0.0 };
        Stat { mean, sd, n }
    }
}

/// Summary over a batch of digs: td, Wd, Md over successful digs; success rate and
/// saturation over all digs that entered the pile.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Digs in the batch.
    pub digs: usize,
    /// Fraction that weighed a load.
    pub success_rate: f64,
    /// td over successful digs [s].
    pub dig_time_s: Stat,
    /// Wd over successful digs.
    pub dig_work: Stat,
    /// The physical work over td, over successful digs [J].
    pub dig_work_true_j: Stat,
    /// Md (weighed) over successful digs [kg].
    pub payload_weighed_kg: Stat,
    /// True payload over successful digs [kg].
    pub payload_true_kg: Stat,
    /// Saturation fraction over all digs.
    pub saturation_fraction: Stat,
}

impl Summary {
    /// Summarises a batch.
    pub fn of(digs: &[DigMetrics]) -> Summary {
        let ok: Vec<&DigMetrics> = digs.iter().filter(|d| d.success()).collect();
        Summary {
            digs: digs.len(),
            success_rate: if digs.is_empty() { f64::NAN } else { ok.len() as f64 / digs.len() as f64 },
            dig_time_s: Stat::of(ok.iter().filter_map(|d| d.dig_time_s)),
            dig_work: Stat::of(ok.iter().filter_map(|d| d.dig_work)),
            dig_work_true_j: Stat::of(ok.iter().filter_map(|d| d.dig_work_true_j)),
            payload_weighed_kg: Stat::of(ok.iter().filter_map(|d| d.payload_weighed_kg)),
            payload_true_kg: Stat::of(ok.iter().map(|d| d.payload_true_kg)),
            saturation_fraction: Stat::of(digs.iter().map(|d| d.saturation_fraction)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn work_of_a_synthetic_trace_matches_the_hand_computation() {
        // Hoist force 100 -> 200 over 0.1 m, curl force 50 constant over 0.2 m, then back.
        let s = [
            WorkSample { hoist_force: 100.0, curl_force: 50.0, hoist_extension: 0.0, curl_extension: 0.0 },
            WorkSample { hoist_force: 200.0, curl_force: 50.0, hoist_extension: 0.1, curl_extension: 0.2 },
            WorkSample { hoist_force: 200.0, curl_force: 50.0, hoist_extension: 0.05, curl_extension: 0.2 },
        ];
        // (100+200)*0.1/2 + (50+50)*0.2/2 = 15 + 10; then (200+200)*0.05/2 = 10 (absolute value).
        assert!((dig_work(&s) - 35.0).abs() < 1e-12);
        assert_eq!(dig_work(&s[..1]), 0.0);
    }

    #[test]
    fn stats_use_the_sample_standard_deviation() {
        let s = Stat::of([1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.mean, 2.5);
        assert!((s.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }
}
