//! Free-air steps against every step at the physics step, over many seeded digs of
//! each machine's study ALC: the same successes and, on average, the same dig.
//! `episode/examples/dt_check.rs` measures every policy over 1,000 seeds.

use std::sync::Arc;

use loader_gym_controllers::{Alc, Summary, alc_preset};
use loader_gym_episode::{EpisodeOptions, StudySetup, run_batch};
use loader_gym_plant::{PlantParams, machine_preset, pile_preset};

/// The study ALC's digs from seeds 1-`n` with free-air steps of `k`.
fn summary(machine: &str, k: usize, n: u64) -> Summary {
    let m = machine_preset(machine).unwrap();
    let setup = StudySetup::of(&m).unwrap();
    let mut plant = PlantParams::new(m.clone(), pile_preset(setup.pile).unwrap());
    plant.free_air_steps = k;
    let p = alc_preset(&m, setup.alc).unwrap();
    let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: false, randomisation: None };
    let seeds: Vec<u64> = (1..=n).collect();
    let eps = run_batch(&Arc::new(plant), &Alc::new(p), &seeds, 2, &opts);
    Summary::of(&eps.into_iter().map(|e| e.metrics).collect::<Vec<_>>())
}

#[test]
fn with_free_air_steps_the_alc_digs_as_with_every_step() {
    // Measured on seeds 1-64: within 1.2 % on every policy; 2 % leaves room for the
    // 48 seeds here, not for a change of the dig (halving dt moves the R520S's
    // Case 1 td by 2.3 %).
    for machine in ["st14", "r520s"] {
        let (every, spanning) = (summary(machine, 1, 48), summary(machine, 4, 48));
        let near = |what: &str, a: f64, b: f64| assert!((a - b).abs() <= 0.02 * a.abs(), "{machine} {what}: {a} every step, {b} free air");
        near("td", every.dig_time_s.mean, spanning.dig_time_s.mean);
        near("Wd", every.dig_work.mean, spanning.dig_work.mean);
        near("Md", every.payload_weighed_kg.mean, spanning.payload_weighed_kg.mean);
        let digs = |s: &Summary| (s.success_rate * 48.0).round();
        assert!((digs(&every) - digs(&spanning)).abs() <= 2.0, "{machine}: {} and {} of 48 succeeded", digs(&every), digs(&spanning));
    }
}
