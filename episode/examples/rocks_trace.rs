//! Prints one ALC episode on the rock pile, every quarter second: phase, lip, pitch,
//! pile reaction, oversize contact and payload; extra `key=value` arguments override
//! rock parameters (max_fragments, side, top, friction, rolling, substeps, settling,
//! settle_s).
//! `cargo run --release -p loader-gym-episode --example rocks_trace -- r520s queens_limestone SEED [rocks|reduced] [POLICY] [key=value ...]`
use std::sync::Arc;

use loader_gym_controllers::*;
use loader_gym_episode::*;
use loader_gym_plant::{PileModel, PlantParams, machine_preset, pile_preset};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let m = machine_preset(&a[1]).unwrap();
    let seed: u64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut pp = PlantParams::new(m.clone(), pile_preset(&a[2]).unwrap());
    pp.pile_model = if a.get(4).map(|s| s.as_str()) == Some("reduced") { PileModel::Reduced } else { PileModel::Rocks };
    for kv in a.iter().skip(6) {
        let (k, v) = kv.split_once('=').unwrap();
        let v: f64 = v.parse().unwrap();
        match k {
            "max_fragments" => pp.rocks.max_fragments = v as usize,
            "side" => pp.rocks.side_clearance_widths = v,
            "top" => pp.rocks.top_length_widths = v,
            "friction" => pp.rocks.rock_friction = v,
            "rolling" => pp.rocks.rolling_damping_per_s = v,
            "substeps" => pp.rocks.substeps = v as usize,
            "settling" => pp.rocks.settling_friction = v,
            "settle_s" => pp.rocks.settle_s = v,
            _ => panic!("unknown key {k}"),
        }
    }
    let p = alc_preset(&m, a.get(5).map(|s| s.as_str()).unwrap_or(if m.name == "r520s" { "case2" } else { "case3" })).unwrap();
    let dt = p.control_period_s;
    let mut sim = Simulator::new(Arc::new(pp), Alc::new(p), dt, seed).unwrap();
    sim.reset(seed);
    if let Some(r) = sim.plant().pile().rocks() {
        let core = r.core_porosity();
        println!(
            "pile: {} fragments x{:.2}, height {:.2} m, face {:.1} deg, porosity {core:.2} (core) {:.2} (surface), settled {}",
            r.fragment_count(),
            r.coarse_grain(),
            r.height_m(),
            r.face_angle_rad().to_degrees(),
            r.porosity(),
            sim.truth().settled
        );
    }
    let mut next = 0.0;
    while sim.time() < 40.0 {
        let cmd = sim.act();
        let phase = sim.phase();
        if sim.time() >= next {
            next += 0.25;
            let t = sim.truth();
            let (n, kg) = sim.plant().pile().rocks().map(|p| p.contents()).unwrap_or((0, t.payload_kg));
            println!(
                "{:5.2} {:?} x {:6.2} lip ({:5.2},{:5.2}) pitch {:5.1} fS {:8.0} curl {:8.0} in {:5} os {:5} n {:3} kg {:6.0} boomF {:8.0} lift {:5.2} curl {:5.2} thr {:5.2}",
                sim.time(),
                phase,
                t.machine_x_m,
                t.lip_x_m,
                t.lip_z_m,
                t.bucket_pitch_rad.to_degrees(),
                t.pile_force_n,
                t.curl_force_n,
                t.in_pile,
                t.oversize_contact,
                n,
                kg,
                t.boom_force_n,
                cmd.boom,
                cmd.bucket,
                cmd.throttle
            );
        }
        if phase == Phase::Done {
            break;
        }
        if sim.step(&cmd).is_err() {
            break;
        }
    }
}
