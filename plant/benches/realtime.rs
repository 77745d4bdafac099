//! Real-time factor of the plant: simulated seconds per wall-clock second for a 30 s
//! dig on one core (drive in, curl at full valve once the boom force rises, lift),
//! for both presets (each at its default step, the ST14 also at 2 ms and the R520S
//! at 4 ms), and each machine's plant with Newton's supply solve and free-air steps
//! (ST14 5 ms x 4, R520S 4 ms x 2, the envs' current settings), with the median
//! over repeated runs. Each run is taken twice in
//! alternation, with steps at rest (`plant/src/rest.rs`, the default) and with every
//! step taken whole, so what resting adds shows beside the share of the dig it
//! rests: the ST14 holds its boom against the stop for the dig's last seconds, the
//! R520S's boom sinks over its relief in the pile and never rests. Also the memory
//! one plant instance takes. Run: `cargo bench -p loader-gym-plant --bench realtime`; the rock
//! pile has its own bench, `rocks`.

use std::time::Instant;

use loader_gym_plant::{AnyPile, Plant, PlantParams, PressureSolve, machine_preset, pile_preset};

const SIM_S: f64 = 30.0;
const CONTROL_DT: f64 = 0.02;
const RUNS: usize = 21;

mod common;
use common::{median, scripted_dig};

fn main() {
    println!(
        "plant real-time factor, {SIM_S} s dig, {RUNS} runs each, one core: each machine's default plant, other steps, and its current ids' plant"
    );
    println!(
        "| machine | pile | plant | dt ms | physics steps | steps at rest | wall ms (median) | wall ms (min) | real-time factor (median) | every step whole: real-time factor (median) | payload kg |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    // Each machine at its default step; the ST14 also at 2 ms, like the R520S, and
    // the R520S also at 4 ms; then each with Newton's solve and free-air steps:
    // (step, free-air steps, Newton's solve).
    for (machine, pile, ids, dt, free_air, newton) in [
        ("st14", "drift165_granite", "default", None, None, false),
        ("st14", "drift165_granite", "default", Some(0.002), None, false),
        ("r520s", "queens_limestone", "default", None, None, false),
        ("r520s", "queens_limestone", "default", Some(0.004), None, false),
        ("st14", "drift165_granite", "Newton, free-air x4", None, Some(4), true),
        ("r520s", "queens_limestone", "Newton, free-air x2", Some(0.004), Some(2), true),
    ] {
        let mut params = PlantParams::new(machine_preset(machine).unwrap(), pile_preset(pile).unwrap());
        if let Some(dt) = dt {
            params.dt_s = dt;
        }
        if let Some(k) = free_air {
            params.free_air_steps = k;
        }
        if newton {
            params.pressure_solve = PressureSolve::Newton;
        }
        let steps = (SIM_S / params.dt_s).round() as u64;
        let mut plant = Plant::new(params, 1).unwrap();
        let (mut walls, mut whole) = (Vec::new(), Vec::new());
        let (mut payload, mut rested) = (0.0, 0);
        for run in 0..RUNS {
            for rest in [true, false] {
                plant.set_rest(rest);
                plant.reset(run as u64);
                let t0 = Instant::now();
                payload = std::hint::black_box(scripted_dig(&mut plant, SIM_S, CONTROL_DT, |_| {}));
                let wall = t0.elapsed().as_secs_f64();
                if rest {
                    walls.push(wall);
                    rested = plant.rest_steps();
                } else {
                    whole.push(wall);
                }
            }
        }
        let med = median(walls.clone());
        let min = walls.iter().cloned().fold(f64::INFINITY, f64::min);
        println!(
            "| {machine} | {pile} | {ids} | {} | {steps} | {rested} | {:.2} | {:.2} | {:.0}x | {:.0}x | {payload:.0} |",
            plant.params().dt_s * 1e3,
            med * 1e3,
            min * 1e3,
            SIM_S / med,
            SIM_S / median(whole)
        );
    }
    let params = PlantParams::new(machine_preset("st14").unwrap(), pile_preset("drift165_granite").unwrap());
    let plant = Plant::new(params, 1).unwrap();
    let inline = std::mem::size_of_val(&plant);
    // Heap: the shared PlantParams (one per configuration, shared by every plant of it)
    // and the pile's copy of its parameters.
    let params_heap = std::mem::size_of_val(&**plant.shared_params()) + plant.params().machine.drivetrain.forward_gears.len() * 16 + 64;
    let AnyPile::Reduced(pile) = plant.pile() else { unreachable!("the default pile model is the reduced pile") };
    let pile_heap = std::mem::size_of_val(pile.params()) + pile.params().name.len();
    println!();
    println!("memory per plant: {inline} B inline + {pile_heap} B pile parameters; shared parameters {params_heap} B per configuration");
}
