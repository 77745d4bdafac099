//! Behaviour tests of the sphere contact solver (`loader-gym-spheres`): statics, rest,
//! rolling resistance, friction measured on a box, the height field, determinism.

use loader_gym_spheres::{HeightField, Shape, SolverParams, SphereWorld};
use nalgebra::{Matrix3, Vector3};

const ROCK: f64 = 2700.0;

fn floor(world: &mut SphereWorld, friction: f64) -> loader_gym_spheres::ShapeId {
    world.add_shape(Shape::HalfSpace { point: Vector3::zeros(), normal: Vector3::z(), friction }).unwrap()
}

/// An axis-aligned box at `centre` of half extents `half`, moving at `velocity` and
/// turning at `spin`, of friction `friction`.
fn cuboid(centre: Vector3<f64>, half: Vector3<f64>, velocity: Vector3<f64>, spin: Vector3<f64>, friction: f64) -> Shape {
    Shape::Box { centre, rotation: Matrix3::identity(), half, velocity, angular_velocity: spin, friction }
}

fn run(world: &mut SphereWorld, params: &SolverParams, seconds: f64) {
    for _ in 0..(seconds / params.dt_s).round() as usize {
        world.step(params);
    }
}

/// `n` spheres of 0.2-0.3 m on a lattice over a 2 m x 1.6 m box with walls, let fall.
fn heap(n: usize) -> SphereWorld {
    let mut w = SphereWorld::new();
    floor(&mut w, 0.7);
    for (point, normal) in [
        (Vector3::new(2.0, 0.0, 0.0), -Vector3::x()),
        (Vector3::new(0.0, -0.8, 0.0), Vector3::y()),
        (Vector3::new(0.0, 0.8, 0.0), -Vector3::y()),
    ] {
        w.add_shape(Shape::HalfSpace { point, normal, friction: 0.7 }).unwrap();
    }
    for k in 0..n {
        let (a, b, c) = (k % 5, (k / 5) % 6, k / 30);
        let r = 0.1 + 0.05 * ((k * 7919) % 11) as f64 / 10.0;
        let jitter = 0.03 * ((k * 104_729) % 13) as f64 / 13.0 + 0.1 * (c % 2) as f64;
        w.add_sphere([1.85 - 0.31 * b as f64 - jitter, -0.62 + 0.31 * a as f64 + jitter, 0.16 + 0.31 * c as f64], r, ROCK, 0.7).unwrap();
    }
    w
}

#[test]
fn a_sphere_on_the_floor_rests_there_and_the_floor_carries_its_weight() {
    let params = SolverParams::default();
    let mut w = SphereWorld::new();
    let f = floor(&mut w, 0.7);
    w.add_sphere([0.0, 0.0, 0.3], 0.25, ROCK, 0.7).unwrap();
    run(&mut w, &params, 2.0);
    let (r, m) = w.radius_and_mass(0);
    let z = w.position(0).z;
    assert!((z - r).abs() < 2e-3, "centre {z} m, radius {r} m");
    assert!(w.max_speed() < 1e-6, "still moving at {} m/s", w.max_speed());
    let weight = m * 9.81;
    let fz = w.reaction(f).force.z;
    assert!((fz + weight).abs() < 1e-3 * weight, "floor felt {fz} N against a weight of {weight} N");
}

#[test]
fn a_settled_heap_stays_at_rest() {
    let params = SolverParams::default();
    let mut w = heap(240);
    run(&mut w, &params, 5.0);
    let before: Vec<Vector3<f64>> = (0..w.len()).map(|i| w.position(i)).collect();
    run(&mut w, &params, 3.0);
    let moved = (0..w.len()).map(|i| (w.position(i) - before[i]).norm()).fold(0.0, f64::max);
    assert!(moved < 1e-3, "a sphere of the settled heap moved {moved} m in 3 s");
    assert!(w.max_speed() < 1e-3, "{} m/s", w.max_speed());
    // And it is a heap: it stands against the back wall, above one sphere's height.
    let top = (0..w.len()).map(|i| w.position(i).z + w.radius_and_mass(i).0).fold(0.0, f64::max);
    assert!(top > 0.8, "heap top {top} m");
}

#[test]
fn rolling_resistance_holds_a_sphere_on_a_gentle_slope_but_not_on_a_steep_one() {
    // Rolling starts where tan(slope) exceeds the rolling resistance (0.3: 16.7 deg),
    // below the friction's sliding limit (0.7: 35 deg).
    let params = SolverParams::default();
    for (deg, rolls) in [(10.0f64, false), (25.0, true)] {
        let a = deg.to_radians();
        let normal = Vector3::new(-a.sin(), 0.0, a.cos());
        let mut w = SphereWorld::new();
        w.add_shape(Shape::HalfSpace { point: Vector3::zeros(), normal, friction: 0.7 }).unwrap();
        w.add_sphere((normal * 0.2).into(), 0.2, ROCK, 0.7).unwrap();
        run(&mut w, &params, 2.0);
        let travelled = (w.position(0) - normal * 0.2).norm();
        if rolls {
            assert!(travelled > 1.0, "{deg} deg: rolled only {travelled} m");
            assert!(w.angular_velocity(0).norm() > 1.0, "{deg} deg: it slid instead of rolling");
        } else {
            assert!(travelled < 0.01, "{deg} deg: moved {travelled} m");
        }
    }
}

#[test]
fn a_box_dragged_under_a_sphere_feels_its_sliding_friction() {
    // A sphere held by frictionless walls ahead and behind rests on a plate sliding
    // under it; rolling resistance high enough that it cannot roll, so it slides: the
    // plate feels the weight and friction x weight against its motion.
    let params = SolverParams { rolling_resistance: 10.0, ..Default::default() };
    let mut w = SphereWorld::new();
    for (x, nx) in [(-0.2, 1.0), (0.2, -1.0)] {
        w.add_shape(Shape::HalfSpace { point: Vector3::new(x, 0.0, 0.0), normal: Vector3::new(nx, 0.0, 0.0), friction: 0.0 }).unwrap();
    }
    let plate = cuboid(Vector3::new(0.0, 0.0, -0.05), Vector3::new(5.0, 1.0, 0.05), Vector3::new(0.3, 0.0, 0.0), Vector3::zeros(), 0.5);
    let id = w.add_shape(plate).unwrap();
    w.add_sphere([0.0, 0.0, 0.2], 0.2, ROCK, 0.7).unwrap();
    run(&mut w, &params, 1.0);
    let weight = w.radius_and_mass(0).1 * 9.81;
    let f = w.reaction(id).force;
    assert!((f.z + weight).abs() < 0.01 * weight, "normal {} N against {weight} N", f.z);
    assert!((f.x + 0.5 * weight).abs() < 0.02 * weight, "friction {} N against {} N", f.x, 0.5 * weight);
    // The plate moved with its velocity.
    let Shape::Box { centre, .. } = &w.shapes()[id.0] else { panic!("a box") };
    assert!((centre.x - 0.3).abs() < 1e-9, "plate at {}", centre.x);
}

#[test]
fn a_sphere_comes_to_rest_on_a_height_field_at_its_surface() {
    // A field rising 0.2 m per metre along x, with friction enough to hold a sphere.
    let params = SolverParams::default();
    let nodes = [11, 11];
    let heights = (0..nodes[0] * nodes[1]).map(|k| 0.5 + 0.2 * (k % nodes[0]) as f64 * 0.2).collect();
    let mut w = SphereWorld::new();
    let field = HeightField { origin: [-1.0, -1.0], spacing_m: 0.2, nodes, heights, friction: 0.7 };
    let id = w.add_shape(Shape::HeightField(field)).unwrap();
    w.add_sphere([0.0, 0.0, 1.0], 0.1, ROCK, 0.7).unwrap();
    run(&mut w, &params, 2.0);
    let c = w.position(0);
    // The surface under the centre, and the centre one radius off it along the normal.
    let surface = 0.5 + 0.2 * (c.x + 1.0);
    let expected = surface + 0.1 * (1.0f64 + 0.04).sqrt();
    assert!((c.z - expected).abs() < 2e-3, "centre at {} m, expected {expected} m", c.z);
    assert!(w.max_speed() < 1e-4, "{} m/s", w.max_speed());
    let weight = w.radius_and_mass(0).1 * 9.81;
    assert!((w.reaction(id).force.z + weight).abs() < 1e-2 * weight);
}

#[test]
fn the_same_world_and_steps_give_the_same_state_bit_for_bit() {
    let params = SolverParams::default();
    let mut a = heap(120);
    run(&mut a, &params, 1.0);
    // A clone is a snapshot: stepping it and the original gives the same states.
    let mut b = a.clone();
    let mut c = heap(120);
    run(&mut c, &params, 1.0);
    run(&mut a, &params, 1.0);
    run(&mut b, &params, 1.0);
    run(&mut c, &params, 1.0);
    for i in 0..a.len() {
        for other in [&b, &c] {
            assert_eq!(a.position(i), other.position(i), "sphere {i}");
            assert_eq!(a.velocity(i), other.velocity(i), "sphere {i}");
            assert_eq!(a.angular_velocity(i), other.angular_velocity(i), "sphere {i}");
        }
    }
}

#[test]
fn bad_spheres_shapes_and_settings_are_refused_naming_the_field() {
    let mut w = SphereWorld::new();
    let e = w.add_sphere([0.0, 0.0, 0.0], -0.1, ROCK, 0.7).unwrap_err();
    assert!(e.to_string().contains("spheres[0].radius_m"), "{e}");
    let e = w.add_shape(Shape::HalfSpace { point: Vector3::zeros(), normal: Vector3::new(0.0, 0.0, 2.0), friction: 0.5 }).unwrap_err();
    assert!(e.to_string().contains("shapes[0].normal"), "{e}");
    let field = HeightField { origin: [0.0, 0.0], spacing_m: 0.1, nodes: [3, 3], heights: vec![0.0; 8], friction: 0.5 };
    let e = w.add_shape(Shape::HeightField(field)).unwrap_err();
    assert!(e.to_string().contains("heights"), "{e}");
    let plate = cuboid(Vector3::zeros(), Vector3::repeat(0.1), Vector3::zeros(), Vector3::zeros(), 0.5);
    let id = w.add_shape(plate).unwrap();
    let e = w.move_box(id, Vector3::zeros(), Matrix3::identity(), Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros()).unwrap_err();
    assert!(e.to_string().contains("shapes[0].velocity[0]"), "{e}");
    let e = w.move_box(id, Vector3::zeros(), Matrix3::identity() * 2.0, Vector3::zeros(), Vector3::zeros()).unwrap_err();
    assert!(e.to_string().contains("shapes[0].rotation"), "{e}");
    // At the defaults' 200 substeps a second, contacts may be up to 100 Hz stiff.
    let e = SolverParams { contact_hz: 150.0, ..Default::default() }.validate("spheres").unwrap_err();
    assert!(e.to_string().contains("spheres.contact_hz") && e.to_string().contains("100"), "{e}");
    assert!(SolverParams::default().validate("spheres").is_ok());
}

#[test]
fn spheres_ten_kilometres_apart_still_find_their_neighbours() {
    // The grid coarsens rather than spanning 20 km in half-metre cells, and a stack of
    // two spheres at one end still stands on its contact.
    let params = SolverParams::default();
    let mut w = SphereWorld::new();
    floor(&mut w, 0.7);
    w.add_sphere([-1e4, 0.0, 0.25], 0.25, ROCK, 0.7).unwrap();
    w.add_sphere([1e4, 0.0, 0.25], 0.25, ROCK, 0.7).unwrap();
    w.add_sphere([1e4, 0.0, 0.76], 0.25, ROCK, 0.7).unwrap();
    run(&mut w, &params, 1.0);
    let top = w.position(2);
    assert!((top.z - 0.75).abs() < 3e-3 && (top.x - 1e4).abs() < 1e-3, "the upper sphere is at {top:?}");
}

/// One sheet of 0.16-0.24 m spheres placed on a height field face of `face_deg` (a
/// continuum's, toe at 0.5 m, 2 m high, 2.8 m wide, surface friction 1.2 as the
/// multiscale pile's), stepped 6 s; returns how many of those on the face moved more
/// than 0.1 m, and of how many.
fn face_layer(face_deg: f64, rolling_resistance: f64) -> (usize, usize) {
    let params = SolverParams { rolling_resistance, ..Default::default() };
    let (toe, height, width, s) = (0.5, 2.0, 2.8, 0.1);
    let slope = face_deg.to_radians().tan();
    let nodes = [61, 29];
    let heights = (0..nodes[0] * nodes[1]).map(|k| (((k % nodes[0]) as f64 * s - toe) * slope).clamp(0.0, height)).collect();
    let mut w = SphereWorld::new();
    w.add_shape(Shape::HeightField(HeightField { origin: [0.0, -0.5 * width], spacing_m: s, nodes, heights, friction: 1.2 })).unwrap();
    for (point, normal) in [(Vector3::new(0.0, -0.5 * width, 0.0), Vector3::y()), (Vector3::new(0.0, 0.5 * width, 0.0), -Vector3::y())] {
        w.add_shape(Shape::HalfSpace { point, normal, friction: 0.7 }).unwrap();
    }
    let mut placed = vec![];
    for ix in 0..23 {
        for iy in 0..11 {
            let (x, y) = (0.125 + 0.25 * ix as f64, -1.25 + 0.25 * iy as f64);
            let r = 0.08 + 0.04 * ((ix * 7 + iy * 3) % 5) as f64 / 4.0;
            let z = ((x - toe) * slope).clamp(0.0, height) + r / face_deg.to_radians().cos() + 0.01;
            placed.push(w.add_sphere([x, y, z], r, ROCK, 0.7).unwrap());
        }
    }
    let start: Vec<Vector3<f64>> = placed.iter().map(|&i| w.position(i)).collect();
    run(&mut w, &params, 6.0);
    let on_face: Vec<usize> = (0..placed.len()).filter(|&k| start[k].x > toe + 0.3 && start[k].x < toe + height / slope - 0.3).collect();
    (on_face.iter().filter(|&&k| (w.position(placed[k]) - start[k]).norm() > 0.1).count(), on_face.len())
}

#[test]
fn a_layer_of_spheres_holds_on_a_40_degree_face_only_with_rolling_resistance_above_its_tangent() {
    // A sphere rolls down a slope once tan(slope) exceeds the rolling resistance
    // (tan 40 deg = 0.84); the surface's friction (1.2) keeps it from sliding. So a
    // coarse layer of spheres on the presets' 37-40 degree faces needs about 0.9.
    let (rolled, of) = face_layer(40.0, 0.6);
    assert!(rolled * 10 >= of * 9, "at 0.6 only {rolled} of {of} rolled down");
    let (moved, of) = face_layer(40.0, 0.9);
    assert_eq!(moved, 0, "at 0.9, {moved} of {of} moved");
}

#[test]
fn a_frozen_sphere_stays_put_and_carries_one_resting_on_it() {
    let params = SolverParams::default();
    let mut w = SphereWorld::new();
    w.add_sphere([0.0, 0.0, 1.0], 0.2, ROCK, 0.7).unwrap();
    w.add_sphere([0.0, 0.0, 1.41], 0.2, ROCK, 0.7).unwrap();
    // A second frozen one overlapping the first: nothing to solve between them.
    w.add_sphere([0.1, 0.0, 1.0], 0.2, ROCK, 0.7).unwrap();
    w.freeze(0).unwrap();
    w.freeze(2).unwrap();
    run(&mut w, &params, 2.0);
    assert_eq!(w.position(0), Vector3::new(0.0, 0.0, 1.0));
    assert_eq!(w.position(2), Vector3::new(0.1, 0.0, 1.0));
    assert!(w.is_frozen(0) && !w.is_frozen(1) && w.moving_count() == 1);
    let top = w.position(1);
    assert!(top.iter().all(|c| c.is_finite()) && top.z > 1.3, "the upper sphere fell to {top:?}");
}

#[test]
fn a_sphere_ignoring_the_floor_falls_through_it_and_one_touching_it_is_listed() {
    let params = SolverParams::default();
    let mut w = SphereWorld::new();
    let f = floor(&mut w, 0.7);
    w.add_sphere([0.0, 0.0, 0.2], 0.2, ROCK, 0.7).unwrap();
    w.add_sphere([2.0, 0.0, 0.2], 0.2, ROCK, 0.7).unwrap();
    w.add_sphere([4.0, 0.0, 3.0], 0.2, ROCK, 0.7).unwrap();
    w.set_ignores(1, f, true).unwrap();
    run(&mut w, &params, 0.5);
    assert!(w.position(1).z < -0.5, "sphere 1 is at {:?}", w.position(1));
    assert!((w.position(0).z - 0.2).abs() < 2e-3);
    // Sphere 0 rests on the floor; 1 passed through it; 2 is still falling.
    assert_eq!(w.touching(f), vec![0]);
    assert_eq!(w.pressed_by(&[f]), vec![true, false, false]);
    let e = w.set_ignores(0, loader_gym_spheres::ShapeId(5), true).unwrap_err();
    assert!(e.to_string().contains("spheres[0].ignores"), "{e}");
}

#[test]
fn a_denser_sphere_weighs_more_on_the_floor() {
    let params = SolverParams::default();
    let mut w = SphereWorld::new();
    let f = floor(&mut w, 0.7);
    w.add_sphere([0.0, 0.0, 0.2], 0.2, ROCK, 0.7).unwrap();
    run(&mut w, &params, 1.0);
    let light = -w.reaction(f).force.z;
    w.set_density(0, 2.0 * ROCK).unwrap();
    w.set_friction(0, 0.3).unwrap();
    run(&mut w, &params, 1.0);
    let heavy = -w.reaction(f).force.z;
    assert!((heavy / light - 2.0).abs() < 1e-3, "{heavy} N against {light} N");
    assert!(w.set_density(7, ROCK).is_err() && w.set_friction(0, -1.0).is_err());
}

#[test]
fn a_box_feels_the_moment_of_a_sphere_resting_off_its_centre() {
    // A 0.2 m sphere on a 2 m x 1 m plate, 0.5 m along x from its centre: the plate
    // feels the weight at that point, a moment of 0.5 m x weight about y.
    let params = SolverParams::default();
    let mut w = SphereWorld::new();
    let plate = cuboid(Vector3::new(0.0, 0.0, -0.05), Vector3::new(1.0, 0.5, 0.05), Vector3::zeros(), Vector3::zeros(), 0.7);
    let id = w.add_shape(plate).unwrap();
    w.add_sphere([0.5, 0.0, 0.2], 0.2, ROCK, 0.7).unwrap();
    run(&mut w, &params, 1.0);
    let weight = w.radius_and_mass(0).1 * 9.81;
    let r = w.reaction(id);
    assert!((r.force.z + weight).abs() < 1e-3 * weight, "{:?}", r.force);
    assert!((r.moment.y - 0.5 * weight).abs() < 1e-2 * weight, "moment {:?} against {}", r.moment, 0.5 * weight);
    assert!(r.moment.x.abs() < 1e-3 * weight && r.moment.z.abs() < 1e-3 * weight, "{:?}", r.moment);
}

#[test]
fn a_spinning_box_turns_by_its_angular_velocity_and_stays_a_rotation() {
    let params = SolverParams::default();
    let mut w = SphereWorld::new();
    let spinner = cuboid(Vector3::zeros(), Vector3::new(0.5, 0.2, 0.1), Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.0, 0.0, 0.5), 0.5);
    let id = w.add_shape(spinner).unwrap();
    run(&mut w, &params, 2.0);
    let Shape::Box { centre, rotation, .. } = &w.shapes()[id.0] else { panic!("a box") };
    assert!((centre.x - 0.2).abs() < 1e-9, "centre {centre:?}");
    let angle = rotation[(1, 0)].atan2(rotation[(0, 0)]);
    assert!((angle - 1.0).abs() < 1e-3, "turned {angle} rad, expected 1.0");
    let off = (rotation.transpose() * rotation - Matrix3::identity()).abs().max();
    assert!(off < 1e-12, "no longer a rotation: {off}");
}

#[test]
fn a_boulder_rests_on_a_bed_of_small_spheres_and_carries_one() {
    // A sphere of 0.1 m on top (index 0, before the boulder), the boulder of 0.5 m
    // (index 1), and a frozen bed of 0.1 m spheres on 0.2 m centres under it: the
    // boulder (over twice the mean radius) finds its contacts outside the grid.
    let mut w = SphereWorld::new();
    floor(&mut w, 0.7);
    let top = w.add_sphere([0.0, 0.0, 1.4], 0.1, ROCK, 0.7).unwrap();
    let boulder = w.add_sphere([0.0, 0.0, 0.75], 0.5, ROCK, 0.7).unwrap();
    for i in 0..6 {
        for j in 0..6 {
            let s = w.add_sphere([-0.5 + 0.2 * i as f64, -0.5 + 0.2 * j as f64, 0.1], 0.1, ROCK, 0.7).unwrap();
            w.freeze(s).unwrap();
        }
    }
    run(&mut w, &SolverParams::default(), 3.0);
    // On four bed spheres 0.2 m apart: centre at 0.1 + sqrt(0.6^2 - 0.1414^2) m.
    let expect = 0.1 + (0.36f64 - 0.02).sqrt();
    let (zb, zt) = (w.position(boulder).z, w.position(top).z);
    assert!((zb - expect).abs() < 0.01, "the boulder's centre at {zb:.3} m, expected {expect:.3} (on the floor: 0.5)");
    assert!((zt - zb - 0.6).abs() < 0.01, "the top sphere {:.3} m above the boulder's centre, expected 0.6", zt - zb);
    assert!(w.max_speed() < 1e-3, "still moving at {} m/s", w.max_speed());
}
