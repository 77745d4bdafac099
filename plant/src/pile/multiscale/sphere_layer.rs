//! The multiscale pile's coarse layer on the plant's sphere solver
//! (`CoarseSolver::Spheres`, `pile::spheres`): each fragment a sphere of its
//! equivalent diameter (so its true mass), rolling resistance standing in for the
//! angularity that keeps blocky rock from rolling; the continuum's own grid as a
//! one-sided height field; the bucket's plates as boxes moved onto the hydraulic
//! model's pose each step, their summed reaction (friction included) its load cell.
//!
//! The bucket: floor, back and top guard as in the rock pile's bucket; each tapered
//! side as three boxes, the back third at full height and the two thirds ahead at the
//! taper's mean height over each (the same area).

use std::sync::Arc;

use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};

use super::continuum::Continuum;
use super::layer_io::{Episode, LayerStep, Placed};
use super::params::MultiscaleParams;
use crate::pile::rocks::RockParams;
use crate::pile::rocks::bucket::BucketShape;
use crate::pile::rocks::pour::POUR_DAMPING;
use crate::pile::spheres::{HeightField, Shape, ShapeId, SolverParams, SphereWorld};
use crate::pile::{Disc, PileParams, Wrench};

/// The coarse layer's spheres, its bucket and the solver's settings.
#[derive(Debug, Clone)]
pub struct SphereLayer {
    world: SphereWorld,
    solver: SolverParams,
    /// The continuum's surface (shape 0).
    surface: ShapeId,
    /// What is fixed about each fragment.
    fragments: Arc<Vec<Record>>,
    /// The bucket's plates: each box and its centre in the bucket frame [m].
    plates: Vec<(ShapeId, Vector3<f64>)>,
    /// The bucket's frame at the end of the last step.
    frame: Frame,
}

/// What is fixed about a fragment.
#[derive(Debug, Clone, Copy)]
struct Record {
    /// Equivalent diameter [m].
    size_m: f64,
    /// True for the preset's oversize fragments.
    oversize: bool,
}

/// The bucket frame in the world: origin at the lip, x along the floor out of the lip,
/// z normal to the floor into the bucket (its rotation about y, world from bucket).
#[derive(Debug, Clone, Copy)]
struct Frame {
    origin: Vector3<f64>,
    angle: f64,
    rotation: Matrix3<f64>,
}

impl Frame {
    fn new(lip: Vector2<f64>, floor_dir: Vector2<f64>) -> Self {
        let angle = (-floor_dir.y).atan2(floor_dir.x);
        Frame { origin: Vector3::new(lip.x, 0.0, lip.y), angle, rotation: *Rotation3::from_axis_angle(&Vector3::y_axis(), angle).matrix() }
    }

    fn point(&self, local: &Vector3<f64>) -> Vector3<f64> {
        self.origin + self.rotation * local
    }
}

impl SphereLayer {
    /// Builds the layer: floor, side and back walls, the continuum's surface, the
    /// spheres placed as `placed`, poured damped and settled undamped for
    /// `RockParams::settle_s` each, the
    /// ones beyond `RockParams::freeze_beyond_m` frozen, the bucket parked.
    pub fn build<F>(
        (p, r, m): (&PileParams, &RockParams, &MultiscaleParams),
        continuum: &Continuum,
        (width, back_x): (f64, f64),
        shape: &BucketShape,
        placed: Vec<Placed<F>>,
    ) -> Self {
        let solver = m.sphere_solver(r);
        let mut world = SphereWorld::new();
        let (origin, cell, nodes, heights) = continuum.grid();
        let field = HeightField { origin, spacing_m: cell, nodes, heights: heights.to_vec(), friction: m.surface_friction };
        let surface = world.add_shape(Shape::HeightField(field)).expect("a continuum's grid is a valid height field");
        let mu = r.rock_friction;
        let half_spaces = [
            ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            ([0.0, -0.5 * width, 0.0], [0.0, 1.0, 0.0]),
            ([0.0, 0.5 * width, 0.0], [0.0, -1.0, 0.0]),
            ([back_x, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ];
        for (point, normal) in half_spaces {
            let wall = Shape::HalfSpace { point: point.into(), normal: normal.into(), friction: mu };
            world.add_shape(wall).expect("the enclosure's walls are valid half-spaces");
        }
        let mut fragments = Vec::with_capacity(placed.len());
        for (k, f) in placed.iter().enumerate() {
            let centre = [f.centre.x as f64, f.centre.y as f64, f.centre.z as f64];
            let i = world.add_sphere(centre, 0.5 * f.size_m, p.rock_density_kg_m3, mu).expect("a placed fragment is a valid sphere");
            debug_assert_eq!(i, k);
            fragments.push(Record { size_m: f.size_m, oversize: f.oversize });
        }
        // Poured damped (as the rapier layer is) so the spheres rest where they land,
        // then settled undamped.
        let pour = SolverParams { damping_per_s: POUR_DAMPING as f64, ..solver.clone() };
        for params in [&pour, &solver] {
            for _ in 0..(r.settle_s / r.physics_dt_s).ceil() as usize {
                world.step(params);
            }
        }
        for i in 0..world.len() {
            if world.position(i).x > r.freeze_beyond_m {
                world.freeze(i).expect("a sphere of the world");
            }
        }
        let frame = parked();
        let mut layer = SphereLayer { world, solver, surface, fragments: Arc::new(fragments), plates: Vec::new(), frame };
        layer.add_bucket(shape);
        layer
    }

    /// Adds the bucket's plates at `self.frame`, at rest.
    fn add_bucket(&mut self, shape: &BucketShape) {
        let (l, w, h, t) = (shape.floor_length_m, shape.width_m, shape.height_m, shape.plate_m);
        let half_w = 0.5 * w + t;
        // (centre, half extents) in the bucket frame.
        let mut boxes = vec![
            // Floor, below the floor line, from the lip to the heel.
            (Vector3::new(-0.5 * l, 0.0, -0.5 * t), Vector3::new(0.5 * l, half_w, 0.5 * t)),
            // Back, behind the heel, up to the opening height.
            (Vector3::new(-l - 0.5 * t, 0.0, 0.5 * h), Vector3::new(0.5 * t, half_w, 0.5 * h + t)),
            // Top guard, a third of the floor's length forward from the back.
            (Vector3::new(-l + l / 6.0, 0.0, h + 0.5 * t), Vector3::new(l / 6.0, half_w, 0.5 * t)),
        ];
        // Sides: the taper rises from the lip (z = -t) to the guard's front edge
        // (x = -2l/3, z = h); the back third stands at full height.
        let taper = |x: f64| -t + (h + t) * (-x) / (2.0 * l / 3.0);
        for side in [-1.0, 1.0] {
            let y = side * (0.5 * w + 0.5 * t);
            for (x0, x1, top) in [
                (-l, -2.0 * l / 3.0, h),
                (-2.0 * l / 3.0, -l / 3.0, 0.5 * (taper(-2.0 * l / 3.0) + taper(-l / 3.0))),
                (-l / 3.0, 0.0, 0.5 * (taper(-l / 3.0) + taper(0.0))),
            ] {
                let bottom = -t;
                boxes.push((
                    Vector3::new(0.5 * (x0 + x1), y, 0.5 * (bottom + top)),
                    Vector3::new(0.5 * (x1 - x0), 0.5 * t, 0.5 * (top - bottom)),
                ));
            }
        }
        for (local, half) in boxes {
            let plate = Shape::Box {
                centre: self.frame.point(&local),
                rotation: self.frame.rotation,
                half,
                velocity: Vector3::zeros(),
                angular_velocity: Vector3::zeros(),
                friction: shape.friction,
            };
            let id = self.world.add_shape(plate).expect("the bucket's plates are valid boxes");
            self.plates.push((id, local));
        }
    }

    /// Each fragment's centre [m], size [m] and mass [kg].
    pub fn fragments(&self) -> Vec<([f64; 3], f64, f64)> {
        (0..self.world.len()).map(|i| (self.world.position(i).into(), self.fragments[i].size_m, self.world.radius_and_mass(i).1)).collect()
    }

    /// Number of fragments.
    pub fn fragment_count(&self) -> usize {
        self.world.len()
    }

    /// Fragments that are not frozen (the solver has no sleeping).
    pub fn awake_fragments(&self) -> usize {
        self.world.moving_count()
    }

    /// Largest fragment speed [m/s].
    pub fn max_fragment_speed(&self) -> f64 {
        self.world.max_speed()
    }

    /// Position of the fastest fragment [m].
    pub fn fastest_fragment(&self) -> [f64; 3] {
        let fastest = (0..self.world.len()).max_by(|&a, &b| self.world.velocity(a).norm().total_cmp(&self.world.velocity(b).norm()));
        fastest.map(|i| self.world.position(i).into()).unwrap_or_default()
    }

    /// Centres of the fragments (only the oversize ones if `oversize_only`) [m].
    pub fn positions(&self, oversize_only: bool) -> Vec<[f64; 3]> {
        let keep = |i: &usize| self.fragments[*i].oversize || !oversize_only;
        (0..self.world.len()).filter(keep).map(|i| self.world.position(i).into()).collect()
    }

    /// Every fragment as a disc in the pile's x-z plane.
    pub fn discs(&self, out: &mut Vec<Disc>) {
        out.extend(self.fragments.iter().enumerate().map(|(i, f)| {
            let x = self.world.position(i);
            Disc { x_m: x.x, z_m: x.z, radius_m: 0.5 * f.size_m, oversize: f.oversize }
        }));
    }

    /// Advances `seconds` in steps of the solver's with the bucket where it is.
    pub fn settle(&mut self, _dt_s: f64, seconds: f64) {
        self.drive(self.frame);
        for _ in 0..(seconds / self.solver.dt_s).round() as usize {
            self.world.step(&self.solver);
        }
    }

    /// Copies the continuum's heights into the surface.
    pub fn update_surface(&mut self, continuum: &Continuum) {
        self.world.set_heights(self.surface, continuum.grid().3).expect("the continuum keeps its grid");
    }

    /// Gives each sphere the episode's density and friction and the bucket its
    /// friction with rock (the mean of steel's and rock's, as rapier combines them),
    /// and parks the bucket at `park`.
    pub fn prepare(&mut self, episode: &mut Episode, shape: &BucketShape, park: Vector2<f64>) {
        for i in 0..self.world.len() {
            let d = episode.density();
            self.world.set_density(i, d).expect("a drawn density is within range");
            self.world.set_friction(i, episode.rock_friction).expect("the episode's friction is within range");
        }
        let friction = 0.5 * (shape.friction + episode.rock_friction);
        for &(id, _) in &self.plates {
            self.world.set_shape_friction(id, friction).expect("the episode's friction is within range");
        }
        self.frame = Frame::new(park, Vector2::new(1.0, 0.0));
        self.drive(self.frame);
    }

    /// Puts the bucket at the lip `lip` with its floor along `floor_dir`.
    pub fn place(&mut self, lip: Vector2<f64>, floor_dir: Vector2<f64>) {
        self.frame = Frame::new(lip, floor_dir);
        self.drive(self.frame);
    }

    /// Sets the plates at `self.frame` moving so as to reach `to` in one step. A
    /// bucket more than `FAR_M` from the pile touches nothing: its plates wait at
    /// rest where the bucket is parked.
    fn drive(&mut self, to: Frame) {
        let (mut from, mut to, dt) = (self.frame, to, self.solver.dt_s);
        let near = |f: &Frame| f.origin.norm() <= FAR_M && f.angle.is_finite();
        if !(near(&from) && near(&to)) {
            (from, to) = (parked(), parked());
        }
        let omega = Vector3::new(0.0, wrap(to.angle - from.angle) / dt, 0.0);
        for &(id, local) in &self.plates {
            let (c0, c1) = (from.point(&local), to.point(&local));
            self.world.move_box(id, c0, from.rotation, (c1 - c0) / dt, omega).expect("the bucket's pose is within FAR_M and finite");
        }
    }

    /// One physics step with the bucket driven onto the lip `lip`, its floor along
    /// `floor_dir`.
    pub fn step(&mut self, lip: Vector2<f64>, floor_dir: Vector2<f64>, shape: &BucketShape, _dt_s: f64) -> Option<LayerStep> {
        let target = Frame::new(lip, floor_dir);
        self.drive(target);
        let start = self.frame;
        self.world.step(&self.solver);
        self.frame = target;
        // The reaction about the lip of the pose driven to: each plate's force, and its
        // moment about its centre at the start of the step carried to that lip.
        let (mut force, mut moment_y) = (Vector3::zeros(), 0.0);
        for &(id, local) in &self.plates {
            let r = self.world.reaction(id);
            let arm = start.point(&local) - target.origin;
            force += r.force;
            moment_y += r.moment.y + arm.z * r.force.x - arm.x * r.force.z;
        }
        let plates: Vec<ShapeId> = self.plates.iter().map(|p| p.0).collect();
        let touching = self.world.pressed_by(&plates);
        // In-plane moment: rotation from x towards z is about -y.
        let reaction = Wrench { force: Vector2::new(force.x, force.z), moment_at_lip: -moment_y };
        let oversize_contact = self.fragments.iter().zip(&touching).any(|(f, &t)| f.oversize && t);
        // Spheres the bucket presses on leave the continuum's surface (they are carried
        // through the fines, as the rapier layer's feet are), until it lets go.
        for (i, &t) in touching.iter().enumerate() {
            self.world.set_ignores(i, self.surface, t).expect("the surface is shape 0");
        }
        let mut held = (0, 0.0, 0.0);
        for (i, f) in self.fragments.iter().enumerate() {
            let p = target.rotation.transpose() * (self.world.position(i) - target.origin);
            if shape.holds_local(p.x, p.y, p.z) {
                held.0 += 1;
                held.1 += self.world.radius_and_mass(i).1;
                held.2 += std::f64::consts::PI / 6.0 * f.size_m.powi(3);
            }
        }
        Some(LayerStep { reaction, oversize_contact, held })
    }
}

/// Farthest a bucket's lip is driven from the pile's origin [m]; a lip beyond (a
/// machine that reversed away for minutes) leaves the plates parked.
const FAR_M: f64 = 1000.0;

/// The bucket's frame before the machine places it: 50 m in front of the toe, 20 m
/// up.
fn parked() -> Frame {
    Frame::new(Vector2::new(-50.0, 20.0), Vector2::new(1.0, 0.0))
}

/// An angle difference brought into [-pi, pi] [rad].
fn wrap(a: f64) -> f64 {
    let (pi, tau) = (std::f64::consts::PI, std::f64::consts::TAU);
    let a = a % tau;
    if a > pi {
        a - tau
    } else if a < -pi {
        a + tau
    } else {
        a
    }
}
