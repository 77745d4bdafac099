//! The evidence for `PlantParams::free_air_steps`: the ALC's dig metrics and the
//! wall time of whole episodes (approach, dig, lift and weighing) with every step at
//! the machine's `dt_s` and with free-air steps spanning `K`, same seeds, beside the
//! change halving `dt_s` makes.
//! `cargo run --release -p loader-gym-episode --example free_air -- st14 drift165_granite 64 4`
use std::sync::Arc;
use std::time::Instant;

use loader_gym_controllers::*;
use loader_gym_episode::*;
use loader_gym_plant::{PlantParams, machine_preset, pile_preset};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let usage = "usage: free_air MACHINE PILE SEEDS K";
    let (machine, pile) = (a.get(1).expect(usage), a.get(2).expect(usage));
    let seeds: u64 = a.get(3).and_then(|s| s.parse().ok()).expect(usage);
    let k: usize = a.get(4).and_then(|s| s.parse().ok()).expect(usage);
    let m = machine_preset(machine).expect("a machine preset");
    let base = PlantParams::new(m.clone(), pile_preset(pile).expect("a pile preset"));
    println!("{machine} on {pile}, seeds 1-{seeds}: every step at dt {} ms, free-air steps of {k}, and dt halved", base.dt_s * 1e3);
    println!("| policy | plant | success | td s | Wd | Md kg | wall s (one thread) |");
    println!("|---|---|---|---|---|---|---|");
    for &policy in policies_for(&m) {
        let p = alc_preset(&m, policy).expect("the machine's policies have presets");
        let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: false, randomisation: None };
        let seeds: Vec<u64> = (1..=seeds).collect();
        let half = PlantParams { dt_s: 0.5 * base.dt_s, ..base.clone() };
        let spanning = PlantParams { free_air_steps: k, ..base.clone() };
        for (name, pp) in [("dt", &base), (&*format!("free air x{k}"), &spanning), ("dt / 2", &half)] {
            let t0 = Instant::now();
            let eps = run_batch(&Arc::new(pp.clone()), &Alc::new(p.clone()), &seeds, 1, &opts);
            let wall = t0.elapsed().as_secs_f64();
            let s = Summary::of(&eps.into_iter().map(|e| e.metrics).collect::<Vec<_>>());
            println!(
                "| {policy} | {name} | {:.3} | {:.3} ± {:.2} | {:.5e} | {:.1} ± {:.0} | {wall:.2} |",
                s.success_rate, s.dig_time_s.mean, s.dig_time_s.sd, s.dig_work.mean, s.payload_weighed_kg.mean, s.payload_weighed_kg.sd
            );
        }
    }
}
