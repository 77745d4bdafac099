//! The plant's real-time factor under the ALC: simulated seconds per wall-clock second
//! of whole episodes (entry pose, approach, dig, lift, weighing), one thread, for each
//! machine at its default `dt_s` with the study's first policy, every physics step
//! and free-air steps of 4, and the supply's pressure found by the bracketed search
//! and by Newton's method; for the R520S also the 4 ms step with free-air steps of
//! 2. The variants run in alternating rounds; the median and range over rounds, and
//! each speed-up (Newton's over the bracketed search, 4 ms over 2 ms) as the median of per-round ratios of wall
//! time per simulated second. Unlike the plant's `realtime` bench, whose scripted
//! R520S dig stalls in the pile with its boom over the relief, these are the digs a
//! controller makes. Each row also gives the steps the plant takes whole per simulated
//! second (a free-air step spanning several counted once; steps at rest apart) and
//! the wall time per such step, controller and steps at rest included, whose
//! product is the wall time per simulated second. The last row of each machine turns
//! on the mechanisms built for the next revision (the pile's jams, the swept intake,
//! portable math) on its fastest variant, its speed-up over that variant. Run:
//! `cargo bench -p loader-gym-episode --bench alc_realtime` (pin it with
//! `taskset -c 1` on a shared host).

use std::sync::Arc;
use std::time::Instant;

use loader_gym_controllers::{Alc, alc_preset, policies_for};
use loader_gym_episode::{EpisodeOptions, Simulator, run_on};
use loader_gym_plant::{Intake, MathLib, PlantParams, PressureSolve, jam_preset, machine_preset, pile_preset};

const ROUNDS: usize = 7;
const EPISODES: u64 = 50;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn range(v: &[f64]) -> (f64, f64) {
    (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

/// Seeds 1..=EPISODES on one simulator: simulated seconds, wall seconds and the
/// steps the plant took whole.
fn run(sim: &mut Simulator<Alc>, opts: &EpisodeOptions) -> (f64, f64, u64) {
    let t0 = Instant::now();
    let (mut simulated, mut whole) = (0.0, 0);
    for seed in 1..=EPISODES {
        std::hint::black_box(run_on(sim, seed, opts));
        simulated += sim.time();
        whole += sim.plant().whole_steps();
    }
    (simulated, t0.elapsed().as_secs_f64(), whole)
}

fn main() {
    println!("real-time factor of whole ALC episodes, {EPISODES} seeds a run, {ROUNDS} alternating rounds, one thread");
    println!(
        "| machine | policy | dt ms | free-air steps | pressure search | next revision's mechanisms | simulated s a run | wall ms, median (min-max) | real-time factor, median (min-max) | speed-up, median of per-round ratios (min-max) | steps taken whole per simulated s | wall ns per step taken whole, median |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (machine, pile) in [("r520s", "queens_limestone"), ("st14", "drift165_granite")] {
        let m = machine_preset(machine).unwrap();
        let policy = policies_for(&m)[0];
        let p = alc_preset(&m, policy).unwrap();
        let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: false, randomisation: None };
        let base = PlantParams::new(m.clone(), pile_preset(pile).unwrap());
        // (dt, free-air steps, search, the variant its speed-up is over): each search
        // at each free-air setting, Newton's over the bracketed; for the R520S also
        // the 4 ms step with free-air steps of 2, over 2 ms with 4.
        let mut variants: Vec<(f64, usize, PressureSolve, Option<usize>, bool)> = Vec::new();
        for k in [1, 4] {
            variants.push((base.dt_s, k, PressureSolve::Bracketed, None, false));
            variants.push((base.dt_s, k, PressureSolve::Newton, Some(variants.len() - 1), false));
        }
        if machine == "r520s" {
            variants.push((0.004, 2, PressureSolve::Newton, Some(variants.len() - 1), false));
        }
        let (dt_s, k, s, _, _) = variants[variants.len() - 1];
        variants.push((dt_s, k, s, Some(variants.len() - 1), true));
        let mut sims: Vec<Simulator<Alc>> = variants
            .iter()
            .map(|&(dt_s, k, s, _, next)| {
                let mut pp = PlantParams { dt_s, free_air_steps: k, pressure_solve: s, ..base.clone() };
                if next {
                    pp.pile.jam = jam_preset(pile);
                    pp.pile.intake = Intake::Sweep;
                    pp.math = MathLib::Portable;
                }
                Simulator::new(Arc::new(pp), Alc::new(p.clone()), p.control_period_s, 1).unwrap()
            })
            .collect();
        let mut walls = vec![Vec::new(); variants.len()];
        let mut simulated = vec![0.0; variants.len()];
        let mut whole = vec![0; variants.len()];
        for _ in 0..ROUNDS {
            for (i, sim) in sims.iter_mut().enumerate() {
                let (s, w, n) = run(sim, &opts);
                simulated[i] = s;
                whole[i] = n;
                walls[i].push(w);
            }
        }
        for (i, &(dt_s, k, solve, over, next)) in variants.iter().enumerate() {
            // Per simulated second: the variants' runs simulate slightly different times.
            let per_s = |j: usize| walls[j].iter().map(|w| w / simulated[j]).collect::<Vec<f64>>();
            let factors: Vec<f64> = per_s(i).iter().map(|w| 1.0 / w).collect();
            let wall = median(walls[i].clone());
            let (wlo, whi) = range(&walls[i]);
            let (flo, fhi) = range(&factors);
            let speedup = match over {
                Some(j) => {
                    let ratios: Vec<f64> = per_s(j).iter().zip(per_s(i)).map(|(b, n)| b / n).collect();
                    let (lo, hi) = range(&ratios);
                    let (dt_j, k_j, s_j, _, next_j) = variants[j];
                    let mechanisms = if next_j { ", next" } else { "" };
                    format!("{:.2} ({lo:.2}-{hi:.2}) over {} ms, {k_j}, {s_j:?}{mechanisms}", median(ratios), dt_j * 1e3)
                }
                None => "-".into(),
            };
            println!(
                "| {machine} | {policy} | {} | {k} | {solve:?} | {} | {:.0} | {:.1} ({:.1}-{:.1}) | {:.0}x ({flo:.0}-{fhi:.0}) | {speedup} | {:.0} | {:.0} |",
                dt_s * 1e3,
                if next { "on" } else { "off" },
                simulated[i],
                wall * 1e3,
                wlo * 1e3,
                whi * 1e3,
                median(factors),
                whole[i] as f64 / simulated[i],
                wall * 1e9 / whole[i] as f64,
            );
        }
    }
}
