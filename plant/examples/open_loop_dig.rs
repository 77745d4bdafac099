//! A scripted dig without a controller crate: lower to a level bucket on the floor,
//! drive into the pile, curl at full valve once the boom force rises, lift. Prints a
//! trace every 0.25 s. `cargo run -p loader-gym-plant --example open_loop_dig -- st14 drift165_granite 1`

use loader_gym_plant::{Command, Gear, Plant, PlantParams, machine_preset, pile_preset};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let machine = machine_preset(args.get(1).map(String::as_str).unwrap_or("st14")).expect("machine preset");
    let pile = pile_preset(args.get(2).map(String::as_str).unwrap_or("drift165_granite")).expect("pile preset");
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let brake: f64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let (wb, wk) = (machine.weighing.boom_extension_m, machine.weighing.bucket_extension_m);
    let (c0, c1) = loader_gym_plant::calibrate_weighing(&machine, 1000.0);
    println!(
        "weighing calibration by procedure: offset {c0:.1} slope {c1:.3}/kg; preset {} {}",
        machine.weighing.offset, machine.weighing.slope_per_kg
    );
    let mut params = PlantParams::new(machine, pile);
    // Entry pose: lip 3 cm above the floor, bucket level.
    let (be, ke) = entry_pose(&params);
    println!("entry pose boom {be:.3} bucket {ke:.3}");
    params.initial.boom_extension_m = be;
    params.initial.bucket_extension_m = ke;
    let mut plant = Plant::new(params, seed).unwrap();
    let dt = 0.05;
    let mut phase = 0;
    let mut t_entry = 0.0;
    let threshold = plant.readings().boom_force * 1.8;
    let stroke = plant.params().machine.bucket_cylinder.stroke_m;
    for i in 0..1200 {
        let r = *plant.readings();
        let cmd = match phase {
            0 => {
                if r.boom_force > threshold {
                    phase = 1;
                    t_entry = r.time_s;
                }
                Command { throttle: 1.0, brake, gear: Gear::Forward(1), ..Default::default() }
            }
            1 => {
                if r.bucket_extension_m > 0.92 * stroke {
                    phase = 2;
                    println!("breakout after {:.2} s", r.time_s - t_entry);
                }
                Command { bucket: 1.0, throttle: 1.0, brake, gear: Gear::Forward(1), ..Default::default() }
            }
            _ => {
                let boom = ((wb - r.boom_extension_m) * 10.0).clamp(-1.0, 1.0);
                let bucket = ((wk - r.bucket_extension_m) * 10.0).clamp(-1.0, 1.0);
                Command { boom, bucket, throttle: 1.0, gear: Gear::Neutral, ..Default::default() }
            }
        };
        plant.step(&cmd, dt).unwrap();
        if i % 5 == 0 {
            let t = plant.truth();
            let r = plant.readings();
            println!(
                "t {:5.2} ph {} x {:6.3} v {:5.2} lip ({:5.2},{:5.2}) pitch {:5.1} fS {:9.0} fk {:9.0} pen {:7.0} curl {:7.0} floor {:6.0} Nf {:7.0} m {:6.0} est {:6.0} ext ({:.3},{:.3}) slip {} relief {} st ({},{})",
                r.time_s,
                phase,
                t.machine_x_m,
                t.machine_speed_mps,
                t.lip_x_m,
                t.lip_z_m,
                t.bucket_pitch_rad.to_degrees(),
                r.boom_force,
                r.bucket_force,
                t.pile_force_n,
                t.curl_force_n,
                t.floor_force_n,
                t.front_axle_n,
                t.payload_kg,
                r.payload_estimate_kg,
                t.boom_extension_m,
                t.bucket_extension_m,
                t.wheel_slip as u8,
                t.boom_relieving as u8,
                t.boom_stalled as u8,
                t.bucket_stalled as u8
            );
        }
    }
}

fn entry_pose(p: &PlantParams) -> (f64, f64) {
    // Lip 3 cm above the floor, bucket level.
    p.machine.linkage.level_bucket_extensions(0.03)
}
