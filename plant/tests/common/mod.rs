//! Helpers for the plant's behaviour tests: presets, an entry pose, and a scripted
//! saturated dig (the plant crate cannot use the controllers crate). The scripted
//! digs run the nominal plant (`Variation::NOMINAL`): these tests check its physics;
//! its variability is tested in `variation.rs`.

#![allow(dead_code)]

use loader_gym_plant::{Command, Gear, PileModel, Plant, PlantParams, Variation, machine_preset, pile_preset};

/// Plant params for presets, with the bucket level and its lip 3 cm over the floor.
pub fn params(machine: &str, pile: &str) -> PlantParams {
    let mut p = PlantParams::new(machine_preset(machine).unwrap(), pile_preset(pile).unwrap());
    let (b, k) = entry_pose(&p, 0.03);
    p.initial.boom_extension_m = b;
    p.initial.bucket_extension_m = k;
    p
}

/// Boom and bucket extensions that put a level bucket's lip `lip_z` above the floor.
pub fn entry_pose(p: &PlantParams, lip_z: f64) -> (f64, f64) {
    p.machine.linkage.level_bucket_extensions(lip_z)
}

/// Valve command that moves an extension towards a target, compensating the deadband.
pub fn toward(target: f64, now: f64, deadband: f64) -> f64 {
    let e = target - now;
    if e.abs() < 0.004 { 0.0 } else { e.signum() * (deadband + 0.05 + (1.0 - deadband) * (e.abs() * 20.0).min(1.0)).min(1.0) }
}

/// Summary of a scripted dig.
#[derive(Debug, Clone, PartialEq)]
pub struct Dig {
    pub dig_time_s: f64,
    pub payload_kg: f64,
    pub peak_boom_force: f64,
    pub weighed_kg: f64,
    pub trace: Vec<f64>,
}

/// Drives in at full throttle with `brake`, curls at full valve once the sensed boom
/// force passes `entry_factor` times its value before entry, breaks out at 92 % of
/// the bucket stroke, then holds the weighing pose and averages the payload estimate.
pub fn saturated_dig(params: PlantParams, seed: u64, brake: f64) -> Dig {
    saturated_dig_varied(params, seed, brake, &Variation::NOMINAL)
}

/// `saturated_dig` with the plant varied by `variation`.
pub fn saturated_dig_varied(params: PlantParams, seed: u64, brake: f64, variation: &Variation) -> Dig {
    let mut plant = Plant::new(params, seed).unwrap();
    let initial = plant.params().initial.clone();
    plant.reset_varied(seed, &initial, variation);
    let m = plant.params().machine.clone();
    let db = m.boom_valve.deadband + 0.1;
    let stroke = m.bucket_cylinder.stroke_m;
    let threshold = plant.readings().boom_force * 1.8;
    let dt = 0.02;
    let (mut phase, mut t_entry, mut t_break) = (0, 0.0, f64::NAN);
    let (mut peak, mut weighed, mut n_weighed) = (0.0f64, 0.0, 0);
    let mut trace = Vec::new();
    for _ in 0..(60.0 / dt) as usize {
        let r = *plant.readings();
        let drive = Command { throttle: 1.0, brake, gear: Gear::Forward(1), ..Default::default() };
        let cmd = match phase {
            0 => {
                if r.boom_force > threshold {
                    phase = 1;
                    t_entry = r.time_s;
                }
                drive
            }
            1 => {
                peak = peak.max(r.boom_force);
                if r.bucket_extension_m > 0.92 * stroke {
                    phase = 2;
                    t_break = r.time_s;
                }
                Command { bucket: 1.0, ..drive }
            }
            _ => {
                let boom = toward(m.weighing.boom_extension_m, r.boom_extension_m, db);
                let bucket = toward(m.weighing.bucket_extension_m, r.bucket_extension_m, db);
                if r.time_s > t_break + 8.0 {
                    weighed += r.payload_estimate_kg;
                    n_weighed += 1;
                    if n_weighed == 100 {
                        break;
                    }
                }
                Command { boom, bucket, throttle: 1.0, ..Default::default() }
            }
        };
        plant.step(&cmd, dt).unwrap();
        let r = plant.readings();
        trace.extend([r.boom_force, r.bucket_force, r.boom_extension_m, r.bucket_extension_m, r.wheel_speed_mps]);
    }
    Dig {
        dig_time_s: t_break - t_entry,
        payload_kg: plant.truth().payload_kg,
        peak_boom_force: peak,
        weighed_kg: weighed / n_weighed.max(1) as f64,
        trace,
    }
}

/// Distances between matching positions, sorted [m].
pub fn displacements(a: &[[f64; 3]], b: &[[f64; 3]]) -> Vec<f64> {
    let mut d: Vec<f64> =
        a.iter().zip(b).map(|(p, q)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()).collect();
    d.sort_by(f64::total_cmp);
    d
}

/// Plant params for a pile with bodies (`model`): one seed family (the builds run
/// once per test process), the bucket level 5 cm over the floor, 1 m from the toe.
pub fn body_params(machine: &str, pile: &str, model: PileModel) -> PlantParams {
    let mut p = PlantParams::new(machine_preset(machine).unwrap(), pile_preset(pile).unwrap());
    p.pile_model = model;
    p.rocks.families = 1;
    let (boom, bucket) = p.machine.linkage.level_bucket_extensions(0.05);
    p.initial.boom_extension_m = boom;
    p.initial.bucket_extension_m = bucket;
    p.initial.lip_to_toe_m = 1.0;
    p
}
