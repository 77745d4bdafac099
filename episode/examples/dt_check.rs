//! The evidence for a physics step (`default_dt`, or another a config asks for):
//! every ALC policy of a machine over the same seeds at several
//! physics steps, each with its free-air steps, Newton's pressure search. Per step:
//! success rate, mean td, Wd and Md with their standard errors; and paired with the
//! first (finest) step, seed by seed: how many seeds succeed at one step and fail at
//! the other, and the mean change of td and Md over the seeds that succeed at both.
//! The R520S's digs are sensitive to small changes (one seed's dig can go either
//! way), so means over few seeds move by more than the step moves them: use 1,000.
//! `cargo run --release -p loader-gym-episode --example dt_check -- r520s queens_limestone 1000 0.001:1,0.002:4,0.004:2`
//! (machine, pile, seeds, then `dt_s:free_air_steps` pairs; about 2 minutes on 2 cores).

use std::sync::Arc;

use loader_gym_controllers::{Alc, DigMetrics, Stat, Summary, alc_preset, policies_for};
use loader_gym_episode::{EpisodeOptions, run_batch};
use loader_gym_plant::{PlantParams, PressureSolve, machine_preset, pile_preset};

/// Mean and standard error of the mean.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Seeds that succeed at one step and fail at the other, and the paired changes of
/// td [s] and Md [kg] (mean, standard error) over the seeds that succeed at both.
fn paired(digs: &[DigMetrics], reference: &[DigMetrics]) -> (usize, (f64, f64), (f64, f64)) {
    let (mut flips, mut td, mut md) = (0, Vec::new(), Vec::new());
    for (d, r) in digs.iter().zip(reference) {
        flips += usize::from(d.success() != r.success());
        if d.success() && r.success() {
            if let (Some(a), Some(b)) = (d.dig_time_s, r.dig_time_s) {
                td.push(a - b);
            }
            if let (Some(a), Some(b)) = (d.payload_weighed_kg, r.payload_weighed_kg) {
                md.push(a - b);
            }
        }
    }
    (flips, mean_se(&td), mean_se(&md))
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let [_, machine, pile, seeds, steps] = &a[..] else {
        panic!("usage: dt_check MACHINE PILE SEEDS DT:FREE_AIR,DT:FREE_AIR,... (see the file's notes)");
    };
    let m = machine_preset(machine).expect("a machine preset");
    let seeds: Vec<u64> = (1..=seeds.parse().expect("a number of seeds")).collect();
    let steps: Vec<(f64, usize)> = steps
        .split(',')
        .map(|s| {
            let (dt, k) = s.split_once(':').expect("dt_s:free_air_steps");
            (dt.parse().expect("dt_s"), k.parse().expect("free_air_steps"))
        })
        .collect();
    let se = |s: &Stat| s.sd / (s.n as f64).sqrt();
    println!("{machine} on {pile}, seeds 1-{}, Newton's pressure search; paired columns against the first step", seeds.len());
    println!(
        "| policy | dt ms | free-air steps | success | td s ± se | Wd | Md kg ± se | seeds flipped | paired td change s ± se | paired Md change kg ± se |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for &policy in policies_for(&m) {
        let p = alc_preset(&m, policy).unwrap();
        let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: false, randomisation: None };
        let mut reference: Option<Vec<DigMetrics>> = None;
        for &(dt, k) in &steps {
            let mut pp = PlantParams::new(m.clone(), pile_preset(pile).expect("a pile preset"));
            (pp.dt_s, pp.free_air_steps, pp.pressure_solve) = (dt, k, PressureSolve::Newton);
            pp.validate().expect("a valid step");
            let digs: Vec<DigMetrics> =
                run_batch(&Arc::new(pp), &Alc::new(p.clone()), &seeds, 2, &opts).into_iter().map(|e| e.metrics).collect();
            let s = Summary::of(&digs);
            let against = match &reference {
                Some(r) => {
                    let (flips, (td, td_se), (md, md_se)) = paired(&digs, r);
                    format!("{flips} | {td:+.4} ± {td_se:.4} | {md:+.2} ± {md_se:.2}")
                }
                None => "- | - | -".into(),
            };
            println!(
                "| {policy} | {} | {k} | {:.3} | {:.3} ± {:.3} | {:.5e} | {:.1} ± {:.1} | {against} |",
                dt * 1e3,
                s.success_rate,
                s.dig_time_s.mean,
                se(&s.dig_time_s),
                s.dig_work.mean,
                s.payload_weighed_kg.mean,
                se(&s.payload_weighed_kg),
            );
            reference.get_or_insert(digs);
        }
    }
}
