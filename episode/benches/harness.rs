//! Harness throughput: full ALC digs (entry pose to weighing) per second, ST14 Case 3
//! on the reduced Drift 165 granite pile, on 1 and 2 threads, median of 5 runs of
//! 1,000 digs each. Run: `cargo bench -p loader-gym-episode --bench harness`.

use std::sync::Arc;
use std::time::Instant;

use loader_gym_controllers::{Alc, Summary, alc_preset};
use loader_gym_episode::{EpisodeOptions, run_batch};
use loader_gym_plant::{PlantParams, pile_preset, st14};

fn main() {
    let m = st14();
    let p = alc_preset(&m, "case3").unwrap();
    let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: false, randomisation: None };
    let alc = Alc::new(p);
    let params = Arc::new(PlantParams::new(m, pile_preset("drift165_granite").unwrap()));
    let seeds: Vec<u64> = (0..1000).collect();
    println!("ALC harness, ST14 case3 on drift165_granite, 1,000 full digs per run, median of 5 runs");
    println!("| threads | wall s (median) | digs/s | simulated s per dig | success rate |");
    println!("|---|---|---|---|---|");
    for threads in [1, 2] {
        let mut walls = Vec::new();
        let mut summary = None;
        let mut sim = 0.0;
        for _ in 0..5 {
            let t0 = Instant::now();
            let eps = run_batch(&params, &alc, &seeds, threads, &opts);
            walls.push(t0.elapsed().as_secs_f64());
            sim = eps.iter().map(|e| e.metrics.dig_time_s.unwrap_or(0.0)).sum::<f64>();
            summary = Some(Summary::of(&eps.into_iter().map(|e| e.metrics).collect::<Vec<_>>()));
        }
        walls.sort_by(f64::total_cmp);
        let med = walls[2];
        let s = summary.unwrap();
        let _ = sim;
        println!("| {threads} | {med:.3} | {:.0} | td {:.1} | {:.3} |", 1000.0 / med, s.dig_time_s.mean, s.success_rate);
    }
}
