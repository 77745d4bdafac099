//! Prints a summary table of each built-in policy on a machine and pile over N seeds.
//! `cargo run --release -p loader-gym-episode --example explore -- st14 drift165_granite 20 [policy [key=value ...]]`;
//! a key is any policy parameter by name (`kp`, `stuck.max_loops`, ...), or `lip`, the
//! entry pose's lip height [m].

use std::sync::Arc;

use loader_gym_controllers::*;
use loader_gym_episode::*;
use loader_gym_plant::{PlantParams, machine_preset, pile_preset};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let machine = machine_preset(&a[1]).unwrap();
    let pile = pile_preset(&a[2]).unwrap();
    let n: u64 = a[3].parse().unwrap();
    let names: Vec<String> = if a.len() > 4 { vec![a[4].clone()] } else { POLICY_PRESETS.iter().map(|s| s.to_string()).collect() };
    let mut params = PlantParams::new(machine.clone(), pile);
    params.initial.lip_to_toe_m = 1.5;
    let params = Arc::new(params);
    let seeds: Vec<u64> = (1..=n).collect();
    for name in names {
        let mut p = alc_preset(&machine, &name).unwrap();
        for kv in a.iter().skip(5) {
            let (k, v) = kv.split_once('=').unwrap();
            let v: f64 = v.parse().unwrap();
            p = if k == "lip" {
                AlcParams { entry_pose: entry_pose(&machine, v), ..p }
            } else {
                p.with(k, v).unwrap_or_else(|e| panic!("{e}"))
            };
        }
        let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: false, randomisation: None };
        let alc = Alc::new(p);
        let eps = run_batch(&params, &alc, &seeds, 2, &opts);
        let ms: Vec<DigMetrics> = eps.into_iter().map(|e| e.metrics).collect();
        let s = Summary::of(&ms);
        if std::env::var("PER_SEED").is_ok() {
            for m in &ms {
                let mut pl = loader_gym_plant::Plant::from_shared(params.clone(), m.seed).unwrap();
                pl.step(&Default::default(), 0.01).unwrap();
                println!(
                    "  seed {:3} settled {} td {:?} Md {:?} true {:.0} peak {:.0}",
                    m.seed,
                    pl.truth().settled,
                    m.dig_time_s.map(|t| (t * 100.0).round() / 100.0),
                    m.payload_weighed_kg.map(|x| x.round()),
                    m.payload_true_kg,
                    m.peak_boom_force
                );
            }
        }
        let mut fails = std::collections::BTreeMap::new();
        for m in &ms {
            *fails.entry(format!("{:?}", m.outcome)).or_insert(0) += 1;
        }
        println!(
            "{name:10} ok {:.2} td {:6.2}±{:5.2} Wd {:10.0}±{:9.0} Md {:7.0}±{:6.0} true {:7.0}±{:6.0} sat {:.2} peak {:.0} stuck {:.1} {:?}",
            s.success_rate,
            s.dig_time_s.mean,
            s.dig_time_s.sd,
            s.dig_work.mean,
            s.dig_work.sd,
            s.payload_weighed_kg.mean,
            s.payload_weighed_kg.sd,
            s.payload_true_kg.mean,
            s.payload_true_kg.sd,
            s.saturation_fraction.mean,
            ms.iter().map(|m| m.peak_boom_force).sum::<f64>() / ms.len() as f64,
            ms.iter().map(|m| m.stuck_loops as f64).sum::<f64>() / ms.len() as f64,
            fails
        );
    }
}
