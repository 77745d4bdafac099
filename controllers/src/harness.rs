//! The experiment harness: runs seeded episodes of (plant, policy), one or many, in
//! parallel across threads, and measures each dig. Results come back in seed order
//! and do not depend on the thread count: each episode owns its plant and policy
//! state and depends only on its seed.

use std::sync::Arc;

use loader_gym_plant::{Command, Plant, PlantParams, Readings};
use serde::Serialize;

use crate::metrics::{DigMetrics, Outcome, WorkSample, dig_work};
use crate::policy::{Failure, Phase, Policy};

/// One control step of an episode, for plots and reports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceRow {
    /// Time [s].
    pub time_s: f64,
    /// Phase of the cycle.
    pub phase: Phase,
    /// Readings at this step.
    pub readings: Readings,
    /// Command the policy gave.
    pub command: Command,
    /// True payload [kg].
    pub payload_true_kg: f64,
}

/// How to run an episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeOptions {
    /// Control period [s].
    pub control_period_s: f64,
    /// Longest episode [s].
    pub time_limit_s: f64,
    /// Keep the per-step trace.
    pub record_trace: bool,
}

/// A finished episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Episode {
    /// Dig efficiency and outcome.
    pub metrics: DigMetrics,
    /// Per-step trace, when asked for.
    pub trace: Vec<TraceRow>,
}

/// Runs one episode from `seed`.
pub fn run_episode<P: Policy>(params: &Arc<PlantParams>, policy: &P, seed: u64, opts: &EpisodeOptions) -> Episode {
    let mut plant = Plant::from_shared(params.clone(), seed).expect("plant parameters are validated before running");
    run_on(&mut plant, policy, seed, opts)
}

/// Runs one episode on an existing plant (reset to `seed` first).
pub fn run_on<P: Policy>(plant: &mut Plant, policy: &P, seed: u64, opts: &EpisodeOptions) -> Episode {
    plant.reset(seed);
    let mut state = policy.initial_state();
    let mut trace = Vec::new();
    let mut work = Vec::new();
    let (mut dig_steps, mut saturated_steps) = (0u32, 0u32);
    let mut peak: f64 = f64::NEG_INFINITY;
    let (mut entry, mut breakout) = (None, None);
    let mut last_digging = None;
    let mut outcome = Outcome::TimeLimit;
    while plant.time() < opts.time_limit_s {
        let r = *plant.readings();
        let cmd = policy.act(&mut state, &r);
        let phase = policy.phase(&state);
        if phase.is_digging() {
            entry.get_or_insert(r.time_s);
            last_digging = Some(r.time_s);
            dig_steps += 1;
            saturated_steps += policy.saturated(&state) as u32;
            peak = peak.max(r.boom_force);
            work.push(WorkSample {
                hoist_force: r.boom_force,
                curl_force: r.bucket_force,
                hoist_extension: r.boom_extension_m,
                curl_extension: r.bucket_extension_m,
            });
        } else if entry.is_some() && breakout.is_none() && phase == Phase::WeighPose {
            breakout = Some(r.time_s);
            // The breakout sample closes the work integral.
            work.push(WorkSample {
                hoist_force: r.boom_force,
                curl_force: r.bucket_force,
                hoist_extension: r.boom_extension_m,
                curl_extension: r.bucket_extension_m,
            });
        }
        if opts.record_trace {
            trace.push(TraceRow { time_s: r.time_s, phase, readings: r, command: cmd, payload_true_kg: plant.truth().payload_kg });
        }
        if phase == Phase::Done {
            outcome = Outcome::Success;
            break;
        }
        if let Some(f) = policy.failure(&state) {
            outcome = Outcome::Failed(f);
            break;
        }
        if plant.step(&cmd, opts.control_period_s).is_err() || plant.ended().is_some() {
            outcome = Outcome::Failed(Failure::PlantEnded);
            break;
        }
    }
    let reached_breakout = breakout.is_some();
    let metrics = DigMetrics {
        seed,
        outcome,
        dig_time_s: entry.zip(breakout).map(|(a, b)| b - a),
        digging_s: entry.zip(breakout.or(last_digging)).map_or(0.0, |(a, b)| b - a),
        dig_work: reached_breakout.then(|| dig_work(&work)),
        payload_weighed_kg: policy.weighed_payload(&state),
        payload_true_kg: plant.truth().payload_kg,
        saturation_fraction: if dig_steps > 0 { saturated_steps as f64 / dig_steps as f64 } else { 0.0 },
        peak_boom_force: if peak.is_finite() { peak } else { 0.0 },
        stuck_loops: policy.stuck_loops(&state),
    };
    Episode { metrics, trace }
}

/// Runs one episode per seed on `threads` threads; results in the order of `seeds`.
pub fn run_batch<P: Policy>(params: &Arc<PlantParams>, policy: &P, seeds: &[u64], threads: usize, opts: &EpisodeOptions) -> Vec<Episode> {
    let threads = threads.clamp(1, seeds.len().max(1));
    let chunk = seeds.len().div_ceil(threads).max(1);
    let mut out: Vec<Option<Episode>> = vec![None; seeds.len()];
    std::thread::scope(|scope| {
        let chunks: Vec<_> = out.chunks_mut(chunk).zip(seeds.chunks(chunk)).collect();
        for (slots, chunk) in chunks {
            scope.spawn(move || {
                let mut plant = Plant::from_shared(params.clone(), chunk[0]).expect("plant parameters are validated before running");
                for (slot, &seed) in slots.iter_mut().zip(chunk) {
                    *slot = Some(run_on(&mut plant, policy, seed, opts));
                }
            });
        }
    });
    out.into_iter().map(|e| e.expect("every seed ran")).collect()
}

/// Threads to use by default: the machine's available parallelism.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
