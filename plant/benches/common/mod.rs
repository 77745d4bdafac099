//! The scripted dig both plant benches time: drive in at full throttle, curl at full
//! valve once the sensed boom force rises 1.8x over its value at rest, break out at
//! 92 % of the bucket stroke, then lift.

use loader_gym_plant::{Command, Gear, Plant};

/// Runs the dig for `sim_s` in control periods of `control_dt_s`, calling
/// `after_step` after each; returns the true payload [kg].
pub fn scripted_dig(plant: &mut Plant, sim_s: f64, control_dt_s: f64, mut after_step: impl FnMut(&Plant)) -> f64 {
    let threshold = plant.readings().boom_force * 1.8;
    let stroke = plant.params().machine.bucket_cylinder.stroke_m;
    let mut phase = 0;
    for _ in 0..(sim_s / control_dt_s) as usize {
        let r = *plant.readings();
        let drive = Command { throttle: 1.0, gear: Gear::Forward(1), ..Default::default() };
        let cmd = match phase {
            0 if r.boom_force > threshold => {
                phase = 1;
                drive
            }
            0 => drive,
            1 if r.bucket_extension_m > 0.92 * stroke => {
                phase = 2;
                drive
            }
            1 => Command { bucket: 1.0, ..drive },
            _ => Command { boom: 1.0, throttle: 1.0, ..Default::default() },
        };
        plant.step(&cmd, control_dt_s).expect("valid command");
        after_step(plant);
    }
    plant.truth().payload_kg
}

/// Median of a sample.
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
