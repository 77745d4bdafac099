//! Frame time: building a plant's `View` and drawing it, mid-dig, for each machine
//! on the reduced pile and the ST14 on the rock pile, at the default size and at
//! twice it. Prints a table of the median and spread over rounds.
//!
//! `cargo bench -p loader-gym-render --bench frame`

use std::sync::Arc;
use std::time::Instant;

use loader_gym_controllers::{Alc, alc_preset};
use loader_gym_episode::{Simulator, StudySetup};
use loader_gym_plant::{PileModel, View};
use loader_gym_render::{Size, draw};

const ROUNDS: usize = 7;
const FRAMES: usize = 60;

fn mid_dig(machine: &str, pile_model: &str) -> Simulator<Alc> {
    let setup = StudySetup::named(machine).unwrap();
    let p = setup.plant_params(PileModel::from_name(pile_model).unwrap());
    let alc = alc_preset(&p.machine, setup.alc).unwrap();
    let period = alc.control_period_s;
    let mut sim = Simulator::new(Arc::new(p), Alc::new(alc), period, 3).unwrap();
    // Into the pile and a few seconds of digging.
    let mut dug = 0.0;
    while dug < 3.0 && sim.time() < 60.0 {
        let cmd = sim.act();
        sim.step(&cmd).unwrap();
        if sim.phase().is_digging() {
            dug += period;
        }
    }
    sim
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    println!("host load average: {}", std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim());
    println!("frame time [us], median (min-max) over {ROUNDS} rounds of {FRAMES} frames\n");
    println!("| plant | fragments | size | view | draw | rgb | total |");
    println!("|---|---|---|---|---|---|---|");
    for (machine, model) in [("st14", "reduced"), ("r520s", "reduced"), ("st14", "rocks")] {
        let sim = mid_dig(machine, model);
        let plant = sim.plant();
        for size in [Size::DEFAULT, Size::new(960, 480).unwrap()] {
            let mut rows: [Vec<f64>; 3] = Default::default();
            let mut view = View::default();
            for _ in 0..ROUNDS {
                let t = Instant::now();
                for _ in 0..FRAMES {
                    view = std::hint::black_box(plant.view());
                }
                rows[0].push(t.elapsed().as_secs_f64() * 1e6 / FRAMES as f64);
                let t = Instant::now();
                let mut frame = draw(&view, size);
                for _ in 1..FRAMES {
                    frame = std::hint::black_box(draw(&view, size));
                }
                rows[1].push(t.elapsed().as_secs_f64() * 1e6 / FRAMES as f64);
                let t = Instant::now();
                for _ in 0..FRAMES {
                    std::hint::black_box(frame.rgb());
                }
                rows[2].push(t.elapsed().as_secs_f64() * 1e6 / FRAMES as f64);
            }
            let cell = |v: &Vec<f64>| {
                let (lo, hi) = v.iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
                format!("{:.0} ({:.0}-{:.0})", median(v.clone()), lo, hi)
            };
            let total: Vec<f64> = (0..ROUNDS).map(|k| rows[0][k] + rows[1][k] + rows[2][k]).collect();
            println!(
                "| {machine} {model} | {} | {}x{} | {} | {} | {} | {} |",
                view.fragments.len(),
                size.width,
                size.height,
                cell(&rows[0]),
                cell(&rows[1]),
                cell(&rows[2]),
                cell(&total)
            );
        }
    }
}
