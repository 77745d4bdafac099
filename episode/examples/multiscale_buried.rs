//! How many of the multiscale pile's fragments end up buried in the fines: the
//! study's ALC dig (ST14 Case 3, or the R520S's Case 2), seeds 1..=N, counting the
//! fragments whose centre is more than 0.3 m under the continuum's surface, and those
//! on the floor (centre under 0.6 m) under more than 1 m of it, before and after each
//! dig. A fragment whose feet have gone under the surface is no longer held up by
//! it and sinks through the fines: this is how much of that a dig causes.
//! `cargo run --release -p loader-gym-episode --example multiscale_buried -- 8 st14`;
//! `TARGET_N=11e6` sets Case 3's target force [N].
use std::sync::Arc;

use loader_gym_controllers::*;
use loader_gym_episode::*;
use loader_gym_plant::{PileModel, Plant};

/// Fragments more than 0.3 m under the surface, those on the floor under more than
/// 1 m of it, and all of them.
fn buried(plant: &Plant) -> (usize, usize, usize) {
    let m = plant.pile().multiscale().expect("a multiscale pile");
    let c = m.continuum();
    let positions = m.fragment_positions();
    let depth = |p: &[f64; 3]| c.height_at(p[0], p[1]) - p[2];
    let under = positions.iter().filter(|p| depth(p) > 0.3).count();
    let floor = positions.iter().filter(|p| depth(p) > 1.0 && p[2] < 0.6).count();
    (under, floor, positions.len())
}

fn main() {
    let n: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(8);
    let machine = std::env::args().nth(2).unwrap_or_else(|| "st14".into());
    let policy = if machine == "st14" { "case3" } else { "case2" };
    let pp = Arc::new(StudySetup::named(&machine).expect("st14 or r520s").plant_params(PileModel::Multiscale));
    let mut p = alc_preset(&pp.machine, policy).unwrap();
    if let Ok(s) = std::env::var("TARGET_N") {
        let f = s.parse::<f64>().unwrap_or_else(|_| panic!("TARGET_N = {s}: allowed a force in N, e.g. 11e6"));
        p = p.with("target", f).unwrap_or_else(|e| panic!("TARGET_N: {e}"));
    }
    let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 60.0, record_trace: false, randomisation: None };
    let mut sums = [0usize; 4];
    for seed in 1..=n {
        let mut sim = Simulator::new(pp.clone(), Alc::new(p.clone()), p.control_period_s, seed).unwrap();
        sim.reset(seed);
        let before = buried(sim.plant());
        let e = run_on(&mut sim, seed, &opts);
        let after = buried(sim.plant());
        println!(
            "seed {seed}: {}, Md {:.0?} kg; over 0.3 m under: {} before, {} after; on the floor under over 1 m: {} before, {} after (of {})",
            e.metrics.outcome, e.metrics.payload_weighed_kg, before.0, after.0, before.1, after.1, after.2
        );
        for (s, v) in sums.iter_mut().zip([before.0, after.0, before.1, after.1]) {
            *s += v;
        }
    }
    let mean = |k: usize| sums[k] as f64 / n as f64;
    println!("mean: over 0.3 m under {:.1} -> {:.1}; on the floor under over 1 m {:.1} -> {:.1}", mean(0), mean(1), mean(2), mean(3));
}
