//! The study's ALC on the multiscale pile for both machines (ST14 Case 3 on Drift 165
//! granite, R520S Case 2 on the Queen's pile), seeds 1..=N, against the field's
//! payloads. `cargo run --release -p loader-gym-episode --example multiscale_alc -- 10`
//! (then optionally pile models, `reduced,multiscale`, and one machine, `st14`);
//! `TARGET_N=11e6` sets Case 3's target force [N] (the study's 11 MN for the ST14);
//! `COARSE=spheres` puts the coarse layer on the plant's sphere solver, and
//! `BODY_SCALE=0.34` resolves it in fragments of that factor on the field's sizes,
//! `ROLLING=0.9` sets the spheres' rolling resistance.
use std::sync::Arc;

use loader_gym_controllers::*;
use loader_gym_episode::*;
use loader_gym_plant::PileModel;

fn main() {
    let n: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(10);
    let models: Vec<PileModel> = std::env::args()
        .nth(2)
        .map(|s| s.split(',').map(|m| PileModel::from_name(m).expect("a pile model")).collect())
        .unwrap_or(vec![PileModel::Multiscale]);
    let only = std::env::args().nth(3);
    for (machine, policy) in [("st14", "case3"), ("r520s", "case2")] {
        if only.as_deref().is_some_and(|o| o != machine) {
            continue;
        }
        for &model in &models {
            let st = StudySetup::named(machine).unwrap();
            let mut pp = st.plant_params(model);
            if std::env::var("COARSE").is_ok_and(|c| c == "spheres") {
                pp.multiscale.coarse_solver = loader_gym_plant::pile::CoarseSolver::Spheres;
            }
            if let Ok(s) = std::env::var("ROLLING") {
                pp.multiscale.sphere_rolling_resistance = s.parse().unwrap_or_else(|_| panic!("ROLLING = {s}: allowed a factor, e.g. 0.9"));
            }
            if let Ok(s) = std::env::var("BODY_SCALE") {
                pp.multiscale.body_size_scale = s.parse().unwrap_or_else(|_| panic!("BODY_SCALE = {s}: allowed a factor, e.g. 0.34"));
            }
            let mut p = alc_preset(&pp.machine, policy).unwrap();
            if let Ok(s) = std::env::var("TARGET_N") {
                let f = s.parse::<f64>().unwrap_or_else(|_| panic!("TARGET_N = {s}: allowed a force in N, e.g. 11e6"));
                p = p.with("target", f).unwrap_or_else(|e| panic!("TARGET_N: {e}"));
            }
            let opts =
                EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 60.0, record_trace: false, randomisation: None };
            let seeds: Vec<u64> = (1..=n).collect();
            let t0 = std::time::Instant::now();
            let eps = run_batch(&Arc::new(pp), &Alc::new(p), &seeds, 2, &opts);
            for e in &eps {
                let m = &e.metrics;
                println!(
                    "   seed {}: {} td {:.2?} Md {:.0?} true {:.0}",
                    m.seed, m.outcome, m.dig_time_s, m.payload_weighed_kg, m.payload_true_kg
                );
            }
            let s = Summary::of(&eps.into_iter().map(|e| e.metrics).collect::<Vec<_>>());
            println!(
                "{machine} {policy} {}: success {:.0} % td {:.2} +- {:.2} s Md {:.0} +- {:.0} kg ({:.0} s)",
                model.name(),
                100.0 * s.success_rate,
                s.dig_time_s.mean,
                s.dig_time_s.sd,
                s.payload_weighed_kg.mean,
                s.payload_weighed_kg.sd,
                t0.elapsed().as_secs_f64()
            );
        }
    }
}
