//! The evidence for `PlantParams::pressure_solve`: the ALC's dig metrics and the
//! wall time of whole episodes with the supply's pressure found by the bracketed
//! search and by Newton's method, same seeds, with free-air steps of `K` (1: every
//! step at the machine's `dt_s`). The metrics to more
//! digits than the study's, so that differences at the solver's tolerance show.
//! `cargo run --release -p loader-gym-episode --example pressure_solve -- r520s queens_limestone 64 4`
use std::sync::Arc;
use std::time::Instant;

use loader_gym_controllers::*;
use loader_gym_episode::*;
use loader_gym_plant::{PlantParams, PressureSolve, machine_preset, pile_preset};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let usage = "usage: pressure_solve MACHINE PILE SEEDS K";
    let (machine, pile) = (a.get(1).expect(usage), a.get(2).expect(usage));
    let seeds: u64 = a.get(3).and_then(|s| s.parse().ok()).expect(usage);
    let k: usize = a.get(4).and_then(|s| s.parse().ok()).expect(usage);
    let m = machine_preset(machine).expect("a machine preset");
    let base = PlantParams { free_air_steps: k, ..PlantParams::new(m.clone(), pile_preset(pile).expect("a pile preset")) };
    println!("{machine} on {pile}, seeds 1-{seeds}, free-air steps of {k}: the bracketed pressure search and Newton's");
    println!("| policy | search | success | td s | Wd | Md kg | wall s (one thread) |");
    println!("|---|---|---|---|---|---|---|");
    for &policy in policies_for(&m) {
        let p = alc_preset(&m, policy).expect("the machine's policies have presets");
        let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: false, randomisation: None };
        let seeds: Vec<u64> = (1..=seeds).collect();
        for solve in [PressureSolve::Bracketed, PressureSolve::Newton] {
            let pp = PlantParams { pressure_solve: solve, ..base.clone() };
            let t0 = Instant::now();
            let eps = run_batch(&Arc::new(pp), &Alc::new(p.clone()), &seeds, 1, &opts);
            let wall = t0.elapsed().as_secs_f64();
            let s = Summary::of(&eps.into_iter().map(|e| e.metrics).collect::<Vec<_>>());
            println!(
                "| {policy} | {solve:?} | {:.3} | {:.6} ± {:.3} | {:.8e} | {:.6} ± {:.0} | {wall:.2} |",
                s.success_rate, s.dig_time_s.mean, s.dig_time_s.sd, s.dig_work.mean, s.payload_weighed_kg.mean, s.payload_weighed_kg.sd
            );
        }
    }
}
