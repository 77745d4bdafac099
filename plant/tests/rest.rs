//! Steps at rest (`plant/src/rest.rs`): a machine that holds still under an unchanged
//! command takes its physics steps without recomputing what cannot change, and its
//! trajectory is the one of the same steps taken whole, bit for bit.

use loader_gym_plant::{Command, Gear, Plant, PlantParams, machine_preset, pile_preset};

/// Holds, lifts the boom to its stop and holds it there, lowers it a little, holds
/// again; throttle up and braked in neutral throughout. Returns the bits of the
/// readings and the truth after every 20 ms, and the physics steps taken at rest.
/// `whole`: every step taken whole (`Plant::set_rest(false)`).
fn script(machine: &str, pile: &str, free_air_steps: usize, whole: bool) -> (Vec<u64>, u64) {
    let mut p = PlantParams::new(machine_preset(machine).unwrap(), pile_preset(pile).unwrap());
    p.free_air_steps = free_air_steps;
    p.initial.lip_to_toe_m = 6.0;
    let mut plant = Plant::new(p, 5).unwrap();
    plant.set_rest(!whole);
    let hold = Command { throttle: 1.0, brake: 1.0, gear: Gear::Neutral, ..Default::default() };
    let phases = [(hold, 2.0), (Command { boom: 1.0, ..hold }, 9.0), (Command { boom: -0.4, ..hold }, 1.0), (hold, 3.0)];
    let mut bits = Vec::new();
    for (cmd, seconds) in phases {
        for _ in 0..(seconds / 0.02) as usize {
            let r = *plant.step(&cmd, 0.02).unwrap();
            let t = plant.truth();
            bits.extend(
                [r.time_s, r.boom_extension_m, r.bucket_extension_m, r.boom_angle_rad, r.boom_cap_pa, r.boom_rod_pa, r.bucket_cap_pa]
                    .into_iter()
                    .chain([r.bucket_rod_pa, r.boom_force, r.payload_estimate_kg, r.wheel_speed_mps, r.pressure_time_s])
                    .chain([t.machine_x_m, t.lip_z_m, t.boom_force_n, t.bucket_force_n, t.supply_pa, t.boom_velocity_mps])
                    .map(f64::to_bits),
            );
            bits.push(t.boom_stalled as u64);
        }
    }
    (bits, plant.rest_steps())
}

#[test]
fn touching_the_pile_from_outside_ends_a_rest() {
    let p = PlantParams::new(machine_preset("r520s").unwrap(), pile_preset("queens_limestone").unwrap());
    let mut plant = Plant::new(p, 5).unwrap();
    let hold = Command { throttle: 1.0, brake: 1.0, gear: Gear::Neutral, ..Default::default() };
    plant.step(&hold, 0.5).unwrap();
    let rested = plant.rest_steps();
    assert!(rested > 200, "{rested} of 250 steps at rest");
    // Each call starts with its first two steps whole (the second finds the first's state).
    for _ in 0..10 {
        let _ = plant.pile_mut();
        plant.step(&hold, 0.01).unwrap();
    }
    assert_eq!(plant.rest_steps() - rested, 10 * 3);
}

#[test]
fn a_machine_at_rest_steps_as_the_same_steps_taken_whole() {
    for (machine, pile) in [("r520s", "queens_limestone"), ("st14", "drift165_granite")] {
        for free_air_steps in [1, 4] {
            let (fast, rested) = script(machine, pile, free_air_steps, false);
            let (whole, none) = script(machine, pile, free_air_steps, true);
            assert_eq!(none, 0, "{machine}: no step at rest when they are turned off");
            let steps = (15.0 / PlantParams::new(machine_preset(machine).unwrap(), pile_preset(pile).unwrap()).dt_s) as u64;
            // Held for 5 s of the 15 (the R520S's boom reaches its stop too).
            assert!(rested > steps / 5, "{machine}, free air {free_air_steps}: {rested} of {steps} steps at rest");
            let first = fast.iter().zip(&whole).position(|(a, b)| a != b);
            assert_eq!(first, None, "{machine}, free air {free_air_steps}: the trajectories part at value {first:?}");
        }
    }
}

#[test]
fn each_physics_step_is_counted_once_taken_whole_or_at_rest() {
    for free_air_steps in [1, 4] {
        let mut p = PlantParams::new(machine_preset("st14").unwrap(), pile_preset("drift165_granite").unwrap());
        p.free_air_steps = free_air_steps;
        p.initial.lip_to_toe_m = 6.0;
        let dt = p.dt_s;
        let mut plant = Plant::new(p, 5).unwrap();
        let hold = Command { throttle: 1.0, brake: 1.0, gear: Gear::Neutral, ..Default::default() };
        // The boom raised for a second (moving, the bucket in free air), then held.
        for (cmd, seconds) in [(Command { boom: 1.0, ..hold }, 1.0), (hold, 2.0)] {
            for _ in 0..(seconds / 0.02f64).round() as usize {
                plant.step(&cmd, 0.02).unwrap();
            }
        }
        let steps = (3.0 / dt).round() as u64;
        let (whole, rested) = (plant.whole_steps(), plant.rest_steps());
        assert!(rested > 0 && whole > 0, "free air {free_air_steps}: {whole} whole, {rested} at rest");
        if free_air_steps == 1 {
            assert_eq!(whole + rested, steps, "every physics step is one or the other");
        } else {
            // A free-air step spanning several counts once.
            assert!(
                whole + rested < steps && whole * free_air_steps as u64 + rested >= steps,
                "{whole} whole, {rested} at rest of {steps}"
            );
        }
        plant.reset(5);
        assert_eq!((plant.whole_steps(), plant.rest_steps()), (0, 0), "a reset starts the counts again");
    }
}
