//! Behaviour tests of the plant's physics, through its public API.

mod common;

use common::{params, saturated_dig, saturated_dig_varied};
use loader_gym_plant::{Command, Gear, Plant, Variation, calibrate_weighing, r520s, st14};

#[test]
fn with_zero_command_nothing_moves() {
    for (machine, pile) in [("r520s", "queens_limestone"), ("st14", "drift165_granite")] {
        let mut plant = Plant::new(params(machine, pile), 3).unwrap();
        let before = *plant.truth();
        plant.step(&Command::default(), 10.0).unwrap();
        let after = plant.truth();
        assert_eq!(after.machine_x_m, before.machine_x_m, "{machine}");
        assert_eq!(after.machine_speed_mps, 0.0);
        assert!((after.boom_extension_m - before.boom_extension_m).abs() < 1e-12, "{machine} boom moved");
        assert!((after.bucket_extension_m - before.bucket_extension_m).abs() < 1e-12, "{machine} bucket moved");
    }
}

#[test]
fn a_cylinder_against_an_impossible_load_stalls_at_relief_pressure() {
    // A 60 t boom: the R520S's 21 MPa cannot lift it.
    let mut p = params("r520s", "queens_limestone");
    p.machine.body.boom_mass_kg = 60_000.0;
    let mut plant = Plant::new(p, 1).unwrap();
    let e0 = plant.truth().boom_extension_m;
    let r = *plant.step(&Command { boom: 1.0, throttle: 1.0, ..Default::default() }, 3.0).unwrap();
    let t = plant.truth();
    assert!(t.boom_stalled, "boom should be stalled");
    assert!(t.boom_extension_m <= e0, "boom must not rise: {} -> {}", e0, t.boom_extension_m);
    assert_eq!(t.supply_pa, 21e6, "open-centre supply sits at its relief");
    // The held load exceeds even the port relief: the boom creeps down through it.
    assert!((r.boom_cap_pa - 23e6).abs() < 0.5e6, "cap pressure {}", r.boom_cap_pa);
}

#[test]
fn full_throttle_without_brake_pushes_boom_force_past_lift_capacity_and_half_brake_does_not() {
    // The field's tuning: too little brake and the thrust makes fS exceed what the
    // actuators can lift; about half brake keeps it within (the field's peak stayed
    // under 100 kN; this plant's nominal saturated dig peaks near 170 kN: the report
    // lists that gap).
    let m = r520s();
    let lift_capacity = m.boom_cylinder.cap_area() * m.supply.max_pressure();
    let free = saturated_dig(params("r520s", "queens_limestone"), 1, 0.0);
    let braked = saturated_dig(params("r520s", "queens_limestone"), 1, 0.5);
    assert!(free.peak_boom_force > lift_capacity, "no brake: peak {} vs capacity {}", free.peak_boom_force, lift_capacity);
    assert!(braked.peak_boom_force < lift_capacity, "half brake: peak {} vs capacity {}", braked.peak_boom_force, lift_capacity);
}

#[test]
fn a_bucket_driven_into_the_floor_unloads_the_front_axle() {
    let mut plant = Plant::new(params("r520s", "queens_limestone"), 1).unwrap();
    plant.step(&Command::default(), 0.1).unwrap();
    let front0 = plant.truth().front_axle_n;
    let fs0 = plant.readings().boom_force;
    plant.step(&Command { boom: -1.0, throttle: 1.0, ..Default::default() }, 3.0).unwrap();
    let t = plant.truth();
    assert!(t.floor_force_n > 5e3, "floor force {}", t.floor_force_n);
    assert!(t.front_axle_n < 0.5 * front0, "front axle {} vs {}", t.front_axle_n, front0);
    // The boom now pulls down: the sensed force drops below its holding value.
    assert!(plant.readings().boom_force < fs0 - 10e3);
    // Pushing on with the front unloaded, the tyres slip before the pile is reached.
    let x0 = plant.truth().machine_x_m;
    plant.step(&Command { throttle: 1.0, gear: Gear::Forward(1), ..Default::default() }, 0.5).unwrap();
    let t = plant.truth();
    assert!(t.traction_n < 0.75 * (t.front_axle_n + t.rear_axle_n) + 1.0);
    assert!(t.machine_x_m > x0, "machine still moves on its rear axle");
}

#[test]
fn curling_at_full_speed_fills_the_bucket_plausibly() {
    for seed in 1..=4 {
        let r = saturated_dig(params("r520s", "queens_limestone"), seed, 0.5);
        assert!((600.0..=1100.0).contains(&r.payload_kg), "R520S seed {seed}: {r:?}");
        assert!((0.8..=8.0).contains(&r.dig_time_s), "R520S seed {seed}: {}", r.dig_time_s);
        let s = saturated_dig(params("st14", "drift165_granite"), seed, 0.0);
        assert!((10_000.0..=16_000.0).contains(&s.payload_kg), "ST14 seed {seed}: {}", s.payload_kg);
        assert!((3.0..=20.0).contains(&s.dig_time_s), "ST14 seed {seed}: {}", s.dig_time_s);
    }
}

#[test]
fn a_loaded_bucket_weighs_what_it_holds() {
    for (machine, pile, brake) in [("r520s", "queens_limestone", 0.5), ("st14", "drift165_granite", 0.0)] {
        for seed in [2, 5] {
            let d = saturated_dig(params(machine, pile), seed, brake);
            let err = (d.weighed_kg - d.payload_kg).abs();
            assert!(err < 0.04 * d.payload_kg + 20.0, "{machine} seed {seed}: weighed {} true {}", d.weighed_kg, d.payload_kg);
        }
    }
}

#[test]
fn presets_weighing_calibrations_match_the_weighing_procedure() {
    // R520S: the paper's calibration; the preset geometry must agree with it.
    let (offset, slope) = calibrate_weighing(&r520s(), 1000.0);
    assert!((offset - 3.9e4).abs() < 0.03 * 3.9e4, "offset {offset}");
    assert!((slope - 51.8).abs() < 0.03 * 51.8, "slope {slope}");
    // ST14: the preset stores the procedure's result.
    let m = st14();
    let (offset, slope) = calibrate_weighing(&m, 14_000.0);
    assert!((offset - m.weighing.offset).abs() < 1e-3 * offset);
    assert!((slope - m.weighing.slope_per_kg).abs() < 1e-3 * slope);
}

#[test]
fn same_seed_gives_bit_identical_traces_and_different_seeds_differ() {
    let dig = |seed| saturated_dig_varied(params("st14", "drift165_granite"), seed, 0.0, &Variation::STUDY);
    let (a, b, c) = (dig(11), dig(11), dig(12));
    assert_eq!(a.trace.len(), b.trace.len());
    assert!(a.trace.iter().zip(&b.trace).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_ne!(a.trace, c.trace);
    assert_ne!(a.payload_kg, c.payload_kg);
}

#[test]
fn reset_restores_the_episode_exactly() {
    let mut plant = Plant::new(params("r520s", "queens_limestone"), 4).unwrap();
    let cmd = Command { bucket: 0.8, throttle: 1.0, brake: 0.5, gear: Gear::Forward(1), ..Default::default() };
    let first: Vec<_> = (0..200).map(|_| *plant.step(&cmd, 0.05).unwrap()).collect();
    plant.reset(4);
    let second: Vec<_> = (0..200).map(|_| *plant.step(&cmd, 0.05).unwrap()).collect();
    assert_eq!(first, second);
}

#[test]
fn sensors_sample_at_their_rates() {
    let mut plant = Plant::new(params("r520s", "queens_limestone"), 1).unwrap();
    let mut ext_times = std::collections::BTreeSet::new();
    let mut p_times = std::collections::BTreeSet::new();
    for _ in 0..1000 {
        let r = plant.step(&Command::default(), 0.002).unwrap();
        ext_times.insert(r.extension_time_s.to_bits());
        p_times.insert(r.pressure_time_s.to_bits());
    }
    // 2 s: 10 Hz extensions, 107 Hz pressures (plus the sample at reset).
    assert!((20..=22).contains(&ext_times.len()), "{}", ext_times.len());
    assert!((212..=216).contains(&p_times.len()), "{}", p_times.len());
}

#[test]
fn readings_do_not_depend_on_how_often_they_are_read() {
    // The sensors sample on their own clocks and the noise stream advances per sample,
    // not per read: one 50 ms step and ten 5 ms steps end on the same readings, so a
    // policy's control period does not change what the sensors saw.
    for (machine, pile) in [("st14", "drift165_granite"), ("r520s", "queens_limestone")] {
        let cmd = Command { bucket: 0.6, boom: 0.3, throttle: 1.0, gear: Gear::Forward(1), ..Default::default() };
        let mut coarse = Plant::new(params(machine, pile), 9).unwrap();
        let mut fine = Plant::new(params(machine, pile), 9).unwrap();
        for k in 0..100 {
            let a = *coarse.step(&cmd, 0.05).unwrap();
            let mut b = *fine.readings();
            for _ in 0..10 {
                b = *fine.step(&cmd, 0.005).unwrap();
            }
            let bits = |r: &loader_gym_plant::Readings| {
                [
                    r.boom_extension_m,
                    r.bucket_extension_m,
                    r.boom_angle_rad,
                    r.boom_cap_pa,
                    r.bucket_rod_pa,
                    r.boom_force,
                    r.wheel_speed_mps,
                ]
                .map(f64::to_bits)
            };
            assert_eq!(bits(&a), bits(&b), "{machine}, step {k}");
            assert_eq!(a.pressure_time_s, b.pressure_time_s);
        }
    }
}

#[test]
fn st14_reports_boom_force_on_its_vehicle_scale() {
    let mut plant = Plant::new(params("st14", "drift165_granite"), 1).unwrap();
    plant.step(&Command::default(), 0.5).unwrap();
    let physical = plant.truth().boom_force_n;
    let sensed = plant.readings().boom_force;
    assert!((sensed / physical - st14().sensors.force_scale).abs() < 0.1, "{sensed} / {physical}");
}

#[test]
fn invalid_commands_are_refused_with_the_field_and_range() {
    let mut plant = Plant::new(params("st14", "drift165_granite"), 1).unwrap();
    let before = *plant.readings();
    let err = plant.step(&Command { bucket: f64::NAN, ..Default::default() }, 0.1).unwrap_err().to_string();
    assert!(err.contains("command.bucket") && err.contains("[-1, 1]"), "{err}");
    let err = plant.step(&Command { gear: Gear::Forward(5), ..Default::default() }, 0.1).unwrap_err().to_string();
    assert!(err.contains("gear") && err.contains("Forward(1..=4)"), "{err}");
    let err = plant.step(&Command::default(), -1.0).unwrap_err().to_string();
    assert!(err.contains("duration_s"), "{err}");
    assert_eq!(*plant.readings(), before, "a refused command must not change the state");
}

#[test]
fn random_commands_never_panic() {
    let mut rng = loader_gym_plant::Rng::new(99);
    for (machine, pile) in [("r520s", "queens_limestone"), ("st14", "drift159_limestone")] {
        let mut plant = Plant::new(params(machine, pile), 7).unwrap();
        for _ in 0..3000 {
            let gear = match (rng.uniform() * 4.0) as u8 {
                0 => Gear::Reverse,
                1 => Gear::Neutral,
                _ => Gear::Forward(1),
            };
            let cmd =
                Command { boom: rng.range(-1.0, 1.0), bucket: rng.range(-1.0, 1.0), throttle: rng.uniform(), brake: rng.uniform(), gear };
            plant.step(&cmd, 0.05).unwrap();
        }
        let t = plant.truth();
        assert!(t.payload_kg.is_finite() && t.payload_kg >= 0.0);
    }
}

#[test]
fn control_periods_that_are_not_whole_steps_average_out() {
    let mut plant = Plant::new(params("r520s", "queens_limestone"), 1).unwrap();
    for _ in 0..1000 {
        plant.step(&Command::default(), 0.099).unwrap();
    }
    // 1000 x 0.099 s = 99 s, to within one 2 ms step.
    assert!((plant.time() - 99.0).abs() <= 0.002 + 1e-9, "{}", plant.time());
}
