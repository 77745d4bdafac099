//! Speed probe for the rock pile's speed target (#19): how fast the plant's sphere
//! contact solver (`pile::spheres::SphereWorld`) steps about 1,000 rigid spheres,
//! side by side with rapier3d stepping the same spheres (balls) from the same pour,
//! in alternating rounds on one core. The multiscale pile's 1,019 hulls on their feet
//! run at 1.1-1.9x real time; this asks what a coarse layer of spheres on a solver
//! of the project's own would run at. Not a pile model.
//!
//! Both pour the same spheres into a heap against a back wall between side walls,
//! settle 6 s, rest 5 s, then a kinematic pair of plates (a bucket's floor and back)
//! is driven into the face for 4 s. Prints the real-time factor of each phase, the
//! ratio of the walls (median of per-round ratios), and what each heap did: its toe,
//! top and face angle, its creep at rest, and the bucket's reaction. Last, the coarse
//! layer as the multiscale pile would hold it: 1,019 smaller spheres at rest on a
//! continuum's 40 degree face (a height field), the sphere solver alone. rapier has no
//! rolling resistance: its balls get angular damping in its place. The solver's
//! rolling resistance is `SolverParams::rolling_resistance` (env `MU_ROLL` to try
//! another).
//! Run: `cargo run --release -p loader-gym-plant --example sphere_probe [n] [dt_ms]
//! [substeps] [rounds]` (defaults 1019, 10, 2, 3), pinned with `taskset -c 1`.

use std::time::Instant;

use loader_gym_plant::Rng;
use loader_gym_plant::pile::spheres::{HeightField, Shape, SolverParams, SphereWorld};
use nalgebra::{Matrix3, Vector3};

type V = [f32; 3];

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn len(a: V) -> f32 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Rock density [kg/m^3].
const DENSITY: f32 = 2700.0;
/// Rock-on-rock and rock-on-steel friction [-].
const MU: f32 = 0.7;

/// The pour: sphere centres and radii on a lattice over the heap's region, sizes
/// normal around `mean_d` (sd 0.2 of it, within 0.6-1.5 of it).
fn pour(n: usize, mean_d: f32, back: f32, width: f32) -> Vec<(V, f32)> {
    let mut rng = Rng::stream(1, 1);
    let sizes: Vec<f32> = (0..n).map(|_| (mean_d * (1.0 + 0.2 * rng.normal() as f32)).clamp(0.6 * mean_d, 1.5 * mean_d)).collect();
    let d_max = sizes.iter().cloned().fold(0.0, f32::max);
    let per_row = ((width - 0.1) / (d_max * 1.05)) as usize;
    let per_col = ((back - 0.3) / (d_max * 1.05)) as usize;
    sizes
        .iter()
        .enumerate()
        .map(|(k, &s)| {
            let (a, b, c) = (k % per_row, (k / per_row) % per_col, k / (per_row * per_col));
            let x = back - 0.5 * d_max - b as f32 * d_max * 1.05 - 0.02 * rng.uniform() as f32;
            let y = -0.5 * width + 0.55 * d_max + a as f32 * d_max * 1.05 + 0.02 * rng.uniform() as f32;
            let z = 0.5 * d_max + c as f32 * d_max * 1.05;
            ([x, y, z], 0.5 * s)
        })
        .collect()
}

/// The heap's toe (the front of all but the 1 % most forward spheres, strays), its
/// top, and its face angle [deg]: the least-squares slope of the surface (the highest
/// sphere top in 0.2 m bins along x, |y| < 0.8 m) where it stands between 20 % and
/// 80 % of the top.
fn heap_shape(spheres: &[(V, f32)]) -> (f32, f32, f32) {
    let mut fronts: Vec<f32> = spheres.iter().map(|(x, r)| x[0] - r).collect();
    fronts.sort_by(f32::total_cmp);
    let toe = fronts[fronts.len() / 100];
    let top = spheres.iter().map(|(x, r)| x[2] + r).fold(0.0, f32::max);
    let mut bins = std::collections::BTreeMap::<i32, f32>::new();
    for (x, r) in spheres.iter().filter(|(x, _)| x[1].abs() < 0.8) {
        let h = bins.entry((x[0] / 0.2).floor() as i32).or_insert(0.0);
        *h = h.max(x[2] + r);
    }
    let pts: Vec<(f32, f32)> =
        bins.iter().map(|(&k, &h)| ((k as f32 + 0.5) * 0.2, h)).filter(|&(_, h)| h > 0.2 * top && h < 0.8 * top).collect();
    let m = pts.len() as f32;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + x, b + y));
    let (mx, my) = (sx / m, sy / m);
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + (x - mx) * (y - my), b + (x - mx) * (x - mx)));
    (toe, top, (sxy / sxx).atan().to_degrees())
}

/// Heap region: the back wall at `BACK` [m], side walls `WIDTH` apart [m].
const BACK: f32 = 4.0;
const WIDTH: f32 = 2.8;
/// The bucket: floor 1.2 m deep, 5 cm over the ground, back plate 1 m tall, driven
/// at 0.5 m/s from 0.3 m before the toe for 4 s.
const PUSH_SPEED: f32 = 0.5;
const PUSH_S: f32 = 4.0;

/// One engine's run: wall seconds of the pour and settle (6 s), rest (5 s) and push
/// (4 s), and what it ended with.
struct Run {
    walls: [f64; 3],
    report: String,
}

fn custom_run(init: &[(V, f32)], dt: f32, substeps: usize) -> Run {
    let mut params = SolverParams { dt_s: dt as f64, substeps, ..Default::default() };
    if let Some(m) = std::env::var("MU_ROLL").ok().and_then(|s| s.parse().ok()) {
        params.rolling_resistance = m;
    }
    params.validate("params").expect("valid solver settings");
    let mut world = SphereWorld::new();
    let mu = MU as f64;
    for (point, normal) in [
        ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([BACK, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ([0.0, -0.5 * WIDTH, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.5 * WIDTH, 0.0], [0.0, -1.0, 0.0]),
    ] {
        let (point, normal) = (Vector3::from(point).cast::<f64>(), Vector3::from(normal).cast::<f64>());
        world.add_shape(Shape::HalfSpace { point, normal, friction: mu }).expect("a wall");
    }
    for &(x, r) in init {
        world.add_sphere(x.map(|c| c as f64), r as f64, DENSITY as f64, mu).expect("a sphere");
    }
    let spheres = |world: &SphereWorld| -> Vec<(V, f32)> {
        (0..world.len()).map(|i| (world.position(i).cast::<f32>().into(), world.radius_and_mass(i).0 as f32)).collect()
    };
    let run = |world: &mut SphereWorld, secs: f32| -> f64 {
        let t0 = Instant::now();
        for _ in 0..(secs / dt).round() as usize {
            world.step(&params);
        }
        t0.elapsed().as_secs_f64()
    };
    let settle = run(&mut world, 6.0);
    let heap = spheres(&world);
    let shape = heap_shape(&heap);
    let speed_settled = world.max_speed();
    let rest = run(&mut world, 5.0);
    let creep = spheres(&world).iter().zip(&heap).map(|(a, b)| len(sub(a.0, b.0))).fold(0.0, f32::max);
    // The bucket's floor (1.2 m deep, its top 5 cm over the ground) and back (1 m
    // tall), 4 cm plates, driven at PUSH_SPEED.
    let lip_x = (shape.0 - 0.3) as f64;
    let half_w = 0.5 * WIDTH as f64 - 0.1;
    let speed = Vector3::new(PUSH_SPEED as f64, 0.0, 0.0);
    let plate = |centre: Vector3<f64>, half: Vector3<f64>| Shape::Box {
        centre,
        rotation: Matrix3::identity(),
        half,
        velocity: speed,
        angular_velocity: Vector3::zeros(),
        friction: mu,
    };
    let floor = world.add_shape(plate(Vector3::new(lip_x - 0.6, 0.0, 0.03), Vector3::new(0.6, half_w, 0.02))).expect("a plate");
    let back = world.add_shape(plate(Vector3::new(lip_x - 1.22, 0.0, 0.55), Vector3::new(0.02, half_w, 0.5))).expect("a plate");
    let t0 = Instant::now();
    let mut fx = vec![];
    for _ in 0..(PUSH_S / dt).round() as usize {
        world.step(&params);
        fx.push(world.reaction(floor).force.x + world.reaction(back).force.x);
    }
    let push = t0.elapsed().as_secs_f64();
    let moving = (0..world.len()).filter(|&i| world.velocity(i).norm() > 0.01).count();
    let f_end = -fx[fx.len() - 50..].iter().sum::<f64>() / 50.0;
    Run {
        walls: [settle, rest, push],
        report: format!(
            "settled: toe {:.2} m, top {:.2} m, face {:.0} deg, max speed {speed_settled:.4} m/s; at rest 5 s: largest move {creep:.4} m; pushed: {moving} moving over 1 cm/s, bucket resistance (last 0.5 s, normal and friction) {:.1} kN; {} contacts",
            shape.0,
            shape.1,
            shape.2,
            f_end / 1e3,
            world.contact_count()
        ),
    }
}

/// rapier's balls' angular damping [1/s], in place of rolling resistance.
const RAPIER_ANGULAR_DAMPING: f32 = 100.0;

fn rapier_run(init: &[(V, f32)], dt: f32, substeps: usize) -> Run {
    use rapier3d::prelude::*;
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let integration = IntegrationParameters { dt, num_solver_iterations: substeps, ..IntegrationParameters::default() };
    let (mut islands, mut broad, mut narrow) = (IslandManager::new(), BroadPhaseBvh::default(), NarrowPhase::new());
    let (mut joints, mut multibody, mut soft, mut ccd) =
        (ImpulseJointSet::new(), MultibodyJointSet::new(), SoftBodySet::new(), CCDSolver::new());
    let mut pipeline = PhysicsPipeline::new();
    let fixed = |centre: Vector, half: Vector, colliders: &mut ColliderSet, bodies: &mut RigidBodySet| {
        let b = bodies.insert(RigidBodyBuilder::fixed().pose(Pose::from_translation(centre)));
        colliders.insert_with_parent(ColliderBuilder::cuboid(half.x, half.y, half.z).friction(MU).restitution(0.0), b, bodies);
    };
    fixed(Vector::new(0.0, 0.0, -0.5), Vector::new(20.0, WIDTH, 0.5), &mut colliders, &mut bodies);
    fixed(Vector::new(BACK + 0.5, 0.0, 5.0), Vector::new(0.5, WIDTH, 5.0), &mut colliders, &mut bodies);
    for side in [-1.0f32, 1.0] {
        fixed(Vector::new(0.0, side * (0.5 * WIDTH + 0.5), 5.0), Vector::new(20.0, 0.5, 5.0), &mut colliders, &mut bodies);
    }
    let mut handles = vec![];
    for &(x, r) in init {
        // rapier has no rolling resistance; angular damping stands in for it, so that
        // its balls hold a heap too.
        let b = bodies.insert(
            RigidBodyBuilder::dynamic()
                .pose(Pose::from_translation(Vector::new(x[0], x[1], x[2])))
                .angular_damping(RAPIER_ANGULAR_DAMPING)
                .can_sleep(false),
        );
        colliders.insert_with_parent(ColliderBuilder::ball(r).density(DENSITY).friction(MU).restitution(0.0), b, &mut bodies);
        handles.push(b);
    }
    let gravity = Vector::new(0.0, 0.0, -9.81);
    let mut step = |bodies: &mut RigidBodySet, colliders: &mut ColliderSet, narrow: &mut NarrowPhase| {
        pipeline.step(
            gravity,
            &integration,
            &mut islands,
            &mut broad,
            narrow,
            bodies,
            colliders,
            &mut joints,
            &mut multibody,
            &mut soft,
            &mut ccd,
            &(),
            &(),
        );
    };
    let mut run = |secs: f32, bodies: &mut RigidBodySet, colliders: &mut ColliderSet, narrow: &mut NarrowPhase| {
        let t0 = Instant::now();
        for _ in 0..(secs / dt).round() as usize {
            step(bodies, colliders, narrow);
        }
        t0.elapsed().as_secs_f64()
    };
    let spheres = |bodies: &RigidBodySet| -> Vec<(V, f32)> {
        handles.iter().zip(init).map(|(h, (_, r))| (bodies[*h].translation().to_array(), *r)).collect()
    };
    let max_speed = |bodies: &RigidBodySet| handles.iter().map(|h| bodies[*h].linvel().length()).fold(0.0, f32::max);
    let settle = run(6.0, &mut bodies, &mut colliders, &mut narrow);
    let heap = spheres(&bodies);
    let shape = heap_shape(&heap);
    let speed_settled = max_speed(&bodies);
    let rest = run(5.0, &mut bodies, &mut colliders, &mut narrow);
    let creep = spheres(&bodies).iter().zip(&heap).map(|(a, b)| len(sub(a.0, b.0))).fold(0.0, f32::max);
    let lip_x = shape.0 - 0.3;
    let bucket = bodies.insert(
        RigidBodyBuilder::kinematic_velocity_based()
            .pose(Pose::from_translation(Vector::new(lip_x, 0.0, 0.0)))
            .linvel(Vector::new(PUSH_SPEED, 0.0, 0.0)),
    );
    let half_w = 0.5 * WIDTH - 0.1;
    let floor = colliders.insert_with_parent(
        ColliderBuilder::cuboid(0.6, half_w, 0.02).translation(Vector::new(-0.6, 0.0, 0.03)).friction(MU).restitution(0.0),
        bucket,
        &mut bodies,
    );
    let back = colliders.insert_with_parent(
        ColliderBuilder::cuboid(0.02, half_w, 0.5).translation(Vector::new(-1.22, 0.0, 0.55)).friction(MU).restitution(0.0),
        bucket,
        &mut bodies,
    );
    let t0 = Instant::now();
    let mut fx = vec![];
    for _ in 0..(PUSH_S / dt).round() as usize {
        step(&mut bodies, &mut colliders, &mut narrow);
        let mut f = 0.0;
        for plate in [floor, back] {
            for pair in narrow.contact_pairs_with(plate) {
                let sign = if pair.collider1 == plate { 1.0 } else { -1.0 };
                f += sign * pair.total_impulse().x / dt;
            }
        }
        fx.push(f);
    }
    let push = t0.elapsed().as_secs_f64();
    let moving = handles.iter().filter(|h| bodies[**h].linvel().length() > 0.01).count();
    let f_end = fx[fx.len() - 50..].iter().sum::<f32>() / 50.0;
    Run {
        walls: [settle, rest, push],
        report: format!(
            "settled: toe {:.2} m, top {:.2} m, face {:.0} deg, max speed {speed_settled:.4} m/s; at rest 5 s: largest move {creep:.4} m; pushed: {moving} moving over 1 cm/s, bucket resistance (last 0.5 s, normal impulses only) {:.1} kN; {} contact pairs",
            shape.0,
            shape.1,
            shape.2,
            f_end.abs() / 1e3,
            narrow.contact_pairs().filter(|p| p.has_any_active_contact()).count()
        ),
    }
}

fn main() {
    let arg = |k: usize, d: f32| std::env::args().nth(k).map(|s| s.parse().unwrap()).unwrap_or(d);
    let n = arg(1, 1019.0) as usize;
    let dt = arg(2, 10.0) * 1e-3;
    let substeps = arg(3, 2.0) as usize;
    let rounds = arg(4, 3.0) as usize;
    let mean_d = 0.26f32;
    let init = pour(n, mean_d, BACK, WIDTH);
    let mass: f32 = init.iter().map(|(_, r)| DENSITY * 4.0 / 3.0 * std::f32::consts::PI * r * r * r).sum();
    println!(
        "{n} spheres, mean diameter {mean_d} m, {mass:.0} kg, poured between walls {WIDTH} m apart against a back wall; physics step {:.0} ms, {substeps} substeps (rapier: solver iterations); one core; {rounds} alternating rounds",
        dt * 1e3
    );
    let (mut custom, mut rapier) = (vec![], vec![]);
    for _ in 0..rounds {
        custom.push(custom_run(&init, dt, substeps));
        rapier.push(rapier_run(&init, dt, substeps));
    }
    println!("| engine | pour and settle, 6 s: real-time factor | at rest, 5 s | bucket pushed in, 4 s |");
    println!("|---|---|---|---|");
    let sims = [6.0, 5.0, PUSH_S as f64];
    for (name, runs) in [("the plant's sphere solver", &custom), ("rapier3d 0.36.1 (balls)", &rapier)] {
        let cells: Vec<String> = (0..3)
            .map(|k| {
                let mut f: Vec<f64> = runs.iter().map(|r| sims[k] / r.walls[k]).collect();
                f.sort_by(f64::total_cmp);
                format!("{:.1}x ({:.1}-{:.1})", f[f.len() / 2], f[0], f[f.len() - 1])
            })
            .collect();
        println!("| {name} | {} |", cells.join(" | "));
    }
    let ratio = |k: usize| {
        let mut r: Vec<f64> = custom.iter().zip(&rapier).map(|(c, r)| r.walls[k] / c.walls[k]).collect();
        r.sort_by(f64::total_cmp);
        format!("{:.1}x ({:.1}-{:.1})", r[r.len() / 2], r[0], r[r.len() - 1])
    };
    println!("| rapier's wall / the sphere solver's, median of per-round ratios | {} | {} | {} |", ratio(0), ratio(1), ratio(2));
    println!();
    println!("the plant's sphere solver: {}", custom[0].report);
    println!("rapier3d: {}", rapier[0].report);
    layer_on_a_face(n, dt, substeps, rounds);
}

/// The coarse layer as the multiscale pile would hold it, at rest: `n` spheres of
/// mean diameter 0.16 m (the ST14 pile's 0.48 m fragments at the bench's x0.34)
/// rained in sheets onto a continuum's face (a height field: toe 0.5 m, 40 degrees,
/// 2.5 m high, 2.8 m wide, friction 1.2) at rolling resistance 0.9, which holds such
/// a face; settled 6 s, then at rest 3 s. The sphere solver only: rapier's balls do
/// not hold a face. No bucket: without the continuum dug as it moves (the multiscale
/// pile's scoop), a bucket driven through the fixed height field measures nothing.
fn layer_on_a_face(n: usize, dt: f32, substeps: usize, rounds: usize) {
    let params = SolverParams { dt_s: dt as f64, substeps, rolling_resistance: 0.9, ..Default::default() };
    let (toe, height, width, cell, back) = (0.5, 2.5, WIDTH as f64, 0.1, 6.0);
    let slope = 40f64.to_radians().tan();
    let surface = |x: f64| ((x - toe) * slope).clamp(0.0, height);
    let nodes = [(back / cell) as usize + 1, (width / cell) as usize + 1];
    let heights: Vec<f64> = (0..nodes[0] * nodes[1]).map(|k| surface((k % nodes[0]) as f64 * cell)).collect();
    let mut walls = vec![];
    let mut report = String::new();
    for _ in 0..rounds {
        let mut world = SphereWorld::new();
        let field = HeightField { origin: [0.0, -0.5 * width], spacing_m: cell, nodes, heights: heights.clone(), friction: 1.2 };
        world.add_shape(Shape::HeightField(field)).expect("the continuum");
        for (point, normal) in [
            (Vector3::new(0.0, -0.5 * width, 0.0), Vector3::y()),
            (Vector3::new(0.0, 0.5 * width, 0.0), -Vector3::y()),
            (Vector3::new(back, 0.0, 0.0), -Vector3::x()),
        ] {
            world.add_shape(Shape::HalfSpace { point, normal, friction: MU as f64 }).expect("a wall");
        }
        let mut rng = Rng::stream(1, 2);
        let spacing = 0.16 * 1.2;
        let (nx, ny) = ((back / spacing) as usize, (width / spacing) as usize);
        let mut lift = 0.0;
        while world.len() < n {
            for k in 0..nx * ny {
                if world.len() >= n {
                    break;
                }
                let (x, y) = ((k % nx) as f64 * spacing + 0.5 * spacing, ((k / nx) as f64 + 0.5) * spacing - 0.5 * width);
                let r = 0.08 * (0.7 + 0.6 * rng.uniform());
                world.add_sphere([x, y, surface(x) + lift + 0.6 * spacing], r, DENSITY as f64, MU as f64).expect("a sphere");
            }
            lift += spacing;
        }
        let timed = |world: &mut SphereWorld, secs: f64| {
            let t0 = Instant::now();
            for _ in 0..(secs / dt as f64).round() as usize {
                world.step(&params);
            }
            t0.elapsed().as_secs_f64()
        };
        let settle = timed(&mut world, 6.0);
        let before: Vec<Vector3<f64>> = (0..world.len()).map(|i| world.position(i)).collect();
        let rest = timed(&mut world, 3.0);
        let creep = (0..world.len()).map(|i| (world.position(i) - before[i]).norm()).fold(0.0, f64::max);
        walls.push([settle, rest]);
        report = format!(
            "{} spheres, {} contacts, largest move at rest {creep:.4} m, largest speed at the end {:.4} m/s",
            world.len(),
            world.contact_count(),
            world.max_speed()
        );
    }
    println!();
    println!("a coarse layer at rest on a continuum's 40 degree face (sphere solver, rolling resistance 0.9), {rounds} rounds: {report}");
    println!("| settle, 6 s | at rest, 3 s |");
    println!("|---|---|");
    let sims = [6.0, 3.0];
    let cells: Vec<String> = (0..2)
        .map(|k| {
            let mut f: Vec<f64> = walls.iter().map(|w| sims[k] / w[k]).collect();
            f.sort_by(f64::total_cmp);
            format!("{:.1}x ({:.1}-{:.1})", f[f.len() / 2], f[0], f[f.len() - 1])
        })
        .collect();
    println!("| {} |", cells.join(" | "));
}
