//! Calibration sweep for the R520S (how the presets' valve full scale, bypass closure
//! and deadband spread were chosen): valve full scale and bypass closure against the
//! field study's qualitative findings. Prints one line per setting.
//! `cargo run --release -p loader-gym-episode --example sweep_r520s -- VFULL CLOSED N [DEADBAND_SD [ENTRY_LIP_M]]`

use std::sync::Arc;

use loader_gym_controllers::*;
use loader_gym_episode::*;
use loader_gym_plant::{PlantParams, SupplyParams, pile_preset, r520s};

fn run(params: &Arc<PlantParams>, p: AlcParams, n: u64) -> Summary {
    let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: false, randomisation: None };
    let seeds: Vec<u64> = (1..=n).collect();
    let eps = run_batch(params, &Alc::new(p), &seeds, 2, &opts);
    Summary::of(&eps.into_iter().map(|e| e.metrics).collect::<Vec<_>>())
}

fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|s| s.parse().unwrap()).collect();
    let (vfull, closed, n) = (a[0], a[1], a[2] as u64);
    let mut m = r520s();
    if let Some(&sd) = a.get(3) {
        m.bucket_valve.deadband_sd = sd;
        m.boom_valve.deadband_sd = sd;
    }
    if let SupplyParams::OpenCentre { bypass_closed_at, .. } = &mut m.supply {
        *bypass_closed_at = closed;
    }
    let mut pp = PlantParams::new(m.clone(), pile_preset("queens_limestone").unwrap());
    pp.initial.lip_to_toe_m = 1.5;
    let params = Arc::new(pp);
    let with = |name: &str, f: &dyn Fn(&mut AlcParams)| {
        let mut p = alc_preset(&m, name).unwrap();
        if let DigLaw::Admittance { valve, .. } = &mut p.law {
            valve.full_scale_velocity_mps = vfull;
        }
        f(&mut p);
        p
    };
    let entry = |p: &mut AlcParams| {
        if let Some(&lip) = a.get(4) {
            p.entry_pose = entry_pose(&m, lip);
        }
    };
    let with = |name: &str, f: &dyn Fn(&mut AlcParams)| {
        let mut p = with(name, f);
        entry(&mut p);
        p
    };
    let sat = run(&params, with("saturated", &|_| {}), n);
    let c2 = run(&params, with("case2", &|_| {}), n);
    let c1 = run(&params, with("case1", &|_| {}), n);
    println!("vfull {vfull} closed {closed}");
    for (name, s) in [("saturated", &sat), ("case2", &c2), ("case1", &c1)] {
        println!(
            "  {name:9} ok {:.2} td {:.2}±{:.2} Md {:.0}±{:.0} cv {:.3} sat {:.2}",
            s.success_rate,
            s.dig_time_s.mean,
            s.dig_time_s.sd,
            s.payload_weighed_kg.mean,
            s.payload_weighed_kg.sd,
            s.payload_weighed_kg.sd / s.payload_weighed_kg.mean,
            s.saturation_fraction.mean
        );
    }
    for kp in [1e-5, 5e-6, 1e-6] {
        let s = run(
            &params,
            with("case1", &|p| {
                if let DigLaw::Admittance { law: AdmittanceLaw::OneSidedP { kp: k, .. }, .. } = &mut p.law {
                    *k = kp
                }
            }),
            n.min(10),
        );
        println!("  case1 kp {kp:e}: ok {:.2} td {:.2} sat {:.2}", s.success_rate, s.dig_time_s.mean, s.saturation_fraction.mean);
    }
}
