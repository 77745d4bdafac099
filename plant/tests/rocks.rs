//! The rigid-fragment pile: at rest it stays at rest, a bucket pushed in feels a
//! reaction that rises with penetration, the same seed gives the same trajectory bit
//! for bit. One seed family keeps the pours (built once per test process) short.

mod common;
use common::{body_params, displacements};
use loader_gym_plant::{Command, Gear, PileModel, Plant, PlantParams};

fn rock_params(machine: &str, pile: &str) -> PlantParams {
    body_params(machine, pile, PileModel::Rocks)
}

#[test]
fn a_settled_pile_left_alone_stays_at_rest() {
    for (machine, pile) in [("st14", "drift165_granite"), ("r520s", "queens_limestone")] {
        let mut plant = Plant::new(rock_params(machine, pile), 3).unwrap();
        let rocks = plant.pile_mut().rocks_mut().unwrap();
        assert!(rocks.fragment_count() > 500, "{machine}: {} fragments", rocks.fragment_count());
        // The reset's jitter (at most 2 mm) settles out first; then nothing may move.
        rocks.settle(1.0);
        let before = rocks.fragment_positions();
        rocks.settle(2.0);
        let after = rocks.fragment_positions();
        let d = displacements(&before, &after);
        let (median, p99, max) = (d[d.len() / 2], d[d.len() * 99 / 100], d[d.len() - 1]);
        // No drift: the pile's body does not creep; no explosion: nothing flies.
        assert!(median < 2e-4 && p99 < 5e-3 && max < 0.1, "{machine}: displacement median {median} p99 {p99} max {max} m over 2 s");
        assert!(after.iter().all(|p| p[2] > -0.05), "{machine}: a fragment fell through the floor");
        assert!(rocks.max_fragment_speed() < 1.0, "{machine}: max speed {} m/s", rocks.max_fragment_speed());
    }
}

#[test]
fn a_bucket_driven_into_the_pile_feels_a_reaction_rising_with_penetration() {
    let mut plant = Plant::new(rock_params("st14", "drift165_granite"), 5).unwrap();
    let drive = Command { throttle: 1.0, gear: Gear::Forward(1), ..Command::default() };
    // (lip x past the toe, resisting force) while driving in with a level bucket.
    let mut samples = Vec::new();
    for _ in 0..100 {
        plant.step(&drive, 0.05).unwrap();
        let t = plant.truth();
        samples.push((t.lip_x_m, t.pile_force_n));
        if t.machine_speed_mps.abs() < 1e-3 && t.lip_x_m > 0.5 {
            break;
        }
    }
    let mean_in = |lo: f64, hi: f64| {
        let v: Vec<f64> = samples.iter().filter(|(x, _)| *x >= lo && *x < hi).map(|(_, f)| *f).collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let outside = mean_in(-5.0, -0.3);
    let first = mean_in(0.0, 0.3);
    let deepest = samples.iter().map(|s| s.0).fold(f64::MIN, f64::max);
    let last = mean_in(deepest - 0.1, deepest + 0.01);
    assert!(outside < 1.0, "no reaction before the toe: {outside} N");
    assert!(last > 3.0 * first.max(1e3) && last > 5e4, "reaction near the toe {first:.0} N, at {deepest:.2} m {last:.0} N");
}

#[test]
fn the_same_seed_and_commands_give_the_same_trajectory_bit_for_bit() {
    let params = rock_params("st14", "drift165_granite");
    let run = |seed: u64| {
        let mut plant = Plant::new(params.clone(), seed).unwrap();
        let mut bits = Vec::new();
        for i in 0..60 {
            let cmd = Command { throttle: 1.0, gear: Gear::Forward(1), bucket: if i > 30 { 1.0 } else { 0.0 }, ..Command::default() };
            let r = *plant.step(&cmd, 0.05).unwrap();
            let t = plant.truth();
            bits.extend([r.boom_force.to_bits(), t.pile_force_n.to_bits(), t.payload_kg.to_bits(), t.bucket_extension_m.to_bits()]);
        }
        bits
    };
    let a = run(11);
    assert_eq!(a, run(11));
    assert_ne!(a, run(12), "another seed gives another pile");
}
