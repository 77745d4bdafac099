//! The experiment harness: seeded episodes of (plant, policy) through a
//! `Simulator`, one or many, in parallel across threads. Results come back in seed
//! order and do not depend on the thread count: each episode depends only on its seed.

use std::sync::Arc;

use loader_gym_controllers::{DigMetrics, Failure, Outcome, Phase, Policy};
use loader_gym_plant::{Command, PlantParams, Readings};
use serde::Serialize;

use crate::randomisation::Randomisation;
use crate::simulator::Simulator;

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
    /// How each episode's start and plant vary; `None`: the plant's own start and the
    /// study's variability (`Variation::STUDY`).
    pub randomisation: Option<Randomisation>,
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
pub fn run_episode<P: Policy + Clone>(params: &Arc<PlantParams>, policy: &P, seed: u64, opts: &EpisodeOptions) -> Episode {
    let mut sim =
        Simulator::new(params.clone(), policy.clone(), opts.control_period_s, seed).expect("plant parameters are validated before running");
    run_on(&mut sim, seed, opts)
}

/// Runs one episode on an existing simulator (reset to `seed` first).
pub fn run_on<P: Policy>(sim: &mut Simulator<P>, seed: u64, opts: &EpisodeOptions) -> Episode {
    run_watched(sim, seed, opts, |_| {})
}

/// `run_on`, showing `watch` the simulator at every control step, after the policy
/// has acted on it and before the plant moves (and once more at the end).
pub fn run_watched<P: Policy>(sim: &mut Simulator<P>, seed: u64, opts: &EpisodeOptions, mut watch: impl FnMut(&Simulator<P>)) -> Episode {
    match &opts.randomisation {
        Some(r) => {
            let (initial, variation) = r.draw(seed, &sim.plant().params().initial);
            sim.reset_varied(seed, &initial, &variation);
        }
        None => sim.reset(seed),
    }
    let mut trace = Vec::new();
    let mut outcome = Outcome::TimeLimit;
    while sim.time() < opts.time_limit_s {
        let cmd = sim.act();
        let phase = sim.phase();
        watch(sim);
        if opts.record_trace {
            let r = *sim.readings();
            trace.push(TraceRow { time_s: r.time_s, phase, readings: r, command: cmd, payload_true_kg: sim.truth().payload_kg });
        }
        if phase == Phase::Done {
            outcome = Outcome::Success;
            break;
        }
        if let Some(f) = sim.failure() {
            outcome = Outcome::Failed(f);
            break;
        }
        if sim.step(&cmd).is_err() || sim.plant_ended() {
            outcome = Outcome::Failed(Failure::PlantEnded);
            break;
        }
    }
    watch(sim);
    Episode { metrics: sim.metrics(outcome), trace }
}

/// Runs one episode per seed on `threads` threads; results in the order of `seeds`.
pub fn run_batch<P: Policy + Clone>(
    params: &Arc<PlantParams>,
    policy: &P,
    seeds: &[u64],
    threads: usize,
    opts: &EpisodeOptions,
) -> Vec<Episode> {
    let threads = threads.clamp(1, seeds.len().max(1));
    let chunk = seeds.len().div_ceil(threads).max(1);
    let mut out: Vec<Option<Episode>> = vec![None; seeds.len()];
    std::thread::scope(|scope| {
        let chunks: Vec<_> = out.chunks_mut(chunk).zip(seeds.chunks(chunk)).collect();
        for (slots, chunk) in chunks {
            scope.spawn(move || {
                let mut sim = Simulator::new(params.clone(), policy.clone(), opts.control_period_s, chunk[0])
                    .expect("plant parameters are validated before running");
                for (slot, &seed) in slots.iter_mut().zip(chunk) {
                    *slot = Some(run_on(&mut sim, seed, opts));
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
