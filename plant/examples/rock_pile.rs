//! Builds a rock pile for a machine and pile preset, then runs the open-loop dig of
//! `open_loop_dig` on it: prints the pile (fragments, coarse-graining, height, face,
//! porosity, awake count, surface profile) and the force and payload as the bucket
//! goes in.
//!
//! `cargo run --release -p loader-gym-plant --example rock_pile -- st14 drift165_granite`

use std::time::Instant;

use loader_gym_plant::{Command, Gear, PileModel, Plant, PlantParams, machine_preset, pile_preset};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let machine = args.get(1).map(String::as_str).unwrap_or("st14");
    let pile = args.get(2).map(String::as_str).unwrap_or("drift165_granite");
    let mut params = PlantParams::new(machine_preset(machine).unwrap(), pile_preset(pile).unwrap());
    params.pile_model = PileModel::Rocks;
    let (boom, bucket) = params.machine.linkage.level_bucket_extensions(0.05);
    params.initial.boom_extension_m = boom;
    params.initial.bucket_extension_m = bucket;
    params.initial.lip_to_toe_m = 1.0;
    let t0 = Instant::now();
    let half = 0.5 * params.machine.bucket.width_m;
    let mut plant = Plant::new(params, 1).unwrap();
    let rocks = plant.pile().rocks().unwrap();
    println!(
        "built in {:.2} s: {} fragments, coarse-grain x{:.2}, height {:.2} m, face {:.1} deg, porosity {:.2}, awake {}, max speed {:.3} m/s",
        t0.elapsed().as_secs_f64(),
        rocks.fragment_count(),
        rocks.coarse_grain(),
        rocks.height_m(),
        rocks.face_angle_rad().to_degrees(),
        rocks.porosity(),
        rocks.awake_fragments(),
        rocks.max_fragment_speed()
    );
    println!(
        "oversize fragments at {:?}",
        rocks.oversize_positions().iter().map(|p| p.map(|v| (v * 100.0).round() / 100.0)).collect::<Vec<_>>()
    );
    println!("core porosity {:.2}", rocks.core_porosity());
    let pos = rocks.fragment_positions();
    let centre_band = pos.iter().filter(|p| p[1].abs() < half).count();
    println!("{centre_band} of {} centres within the bucket's width of the centre line", pos.len());
    // Surface profile over the bucket's width: highest fragment centre per 0.25 m of x.
    for b in -2..48 {
        let (x0, x1) = (b as f64 * 0.25, (b + 1) as f64 * 0.25);
        let zs: Vec<f64> = pos.iter().filter(|p| p[0] >= x0 && p[0] < x1 && p[1].abs() < half).map(|p| p[2]).collect();
        let top = zs.iter().cloned().fold(f64::NAN, f64::max);
        println!("x {x0:5.2}: {:4} centres, highest {top:5.2} m", zs.len());
    }
    let t1 = Instant::now();
    let gear = Gear::Forward(1);
    let mut sim = 0.0;
    for i in 0..120 {
        let cmd = if i < 60 {
            Command { throttle: 1.0, gear, ..Command::default() }
        } else {
            Command { throttle: 1.0, gear, bucket: 1.0, boom: 0.3, ..Command::default() }
        };
        let r = *plant.step(&cmd, 0.1).unwrap();
        sim += 0.1;
        let t = plant.truth();
        let rp = plant.pile().rocks().unwrap();
        if i % 5 == 4 {
            println!(
                "t {:5.1} x {:6.2} lip ({:5.2},{:5.2}) v {:5.2} pile {:9.0} N boom {:9.0} bucket {:9.0} fS {:9.0} payload {:7.0} kg ({} frags) awake {} weighed {:7.0}",
                r.time_s,
                t.machine_x_m,
                t.lip_x_m,
                t.lip_z_m,
                t.machine_speed_mps,
                t.pile_force_n,
                t.boom_force_n,
                t.bucket_force_n,
                r.boom_force,
                t.payload_kg,
                rp.contents().0,
                rp.awake_fragments(),
                r.payload_estimate_kg
            );
        }
    }
    let wall = t1.elapsed().as_secs_f64();
    println!("{sim:.1} s simulated in {wall:.2} s: {:.1}x real time", sim / wall);
}
