//! One dig's bookkeeping, for every way of running one: entry, breakout, the work
//! samples of Wd, valve saturation and the peak boom force, recorded from what a
//! controller sees (its phase and the sensor readings) once per control step.
//!
//! Entry is the first step in a digging phase; breakout the first step in the
//! weighing pose after it. Work samples run from the entry reading to the end of the
//! dig (the breakout reading closes Wd; a failed dig's last reading ends it), so a
//! per-step increment is also there for rewards. Beside the sensed Wd it keeps the
//! physical work over the same span from the plant's truth (`Truth::actuator_work_j`,
//! integrated every physics step), so a report can tell work from sensor noise.

use loader_gym_controllers::{DigMetrics, Outcome, Phase, WorkSample, dig_work};
use loader_gym_plant::{Readings, Truth};

/// The dig so far.
#[derive(Debug, Clone, PartialEq)]
pub struct DigRecorder {
    entry: Option<f64>,
    breakout: Option<f64>,
    last_digging: Option<f64>,
    dig_steps: u32,
    saturated_steps: u32,
    peak: f64,
    last_sample: Option<WorkSample>,
    work: f64,
    /// The plant's cumulative true actuator work at entry and at the last sample [J].
    true_work_entry: Option<f64>,
    true_work_last: f64,
    /// Digging steps with the tyres slipping.
    slipping_steps: u32,
}

impl Default for DigRecorder {
    fn default() -> Self {
        DigRecorder {
            entry: None,
            breakout: None,
            last_digging: None,
            dig_steps: 0,
            saturated_steps: 0,
            peak: f64::NEG_INFINITY,
            last_sample: None,
            // The neutral element of a float sum (as `Iterator::sum` starts), so Wd is
            // the same sum whichever way it is added up.
            work: -0.0,
            true_work_entry: None,
            true_work_last: 0.0,
            slipping_steps: 0,
        }
    }
}

fn sample(r: &Readings) -> WorkSample {
    WorkSample {
        hoist_force: r.boom_force,
        curl_force: r.bucket_force,
        hoist_extension: r.boom_extension_m,
        curl_extension: r.bucket_extension_m,
    }
}

impl DigRecorder {
    /// Records one control step: the readings the controller acted on, the plant's
    /// truth then (its cumulative actuator work and wheel slip), the phase it is in
    /// after acting, and whether its bucket command was saturated. Returns the work
    /// since the previous sample, when this step took a sample after another.
    pub fn record(&mut self, phase: Phase, r: &Readings, truth: &Truth, saturated: bool) -> Option<f64> {
        let true_work_j = truth.actuator_work_j;
        if phase.is_digging() {
            self.slipping_steps += truth.wheel_slip as u32;
            self.entry.get_or_insert(r.time_s);
            self.true_work_entry.get_or_insert(true_work_j);
            self.true_work_last = true_work_j;
            self.last_digging = Some(r.time_s);
            self.dig_steps += 1;
            self.saturated_steps += saturated as u32;
            self.peak = self.peak.max(r.boom_force);
            return self.sample(r);
        }
        if self.entry.is_some() && self.breakout.is_none() {
            if phase == Phase::WeighPose {
                // The breakout sample closes the work integral.
                self.breakout = Some(r.time_s);
                self.true_work_last = true_work_j;
                return self.sample(r);
            }
            if phase == Phase::Failed {
                // The dig ended without breakout; the work up to here still counts.
                return self.sample(r);
            }
        }
        None
    }

    fn sample(&mut self, r: &Readings) -> Option<f64> {
        let now = sample(r);
        let dw = self.last_sample.map(|prev| dig_work(&[prev, now]));
        if let Some(dw) = dw {
            self.work += dw;
        }
        self.last_sample = Some(now);
        dw
    }

    /// Time of entry, once the dig has started [s].
    pub fn entry_time(&self) -> Option<f64> {
        self.entry
    }

    /// Time of breakout, once reached [s].
    pub fn breakout_time(&self) -> Option<f64> {
        self.breakout
    }

    /// Wd so far [sensed units * m].
    pub fn work(&self) -> f64 {
        self.work
    }

    /// The physical work over td [J], once the dig reached breakout.
    pub fn true_work(&self) -> Option<f64> {
        self.breakout.and(self.true_work_entry).map(|w0| self.true_work_last - w0)
    }

    /// Fraction of the digging steps so far with the tyres slipping [-], once the
    /// dig has started.
    pub fn wheel_slip_fraction(&self) -> Option<f64> {
        (self.dig_steps > 0).then(|| self.slipping_steps as f64 / self.dig_steps as f64)
    }

    /// The dig's metrics, with what only the end of the episode knows (the plant's
    /// truth gives the true payload and how full the bucket is).
    pub fn metrics(&self, seed: u64, outcome: Outcome, payload_weighed_kg: Option<f64>, truth: &Truth, stuck_loops: u32) -> DigMetrics {
        DigMetrics {
            seed,
            outcome,
            dig_time_s: self.entry.zip(self.breakout).map(|(a, b)| b - a),
            digging_s: self.entry.zip(self.breakout.or(self.last_digging)).map_or(0.0, |(a, b)| b - a),
            dig_work: self.breakout.is_some().then_some(self.work),
            dig_work_true_j: self.true_work(),
            digging_work: if self.entry.is_some() { self.work + 0.0 } else { 0.0 },
            payload_weighed_kg,
            payload_true_kg: truth.payload_kg,
            fill_fraction: if truth.capacity_m3 > 0.0 { truth.payload_m3 / truth.capacity_m3 } else { 0.0 },
            saturation_fraction: if self.dig_steps > 0 { self.saturated_steps as f64 / self.dig_steps as f64 } else { 0.0 },
            wheel_slip_fraction: self.wheel_slip_fraction(),
            peak_boom_force: if self.peak.is_finite() { self.peak } else { 0.0 },
            stuck_loops,
            cause: None,
        }
    }
}
