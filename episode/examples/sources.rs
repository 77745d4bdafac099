//! Each variability source's share of the dig-to-dig spread: a policy's digs with
//! one source at the study's estimate and the others off, then all on, then none.
//! `cargo run --release -p loader-gym-episode --example sources -- r520s queens_limestone case2 40`
use std::sync::Arc;

use loader_gym_controllers::*;
use loader_gym_episode::*;
use loader_gym_plant::{PlantParams, Variation, machine_preset, pile_preset};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let m = machine_preset(&a[1]).unwrap();
    let mut pp = PlantParams::new(m.clone(), pile_preset(&a[2]).unwrap());
    let setup = StudySetup::of(&m).unwrap();
    pp.initial.lip_to_toe_m = setup.lip_to_toe_m;
    let params = Arc::new(pp);
    let p = alc_preset(&m, &a[3]).unwrap();
    let n: u64 = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(40);
    let seeds: Vec<u64> = (1..=n).collect();
    let mut cases: Vec<(String, Randomisation)> = vec![("none".into(), Randomisation::nominal(setup.lip_to_toe_m))];
    for (i, name) in Variation::SOURCES.iter().enumerate() {
        let mut r = Randomisation::nominal(setup.lip_to_toe_m);
        r.sources[i] = (1.0, 1.0);
        cases.push((name.to_string(), r));
    }
    cases.push(("all".into(), Randomisation::study(setup.lip_to_toe_m)));
    println!("{} {} on {}, {n} digs per row", m.name, a[3], a[2]);
    println!("| sources | success | td [s] | Md [kg] | failures |\n|---|---|---|---|---|");
    for (name, r) in cases {
        let opts =
            EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 120.0, record_trace: false, randomisation: Some(r) };
        let digs: Vec<DigMetrics> = run_batch(&params, &Alc::new(p.clone()), &seeds, 2, &opts).into_iter().map(|e| e.metrics).collect();
        let s = Summary::of(&digs);
        let fails: Vec<String> = digs.iter().filter(|d| !d.success()).map(|d| d.outcome.to_string()).collect();
        println!(
            "| {name} | {:.0} % | {:.2} ± {:.2} | {:.0} ± {:.0} | {} |",
            100.0 * s.success_rate,
            s.dig_time_s.mean,
            s.dig_time_s.sd,
            s.payload_weighed_kg.mean,
            s.payload_weighed_kg.sd,
            fails.len()
        );
    }
}
