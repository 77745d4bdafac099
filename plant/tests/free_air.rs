//! Free-air steps (`PlantParams::free_air_steps`): while nothing touches the bucket a
//! step spans several physics steps, exactly one step of their total length; in
//! contact every step is a physics step; out-of-range spans are refused by name.

mod common;

use common::entry_pose;
use loader_gym_plant::{Command, Gear, Plant, PlantParams, Variation, machine_preset, pile_preset};

/// The ST14 `to_toe` m from the toe, with `dt_s` and `free_air_steps`, its lip `lip_z`
/// over the floor; the nominal plant, so the drawn floor is flat.
fn st14(dt_s: f64, free_air_steps: usize, lip_z: f64, to_toe: f64) -> Plant {
    let mut p = PlantParams::new(machine_preset("st14").unwrap(), pile_preset("drift165_granite").unwrap());
    let (boom, bucket) = entry_pose(&p, lip_z);
    p.initial.boom_extension_m = boom;
    p.initial.bucket_extension_m = bucket;
    p.initial.lip_to_toe_m = to_toe;
    p.dt_s = dt_s;
    p.free_air_steps = free_air_steps;
    let mut plant = Plant::new(p, 1).unwrap();
    plant.reset_varied(1, &plant.params().initial.clone(), &Variation::NOMINAL);
    plant
}

/// Driving forward while lifting the boom and curling the bucket, for `seconds` in
/// control periods of `period_s`; the readings and truth after each period.
fn drive_and_lift(plant: &mut Plant, seconds: f64, period_s: f64) -> Vec<(loader_gym_plant::Readings, loader_gym_plant::Truth)> {
    let cmd = Command { throttle: 0.6, gear: Gear::Forward(1), boom: 0.8, bucket: 0.5, ..Default::default() };
    (0..(seconds / period_s).round() as usize)
        .map(|_| {
            let r = *plant.step(&cmd, period_s).unwrap();
            (r, *plant.truth())
        })
        .collect()
}

#[test]
fn in_free_air_a_step_spanning_four_is_one_physics_step_four_times_as_long() {
    // 4 x 2.5 ms against one plant stepping 10 ms: bit for bit the same (4 * 0.0025 is
    // 0.01 exactly in binary, and every stage takes the step's length).
    let mut spanning = st14(0.0025, 4, 0.5, 10.0);
    let mut long = st14(0.01, 1, 0.5, 10.0);
    let a = drive_and_lift(&mut spanning, 2.0, 0.05);
    let b = drive_and_lift(&mut long, 2.0, 0.05);
    for (k, ((ra, ta), (rb, tb))) in a.iter().zip(&b).enumerate() {
        assert_eq!(ta.floor_force_n, 0.0, "period {k}: the bucket must stay in free air for this test");
        assert!(!ta.in_pile, "period {k}: in the pile");
        assert_eq!((ra, ta), (rb, tb), "period {k}");
    }
    let (_, last) = a.last().unwrap();
    assert!(last.machine_speed_mps > 0.1 && last.boom_velocity_mps > 0.0, "the machine drove and lifted: {last:?}");
    // The same seed and commands give the same trajectory.
    assert_eq!(drive_and_lift(&mut st14(0.0025, 4, 0.5, 10.0), 2.0, 0.05), a);
}

#[test]
fn in_contact_every_step_is_a_physics_step() {
    // The bucket dragged along the floor into the pile: every step touches something,
    // so spanning four changes nothing against spanning one.
    let mut spanning = st14(0.0025, 4, -0.05, 1.0);
    let mut single = st14(0.0025, 1, -0.05, 1.0);
    let cmd = Command { throttle: 1.0, gear: Gear::Forward(1), ..Default::default() };
    let mut touched_pile = false;
    for k in 0..120 {
        let ra = *spanning.step(&cmd, 0.05).unwrap();
        let rb = *single.step(&cmd, 0.05).unwrap();
        let (ta, tb) = (*spanning.truth(), *single.truth());
        assert!(ta.floor_force_n > 0.0 || ta.in_pile, "period {k}: the bucket left the floor: {ta:?}");
        assert_eq!((ra, ta), (rb, tb), "period {k}");
        touched_pile |= ta.in_pile;
    }
    assert!(touched_pile, "the bucket reached the pile");
    // Lifted clear, the spanning plant takes longer steps and the two part.
    let lift = Command { boom: 1.0, throttle: 1.0, gear: Gear::Reverse, ..Default::default() };
    for _ in 0..60 {
        spanning.step(&lift, 0.05).unwrap();
        single.step(&lift, 0.05).unwrap();
    }
    assert!(!spanning.truth().in_pile && spanning.truth().floor_force_n == 0.0, "lifted clear: {:?}", spanning.truth());
    assert_ne!(spanning.truth(), single.truth(), "free-air steps were taken once clear");
}

#[test]
fn a_span_longer_than_the_fastest_sensor_period_or_out_of_range_is_refused_by_name() {
    for (machine, pile, max) in [("st14", "drift165_granite", 4), ("r520s", "queens_limestone", 4)] {
        let mut p = PlantParams::new(machine_preset(machine).unwrap(), pile_preset(pile).unwrap());
        assert_eq!(p.max_free_air_steps(), max, "{machine}");
        for k in [1, max] {
            p.free_air_steps = k;
            assert!(p.validate().is_ok(), "{machine} {k}");
        }
        for k in [0, max + 1, 100] {
            p.free_air_steps = k;
            let e = p.validate().unwrap_err().to_string();
            assert!(e.contains("free_air_steps") && e.contains(&format!("[1, {max}]")), "{machine} {k}: {e}");
        }
    }
    let e = loader_gym_plant::PlantConfig::from_toml_str("machine = \"st14\"\npile = \"drift165_granite\"\nfree_air_steps = 9\n")
        .unwrap()
        .into_params()
        .unwrap_err()
        .to_string();
    assert!(e.contains("free_air_steps") && e.contains("[1, 4]"), "{e}");
}
