//! Real-time factor of the rigid-fragment pile on one core: the ST14 digging Drift 165
//! granite (rapier3d), a scripted 12 s dig (drive in, curl at full valve once the
//! boom force rises, lift), median over runs: with the defaults (fragments beyond 8 m
//! frozen, resting fragments may sleep), with every fragment awake and unfrozen, and
//! that with one solver substep; the reduced pile on the same dig for comparison. Also memory per env, from the resident set of the process.
//! Run: `cargo bench -p loader-gym-plant --bench rocks`.

use std::time::Instant;

use loader_gym_plant::{PileModel, Plant, PlantParams, machine_preset, pile_preset};

const SIM_S: f64 = 12.0;
const CONTROL_DT: f64 = 0.05;
const RUNS: usize = 5;

mod common;
use common::{median, scripted_dig};

/// Runs the scripted dig; returns (payload kg, median awake fragments over the dig).
fn dig(plant: &mut Plant) -> (f64, usize) {
    let mut awake = Vec::new();
    let payload = scripted_dig(plant, SIM_S, CONTROL_DT, |p| {
        if let Some(rocks) = p.pile().rocks() {
            awake.push(rocks.awake_fragments());
        }
    });
    awake.sort();
    (payload, awake.get(awake.len() / 2).copied().unwrap_or(0))
}

fn resident_bytes() -> f64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    statm.split_whitespace().nth(1).and_then(|s| s.parse::<f64>().ok()).unwrap_or(0.0) * 4096.0
}

fn params(model: PileModel, all_awake: bool, substeps: usize) -> PlantParams {
    let mut p = PlantParams::new(machine_preset("st14").unwrap(), pile_preset("drift165_granite").unwrap());
    p.pile_model = model;
    p.rocks.substeps = substeps;
    if all_awake {
        // No sleeping and nothing frozen: every fragment is simulated all the time.
        p.rocks.sleep = false;
        p.rocks.freeze_beyond_m = 100.0;
    }
    let (boom, bucket) = p.machine.linkage.level_bucket_extensions(0.05);
    p.initial = loader_gym_plant::InitialParams { lip_to_toe_m: 1.0, boom_extension_m: boom, bucket_extension_m: bucket };
    p
}

fn main() {
    println!("ST14 on Drift 165 granite, {SIM_S} s scripted dig, {RUNS} runs each (seeds 0..), one core");
    println!(
        "| pile | fragments | awake (median over the dig) | plant dt ms | physics dt ms x substeps | wall ms (median) | real-time factor (median) | payload kg (last run) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (name, model, all_awake, substeps) in [
        ("reduced", PileModel::Reduced, false, 2),
        ("rocks (defaults)", PileModel::Rocks, false, 2),
        ("rocks, all awake", PileModel::Rocks, true, 2),
        ("rocks, all awake, 1 substep", PileModel::Rocks, true, 1),
    ] {
        let p = params(model, all_awake, substeps);
        let mut plant = Plant::new(p.clone(), 0).unwrap();
        let mut walls = Vec::new();
        let (mut payload, mut awake) = (0.0, 0);
        for run in 0..RUNS {
            plant.reset(run as u64);
            let t0 = Instant::now();
            (payload, awake) = std::hint::black_box(dig(&mut plant));
            walls.push(t0.elapsed().as_secs_f64());
        }
        let med = median(walls);
        let (frags, physics) = match plant.pile().rocks() {
            Some(r) => (r.fragment_count().to_string(), format!("{:.0} x {}", p.rocks.physics_dt_s * 1e3, p.rocks.substeps)),
            None => ("-".into(), "-".into()),
        };
        println!(
            "| {name} | {frags} | {} | {:.0} | {physics} | {:.0} | {:.1}x | {payload:.0} |",
            if model == PileModel::Rocks { awake.to_string() } else { "-".into() },
            p.dt_s * 1e3,
            med * 1e3,
            SIM_S / med
        );
    }
    // Memory per env: resident growth per additional rock-pile plant (snapshots already built).
    let p = params(PileModel::Rocks, false, 2);
    let first = Plant::new(p.clone(), 0).unwrap();
    let before = resident_bytes();
    let n = 8;
    let plants: Vec<Plant> = (0..n).map(|i| Plant::new(p.clone(), i).unwrap()).collect();
    let after = resident_bytes();
    println!();
    println!(
        "memory per rock-pile env: {:.1} MB (resident growth over {n} plants; the shared snapshots are built once per process)",
        (after - before) / n as f64 / 1e6
    );
    drop((first, plants));
}
