//! Compares dig metrics at physics steps of 1, 2, 4 and 5 ms, same seeds: the
//! evidence for `default_dt`. `cargo run --release -p loader-gym-episode --example dt_check -- st14 drift165_granite`
use std::sync::Arc;

use loader_gym_controllers::*;
use loader_gym_episode::*;
use loader_gym_plant::{PlantParams, machine_preset, pile_preset};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let m = machine_preset(&a[1]).unwrap();
    for &policy in policies_for(&m) {
        for dt in [0.001, 0.002, 0.004, 0.005] {
            let mut pp = PlantParams::new(m.clone(), pile_preset(&a[2]).unwrap());
            pp.dt_s = dt;
            let p = alc_preset(&m, policy).unwrap();
            let opts =
                EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: false, randomisation: None };
            let seeds: Vec<u64> = (1..=16).collect();
            let eps = run_batch(&Arc::new(pp), &Alc::new(p), &seeds, 2, &opts);
            let s = Summary::of(&eps.into_iter().map(|e| e.metrics).collect::<Vec<_>>());
            println!(
                "{policy:9} dt {dt}: ok {:.2} td {:.2}±{:.2} Wd {:.4e} Md {:.0}±{:.0} sat {:.2}",
                s.success_rate,
                s.dig_time_s.mean,
                s.dig_time_s.sd,
                s.dig_work.mean,
                s.payload_weighed_kg.mean,
                s.payload_weighed_kg.sd,
                s.saturation_fraction.mean
            );
        }
    }
}
