//! The multiscale pile: built at the preset's height, face and bulk density; at rest
//! it stays at rest; a dig conserves the continuum's material (what leaves the pile is
//! in the bucket); an oversize boulder concentrates the reaction on the bucket; the
//! same seed gives the same trajectory bit for bit. Each for both coarse-layer
//! solvers (rapier's hulls and the plant's spheres). One seed family keeps the builds
//! (once per test process) short.

use std::sync::Arc;

mod common;
use common::{body_params, displacements};
use loader_gym_plant::pile::rocks::BucketShape;
use loader_gym_plant::pile::{CoarseSolver, Coupling, Pile, Sweep};
use loader_gym_plant::{Command, Gear, JamParams, MultiscalePile, PileModel, PileParams, Plant, PlantParams};
use nalgebra::Vector2;

const PILES: [(&str, &str); 2] = [("st14", "drift165_granite"), ("r520s", "queens_limestone")];

const SOLVERS: [CoarseSolver; 2] = [CoarseSolver::Rapier, CoarseSolver::Spheres];

/// Each solver on both piles at the field's fragment sizes, and the spheres on the
/// ST14's pile at the speed bench's x0.34 (1,019 bodies): (solver, size scale,
/// machine, pile).
fn piles() -> Vec<(CoarseSolver, f64, &'static str, &'static str)> {
    let mut v: Vec<_> = SOLVERS.into_iter().flat_map(|s| PILES.map(|(m, p)| (s, 1.0, m, p))).collect();
    v.push((CoarseSolver::Spheres, 0.34, "st14", "drift165_granite"));
    v
}

/// A level bucket moved from `from` to `to` over `dt_s` with no room in it, so only
/// the pile's reaction is at stake.
fn level(from: Vector2<f64>, to: Vector2<f64>, shape: &BucketShape, dt_s: f64) -> Sweep {
    Sweep {
        lip_from: from,
        lip_to: to,
        floor_dir: Vector2::new(1.0, 0.0),
        floor_dir_from: Vector2::new(1.0, 0.0),
        curl_arc_m: 0.0,
        width_m: shape.width_m,
        opening_height_m: shape.height_m,
        room_m3: 0.0,
        dt_s,
    }
}

fn params(machine: &str, pile: &str, solver: CoarseSolver) -> PlantParams {
    let mut p = body_params(machine, pile, PileModel::Multiscale);
    p.multiscale.coarse_solver = solver;
    p
}

#[test]
fn the_pile_is_built_at_the_presets_height_face_and_bulk_density() {
    for (solver, scale, machine, pile) in piles() {
        let mut p = params(machine, pile, solver);
        p.multiscale.body_size_scale = scale;
        let machine = format!("{machine} ({solver:?}, sizes x{scale})");
        let plant = Plant::new(p.clone(), 1).unwrap();
        let b = plant.pile().multiscale().unwrap().built();
        let preset_density = p.pile.rock_density_kg_m3 * (1.0 - p.pile.porosity);
        let face_deg = b.face_slope.atan().to_degrees();
        assert!((b.height_m / p.pile.height_m - 1.0).abs() < 0.08, "{machine}: height {:.2} m vs {:.2}", b.height_m, p.pile.height_m);
        assert!((face_deg - p.pile.face_angle_rad.to_degrees()).abs() < 6.0, "{machine}: face {face_deg:.1} deg");
        assert!(
            (b.bulk_density_kg_m3 / preset_density - 1.0).abs() < 0.08,
            "{machine}: bulk density {:.0} vs {preset_density:.0}",
            b.bulk_density_kg_m3
        );
        // Most of the mass is in the continuum: the fines and small fragments.
        assert!(b.body_mass_share > 0.02 && b.body_mass_share < 0.5, "{machine}: fragments {:.2} of the mass", b.body_mass_share);
    }
}

#[test]
fn a_settled_pile_left_alone_stays_at_rest() {
    for (solver, scale, machine, pile) in piles() {
        // The machine parked 3 m from the toe (clear of the strays in front of it),
        // nothing commanded, for 3 s; each episode's fragments with their own
        // densities and friction (the layer resettles under them at reset).
        let mut p = params(machine, pile, solver);
        p.multiscale.body_size_scale = scale;
        p.initial.lip_to_toe_m = 3.0;
        let mut plant = Plant::new(p, 1).unwrap();
        for seed in 1..=4 {
            plant.reset(seed);
            let ms = plant.pile().multiscale().unwrap();
            let (before, volume) = (ms.fragment_positions(), ms.continuum().volume_m3());
            let mut at_2s = Vec::new();
            for k in 0..30 {
                plant.step(&Command::default(), 0.1).unwrap();
                if k == 19 {
                    at_2s = plant.pile().multiscale().unwrap().fragment_positions();
                }
            }
            let ms = plant.pile().multiscale().unwrap();
            let after = ms.fragment_positions();
            let d = displacements(&before, &after);
            let (median, p99, max) = (d[d.len() / 2], d[d.len() * 99 / 100], d[d.len() - 1]);
            // Nothing creeps or flies: over the 3 s, and over the last second, when
            // nothing may still be travelling. (Travel, not the speed at the end: a
            // small fragment wedged on the face can wobble in place at a few cm/s.)
            let at = format!("{machine} ({solver:?}, sizes x{scale}), seed {seed} (resettled {:.1} s)", ms.resettled_s());
            assert!(median < 2e-4 && p99 < 5e-3 && max < 0.1, "{at}: displacement median {median} p99 {p99} max {max} m");
            let last = displacements(&at_2s, &after);
            assert!(last[last.len() - 1] < 0.03, "{at}: a fragment travelled {} m in the last second", last[last.len() - 1]);
            assert_eq!(ms.continuum().volume_m3(), volume, "{at}: the continuum moved untouched");
        }
    }
}

#[test]
fn a_dig_conserves_the_continuum_and_fills_the_bucket() {
    for solver in SOLVERS {
        dig_conserves(solver);
    }
}

fn dig_conserves(solver: CoarseSolver) {
    let mut plant = Plant::new(params("st14", "drift165_granite", solver), 5).unwrap();
    let volume = plant.pile().multiscale().unwrap().continuum().volume_m3();
    let stroke = plant.params().machine.bucket_cylinder.stroke_m;
    for i in 0..200 {
        let r = *plant.readings();
        let curl = if i > 40 && r.bucket_extension_m < 0.9 * stroke { 1.0 } else { 0.0 };
        plant.step(&Command { throttle: 1.0, gear: Gear::Forward(1), bucket: curl, ..Command::default() }, 0.05).unwrap();
    }
    let ms = plant.pile().multiscale().unwrap();
    let (_, fragments_kg, continuum_in) = ms.contents();
    assert!(continuum_in > 1.0, "{solver:?}: only {continuum_in:.2} m^3 of the continuum entered the bucket");
    assert!((ms.continuum().volume_m3() + continuum_in - volume).abs() < 1e-6 * volume, "{solver:?}: material appeared or vanished");
    let truth = plant.truth();
    assert!(truth.payload_kg >= fragments_kg, "{solver:?}: payload {} kg below the fragments' {fragments_kg} kg", truth.payload_kg);
}

#[test]
fn an_oversize_boulder_concentrates_the_reaction_on_the_bucket() {
    for (solver, scale, _, _) in piles().into_iter().filter(|c| c.2 == "st14") {
        boulder_concentrates(solver, scale);
    }
}

fn boulder_concentrates(solver: CoarseSolver, scale: f64) {
    let mut p = params("st14", "drift165_granite", solver);
    p.multiscale.body_size_scale = scale;
    p.pile.oversize_mean_count = 4.0;
    let shape = p.rock_bucket();
    let dt = p.rocks.physics_dt_s;
    let make = |seed| {
        MultiscalePile::new(
            Arc::new(p.pile.clone()),
            Arc::new(p.rocks.clone()),
            Arc::new(p.multiscale.clone()),
            shape,
            dt,
            seed,
            p.machine.bucket.heaped_volume_m3,
        )
    };
    // A seed whose pile has a boulder within a third of the bucket's width of the
    // centre line, where the bucket ploughs.
    let (mut pile, target) = (1..20)
        .find_map(|seed| {
            let pile = make(seed);
            let t = pile.oversize_positions().into_iter().find(|o| o[1].abs() < 0.3 * shape.width_m)?;
            Some((pile, t))
        })
        .expect("a pile with a boulder in the bucket's path");
    // Plough level at 0.5 m/s, lip 0.3 m below the boulder's centre, with no room
    // in the bucket so that only the reaction is at stake.
    let z = (target[2] - 0.3).max(0.05);
    let steps = ((target[0] + 0.5 + 2.0) / (0.5 * dt)).ceil() as usize;
    let mut trace = Vec::new();
    for i in 0..steps {
        let x = |k: usize| -2.0 + 0.5 * dt * k as f64;
        pile.capture(&level(Vector2::new(x(i), z), Vector2::new(x(i + 1), z), &shape, 0.002));
        let eng = pile.engagement(Vector2::new(x(i + 1), z), shape.width_m);
        let Coupling::Combined(_, w) = eng.coupling else { panic!("the multiscale pile couples laws and a measured reaction") };
        trace.push((x(i + 1), eng.oversize, w.force.norm()));
    }
    let first = trace
        .iter()
        .position(|t| t.1)
        .unwrap_or_else(|| panic!("{solver:?} x{scale}: the bucket ploughed to the boulder without touching it"));
    assert!(trace[..first].iter().all(|t| !t.1));
    let mut before: Vec<f64> = trace[..first].iter().filter(|t| t.0 > 0.0).map(|t| t.2).collect();
    before.sort_by(f64::total_cmp);
    let typical = before.get(before.len() * 9 / 10).copied().unwrap_or(0.0);
    let peak = trace[first..].iter().filter(|t| t.1).map(|t| t.2).fold(0.0, f64::max);
    assert!(
        peak > 2.0 * typical.max(1e3),
        "{solver:?} x{scale}: boulder at {target:?}: peak {peak:.0} N against the ordinary 90th percentile {typical:.0} N"
    );
}

#[test]
fn the_same_seed_and_commands_give_the_same_trajectory_bit_for_bit() {
    for solver in SOLVERS {
        same_trajectory(solver);
    }
}

fn same_trajectory(solver: CoarseSolver) {
    let params = params("st14", "drift165_granite", solver);
    let run = |seed: u64| {
        let mut plant = Plant::new(params.clone(), seed).unwrap();
        let mut bits = Vec::new();
        for i in 0..80 {
            let cmd = Command { throttle: 1.0, gear: Gear::Forward(1), bucket: if i > 30 { 1.0 } else { 0.0 }, ..Command::default() };
            let r = *plant.step(&cmd, 0.05).unwrap();
            let t = plant.truth();
            bits.extend([r.boom_force.to_bits(), t.pile_force_n.to_bits(), t.payload_kg.to_bits(), t.bucket_extension_m.to_bits()]);
        }
        bits.push(plant.pile().multiscale().unwrap().continuum().volume_m3().to_bits());
        bits
    };
    let a = run(11);
    assert_eq!(a, run(11), "{solver:?}");
    assert_ne!(a, run(12), "{solver:?}: another seed gives another pile");
}

#[test]
fn a_sphere_layer_bucket_driven_far_from_the_pile_touches_nothing() {
    let p = params("st14", "drift165_granite", CoarseSolver::Spheres);
    let shape = p.rock_bucket();
    let mut pile = MultiscalePile::new(
        Arc::new(p.pile.clone()),
        Arc::new(p.rocks.clone()),
        Arc::new(p.multiscale.clone()),
        shape,
        p.rocks.physics_dt_s,
        1,
        p.machine.bucket.heaped_volume_m3,
    );
    // A machine reversed 20 km away (and a lip the hydraulics could never give):
    // the plates wait parked, nothing is touched, nothing fails.
    for lip in [Vector2::new(-20_000.0, 1.0), Vector2::new(f64::NAN, 1.0), Vector2::new(-1.0, 0.5)] {
        pile.capture(&level(lip, lip, &shape, 0.002));
        let eng = pile.engagement(Vector2::new(-1.0, 0.5), shape.width_m);
        let Coupling::Combined(_, w) = eng.coupling else { panic!("the multiscale pile couples laws and a measured reaction") };
        assert_eq!(w.force.norm(), 0.0, "lip at {lip:?}: {w:?}");
    }
}

/// The continuum's laws are the reduced pile's, jams included: ploughing the same
/// path, a pile with jams resists the curl by a fragment's strength more once the
/// lip reaches the first site, and exactly as much before.
#[test]
fn the_continuum_jams_the_curl_as_the_reduced_pile_does() {
    let p = params("r520s", "queens_limestone", CoarseSolver::Spheres);
    let shape = p.rock_bucket();
    // A jam every 5 cm that neither weakens nor clears: the first site holds on.
    let jam = JamParams { spacing_m: 0.05, point_load_index_pa: 4e6, strength_log_sd: 0.0, creep_time_s: 600.0, release_sizes: 10.0 };
    let curl = |jam: Option<JamParams>| {
        let pile_params = PileParams { jam, ..p.pile.clone() };
        let mut pile = MultiscalePile::new(
            Arc::new(pile_params),
            Arc::new(p.rocks.clone()),
            Arc::new(p.multiscale.clone()),
            shape,
            p.rocks.physics_dt_s,
            1,
            p.machine.bucket.heaped_volume_m3,
        );
        let dt = 0.002;
        (0..1000)
            .map(|i| {
                let x = |k: usize| -0.5 + 0.5 * dt * k as f64;
                pile.capture(&level(Vector2::new(x(i), 0.1), Vector2::new(x(i + 1), 0.1), &shape, dt));
                match pile.engagement(Vector2::new(x(i + 1), 0.1), shape.width_m).coupling {
                    Coupling::Combined(l, _) => l.curl_resistance_n,
                    _ => panic!("the multiscale pile couples laws and a measured reaction"),
                }
            })
            .collect::<Vec<f64>>()
    };
    let (with, without) = (curl(Some(jam)), curl(None));
    let first = with.iter().zip(&without).position(|(a, b)| a != b).expect("the lip met a jam");
    assert!(without[..first].iter().any(|r| *r > 0.0), "the lip was in the material before the jam");
    let strength = jam.fragment_strength_n(0.3 * p.pile.fragment_size_m);
    assert!(with.iter().zip(&without).skip(first).all(|(a, b)| a - b > strength), "a jam adds at least a small fragment's strength");
}
