//! The ALC and the saturated baseline on the pile models, same seeds (default: the
//! reduced and the rock pile; a fourth argument lists models, comma-separated).
//! `cargo run --release -p loader-gym-episode --example rocks_alc -- st14 drift165_granite 4 reduced,multiscale`
use std::sync::Arc;

use loader_gym_controllers::*;
use loader_gym_episode::*;
use loader_gym_plant::{PileModel, PlantParams, machine_preset, pile_preset};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let m = machine_preset(&a[1]).unwrap();
    let n: u64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(4);
    let models: Vec<PileModel> = a
        .get(4)
        .map(|s| s.split(',').map(|n| PileModel::from_name(n).expect("a pile model")).collect())
        .unwrap_or(vec![PileModel::Reduced, PileModel::Rocks]);
    for &policy in policies_for(&m) {
        for &model in &models {
            let mut pp = PlantParams::new(m.clone(), pile_preset(&a[2]).unwrap());
            pp.pile_model = model;
            let p = alc_preset(&m, policy).unwrap();
            let opts =
                EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 60.0, record_trace: false, randomisation: None };
            let seeds: Vec<u64> = (1..=n).collect();
            let t0 = std::time::Instant::now();
            let eps = run_batch(&Arc::new(pp), &Alc::new(p), &seeds, 2, &opts);
            for e in &eps {
                println!(
                    "   {} td {:?} Md {:?} true {:?}",
                    e.metrics.outcome, e.metrics.dig_time_s, e.metrics.payload_weighed_kg, e.metrics.payload_true_kg
                );
            }
            let s = Summary::of(&eps.into_iter().map(|e| e.metrics).collect::<Vec<_>>());
            println!(
                "{policy:9} {:8}: ok {:.2} td {:.2}±{:.2} Wd {:.4e} Md {:.0}±{:.0} sat {:.2}  ({:.1} s)",
                model.name(),
                s.success_rate,
                s.dig_time_s.mean,
                s.dig_time_s.sd,
                s.dig_work.mean,
                s.payload_weighed_kg.mean,
                s.payload_weighed_kg.sd,
                s.saturation_fraction.mean,
                t0.elapsed().as_secs_f64()
            );
        }
    }
}
