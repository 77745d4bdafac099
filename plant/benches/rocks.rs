//! Real-time factor of the piles with bodies on one core: the ST14 digging Drift 165
//! granite, a scripted 12 s dig (drive in, curl at full valve once the boom force
//! rises, lift), median over runs. The rigid-fragment pile with the defaults
//! (fragments beyond 8 m frozen, resting fragments may sleep), with every fragment
//! awake and unfrozen, and that with one solver substep; the multiscale pile with its
//! defaults, all awake, and all awake with the coarse layer resolved in fragments a
//! third of the field's size (over 1,000 bodies), and that at a physics step of the
//! ST14's sensor period (20 ms, 50 Hz); the multiscale pile with its coarse layer as
//! spheres on the plant's own solver (`coarse_solver = "spheres"`), at the field's
//! sizes and at x0.34, all awake; the reduced pile on the same dig
//! for comparison. Also memory per env: the heap a plant holds beyond the shared
//! snapshots, counted by the bench's allocator.
//! Run: `cargo bench -p loader-gym-plant --bench rocks`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use loader_gym_plant::pile::CoarseSolver;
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
        if let Some(n) = awake_bodies(p) {
            awake.push(n);
        }
    });
    awake.sort();
    (payload, awake.get(awake.len() / 2).copied().unwrap_or(0))
}

fn awake_bodies(p: &Plant) -> Option<usize> {
    p.pile().rocks().map(|r| r.awake_fragments()).or_else(|| p.pile().multiscale().map(|m| m.awake_fragments()))
}

fn bodies(p: &Plant) -> Option<usize> {
    p.pile().rocks().map(|r| r.fragment_count()).or_else(|| p.pile().multiscale().map(|m| m.fragment_count()))
}

/// The system allocator, counting the bytes live on the heap.
struct Counting;

/// Bytes allocated and not yet freed.
static LIVE: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc`, passed on.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            LIVE.fetch_add(layout.size(), Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: `p` came from `alloc` or `realloc` with this layout.
        unsafe { System.dealloc(p, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract for `realloc`, passed on.
        let q = unsafe { System.realloc(p, layout, new_size) };
        if !q.is_null() {
            LIVE.fetch_add(new_size, Ordering::Relaxed);
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        }
        q
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn live_bytes() -> f64 {
    LIVE.load(Ordering::Relaxed) as f64
}

fn params(model: PileModel, all_awake: bool, physics_dt_s: f64, substeps: usize, body_size_scale: f64, spheres: bool) -> PlantParams {
    let mut p = PlantParams::new(machine_preset("st14").unwrap(), pile_preset("drift165_granite").unwrap());
    p.pile_model = model;
    if spheres {
        p.multiscale.coarse_solver = CoarseSolver::Spheres;
    }
    p.rocks.physics_dt_s = physics_dt_s;
    p.rocks.substeps = substeps;
    p.multiscale.body_size_scale = body_size_scale;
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
    for (name, model, all_awake, dt, substeps, scale, spheres) in [
        ("reduced", PileModel::Reduced, false, 0.01, 2, 1.0, false),
        ("rocks (defaults)", PileModel::Rocks, false, 0.01, 2, 1.0, false),
        ("rocks, all awake", PileModel::Rocks, true, 0.01, 2, 1.0, false),
        ("rocks, all awake, 1 substep", PileModel::Rocks, true, 0.01, 1, 1.0, false),
        ("multiscale (defaults)", PileModel::Multiscale, false, 0.01, 2, 1.0, false),
        ("multiscale, all awake", PileModel::Multiscale, true, 0.01, 2, 1.0, false),
        ("multiscale, all awake, fragments x0.34", PileModel::Multiscale, true, 0.01, 2, 0.34, false),
        // The ST14's sensors sample at 50 Hz: one physics step per sample.
        ("multiscale, all awake, fragments x0.34, physics at the sensors' 50 Hz", PileModel::Multiscale, true, 0.02, 2, 0.34, false),
        ("multiscale, spheres", PileModel::Multiscale, false, 0.01, 2, 1.0, true),
        ("multiscale, spheres, all awake, fragments x0.34", PileModel::Multiscale, true, 0.01, 2, 0.34, true),
    ] {
        let p = params(model, all_awake, dt, substeps, scale, spheres);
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
        let (frags, physics) = match bodies(&plant) {
            Some(n) => (n.to_string(), format!("{:.0} x {}", p.rocks.physics_dt_s * 1e3, p.rocks.substeps)),
            None => ("-".into(), "-".into()),
        };
        println!(
            "| {name} | {frags} | {} | {:.0} | {physics} | {:.0} | {:.1}x | {payload:.0} |",
            if model == PileModel::Reduced { "-".into() } else { awake.to_string() },
            p.dt_s * 1e3,
            med * 1e3,
            SIM_S / med
        );
    }
    // Memory per env: the heap each further plant takes, once a plant of each seed
    // has built every snapshot the seeds pick (they are shared).
    println!();
    for (name, model, spheres, scale) in [
        ("multiscale", PileModel::Multiscale, false, 1.0),
        ("multiscale, fragments x0.34", PileModel::Multiscale, false, 0.34),
        ("multiscale (spheres)", PileModel::Multiscale, true, 1.0),
        ("multiscale (spheres), fragments x0.34", PileModel::Multiscale, true, 0.34),
        ("rock-pile", PileModel::Rocks, false, 1.0),
    ] {
        let n = 8;
        let p = params(model, false, 0.01, 2, scale, spheres);
        let first: Vec<Plant> = (0..n).map(|i| Plant::new(p.clone(), i).unwrap()).collect();
        let before = live_bytes();
        let plants: Vec<Plant> = (0..n).map(|i| Plant::new(p.clone(), i).unwrap()).collect();
        let after = live_bytes();
        println!(
            "memory per {name} env: {:.2} MB (heap held by each of {n} more plants; the snapshots are shared)",
            (after - before) / n as f64 / 1e6
        );
        drop((first, plants));
    }
}
