//! Where a dig-task episode's time goes, in-process, one env on one thread, each
//! step following the ALC's own command (`info.baseline_action`): the reset (which
//! runs the ALC to entry), the agent's ordinary steps, and the final step (the ALC's
//! lift to the weighing pose, the settling and the weighing). For both machines,
//! with the v3 ids' settings (every step at the plant's dt) and the v4 ids' (free-air
//! steps of 4), in alternating rounds. A batch of envs steps its envs on the step
//! pool, so an env's final step or reset is one job of a millisecond beside hundreds
//! of microsecond ones: the episode's ends bound a batch's env-steps per second long
//! before the agent's own steps do.
//! Run: `cargo bench -p loader-gym-server --bench env_parts`.

use std::sync::Arc;
use std::time::Instant;

use loader_gym_server::gym::{Env, GymConfig};
use loader_gym_server::pb::{self, EnvConfig};

mod common;
use common::{median, spread};

/// Alternating rounds, and episodes per round of each setting.
const ROUNDS: usize = 7;
const EPISODES: u32 = 16;

/// Wall time of each part of some episodes [us].
#[derive(Default)]
struct Parts {
    reset: Vec<f64>,
    ordinary: Vec<f64>,
    last: Vec<f64>,
    /// Per episode: the whole episode, and its reset plus final step [us].
    episode: Vec<f64>,
    ends: Vec<f64>,
}

/// `EPISODES` episodes from `first_seed` on.
fn episodes(env: &mut Env, first_seed: u64, parts: &mut Parts) {
    for k in 0..EPISODES as u64 {
        let t = Instant::now();
        let mut action = env.reset(first_seed + k, k as u32).baseline_action;
        let reset = t.elapsed().as_secs_f64() * 1e6;
        parts.reset.push(reset);
        let mut total = reset;
        loop {
            let t = Instant::now();
            let s = std::hint::black_box(env.step(&action));
            let us = t.elapsed().as_secs_f64() * 1e6;
            total += us;
            if s.terminated || s.truncated {
                parts.last.push(us);
                parts.ends.push(reset + us);
                break;
            }
            parts.ordinary.push(us);
            action = s.info.baseline_action;
        }
        parts.episode.push(total);
    }
}

fn main() {
    println!("host load average: {}", std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim());
    println!(
        "one dig-task env in-process, one thread, following the ALC; {ROUNDS} alternating rounds of {EPISODES} episodes of each setting (seeds from 1, the same in both)"
    );
    println!(
        "| machine | settings | agent steps per episode | ordinary step us, median (min-max) | final step us, median (min-max) | reset us, median (min-max) | episode ms, median | reset + final step, share of the episode's wall, median (min-max) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for machine in ["st14", "r520s"] {
        let settings = [("v3", 0u32), ("v4", 4)];
        let mut envs: Vec<Env> = settings
            .iter()
            .map(|&(_, free_air_steps)| {
                let overrides = Some(pb::RevisionOverrides { free_air_steps: Some(free_air_steps), ..Default::default() });
                let cfg = GymConfig::try_from(EnvConfig { machine: machine.into(), revision: 3, overrides, ..Default::default() }).unwrap();
                Env::new(Arc::new(cfg))
            })
            .collect();
        let mut parts: Vec<Parts> = settings.iter().map(|_| Parts::default()).collect();
        let mut per_round: Vec<Vec<f64>> = vec![Vec::new(); settings.len()];
        for round in 0..ROUNDS {
            for (k, env) in envs.iter_mut().enumerate() {
                let before = parts[k].episode.len();
                episodes(env, 1 + (round as u64) * EPISODES as u64, &mut parts[k]);
                per_round[k].push(parts[k].episode[before..].iter().sum::<f64>());
            }
        }
        for (k, (name, _)) in settings.iter().enumerate() {
            let p = &parts[k];
            let share: Vec<f64> = p.ends.iter().zip(&p.episode).map(|(e, t)| e / t).collect();
            println!(
                "| {machine} | {name} | {:.0} | {} | {} | {} | {:.2} | {} |",
                p.ordinary.len() as f64 / p.episode.len() as f64,
                spread(&p.ordinary, 1),
                spread(&p.last, 0),
                spread(&p.reset, 0),
                median(&p.episode) / 1e3,
                spread(&share, 2),
            );
        }
        let ratio: Vec<f64> = per_round[0].iter().zip(&per_round[1]).map(|(v3, v4)| v3 / v4).collect();
        println!("| {machine} | v3 / v4 wall per round, median of per-round ratios (min-max) | | | | | {} | |", spread(&ratio, 2));
    }
}
