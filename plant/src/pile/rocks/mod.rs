//! The rigid-fragment pile: a muck pile of convex-hull fragments simulated with
//! rapier3d, behind the same `Pile` interface as the reduced pile.
//!
//! The bucket moves in the rock world along the pose the machine model computes
//! (lip and floor direction, from the hydraulic cylinders and the drive), and the
//! rocks' reaction on it, friction included, is measured as a load cell
//! (`bucket.rs`) and handed back to the machine model as a wrench; the plant maps it
//! onto the cylinders and the drive (explicit coupling, one physics step behind).
//! The payload is the fragments the bucket holds, with their true masses.
//!
//! Per episode: a snapshot (poured once per family and settled state, `pour.rs`) is
//! cloned; fragment densities are drawn from the pile's density distribution,
//! friction scaled by the episode's resistance scale, and every fragment jittered
//! and resettled so force chains differ between seeds.

pub(crate) mod bucket;
pub(crate) mod fragments;
mod params;
pub(crate) mod pour;
pub(crate) mod shared;
pub(crate) mod world;

use std::sync::Arc;

use nalgebra::Vector2;
use rapier3d::prelude::*;

pub use bucket::BucketShape;
pub use params::RockParams;
pub use pour::{PourSpec, Snapshot, snapshot};

use super::{Capture, Coupling, Disc, Engagement, FloorParams, Pile, PileParams, Sweep, Wrench};
use crate::rng::Rng;
use crate::streams;
use crate::variation::Variation;
use bucket::LoadCell;
use world::{FragmentRecord, RockWorld};

/// Where the bucket waits before the machine first places it [m].
const PARK: Vector = Vector::new(-50.0, 0.0, 20.0);

/// A pile of rigid fragments for one plant.
#[derive(Debug, Clone)]
pub struct RockPile {
    pile: Arc<PileParams>,
    rocks: Arc<RockParams>,
    shape: BucketShape,
    /// Plant steps per physics step [-].
    stride: u32,
    /// Physics step [s].
    dt: f64,
    counter: u32,
    /// This episode's poured pile (shared, never changed); `world` starts as its copy.
    snapshot: Arc<Snapshot>,
    world: RockWorld,
    cell: Option<LoadCell>,
    placed: bool,
    settled: bool,
    bulk_density: f64,
    reaction: Wrench,
    in_contact: bool,
    oversize_contact: bool,
    reported_mass: f64,
    contents_mass: f64,
    contents_count: usize,
}

impl RockPile {
    /// A rock pile for these pile and rock parameters and this bucket, stepped by a
    /// plant with step `plant_dt_s`; reset to `seed`.
    pub fn new(pile: Arc<PileParams>, rocks: Arc<RockParams>, shape: BucketShape, plant_dt_s: f64, seed: u64) -> Self {
        let stride = ((rocks.physics_dt_s / plant_dt_s).round() as u32).max(1);
        let dt = stride as f64 * plant_dt_s;
        let (_, settled, snapshot) = pick(&pile, &rocks, shape.width_m, dt, seed);
        let mut p = RockPile {
            world: snapshot.world.clone(),
            snapshot,
            pile,
            rocks,
            shape,
            stride,
            dt,
            counter: 0,
            cell: None,
            placed: false,
            settled,
            bulk_density: 0.0,
            reaction: Wrench::default(),
            in_contact: false,
            oversize_contact: false,
            reported_mass: 0.0,
            contents_mass: 0.0,
            contents_count: 0,
        };
        p.reset(seed, 0.0, &Variation::default());
        p
    }

    /// Factor the fragment sizes were scaled by (1 = the pile's own sizes) [-].
    pub fn coarse_grain(&self) -> f64 {
        self.snapshot.coarse_grain
    }

    /// Number of fragments.
    pub fn fragment_count(&self) -> usize {
        self.world.fragments.len()
    }

    /// Number of fragments that are dynamic and awake now.
    pub fn awake_fragments(&self) -> usize {
        self.world.awake_fragments()
    }

    /// Fragments in the bucket now and their true mass [kg].
    pub fn contents(&self) -> (usize, f64) {
        (self.contents_count, self.contents_mass)
    }

    /// Largest fragment speed [m/s] (a pile at rest is near zero).
    pub fn max_fragment_speed(&self) -> f64 {
        self.world.max_fragment_speed()
    }

    /// Centre positions of every fragment, world frame [m] (for tests and plots).
    pub fn fragment_positions(&self) -> Vec<[f64; 3]> {
        self.positions(|_| true)
    }

    /// Centre positions of the oversize fragments, world frame [m].
    pub fn oversize_positions(&self) -> Vec<[f64; 3]> {
        self.positions(|f| f.oversize)
    }

    fn positions(&self, keep: impl Fn(&FragmentRecord) -> bool) -> Vec<[f64; 3]> {
        let b = &self.world.bodies;
        self.world
            .fragments
            .iter()
            .filter(|f| keep(f))
            .map(|f| b[f.body].translation())
            .map(|t| [t.x as f64, t.y as f64, t.z as f64])
            .collect()
    }

    /// Porosity of the settled pile's core: 1 - `solid_fraction_in` a box from a
    /// quarter to 0.6 of the height, starting a tenth of a bucket width behind the
    /// face's middle, three quarters of a bucket width long and half of one wide [-].
    pub fn core_porosity(&self) -> f64 {
        let (h, l) = (self.snapshot.height_m, self.shape.width_m);
        let x0 = 0.5 * h / self.snapshot.face_slope + 0.1 * l;
        1.0 - self.solid_fraction_in([x0, -0.25 * l, 0.25 * h], [x0 + 0.75 * l, 0.25 * l, 0.6 * h])
    }

    /// Solid fraction of the box from `lo` to `hi` (world frame): the volume of the
    /// fragments whose centres lie in it over its volume [-]; fragments cut by the
    /// box's faces are counted whole or not at all, which evens out over a box several
    /// fragments across.
    pub fn solid_fraction_in(&self, lo: [f64; 3], hi: [f64; 3]) -> f64 {
        let inside = |t: Vector| (0..3).all(|i| (t[i] as f64) >= lo[i] && (t[i] as f64) <= hi[i]);
        let solid: f64 = self
            .world
            .fragments
            .iter()
            .filter(|f| inside(self.world.bodies[f.body].translation()))
            .map(|f| self.world.colliders[f.collider].shape().mass_properties(1.0).mass() as f64)
            .sum();
        solid / (0..3).map(|i| (hi[i] - lo[i]).max(0.0)).product::<f64>().max(1e-12)
    }

    /// Advances the rock world by `seconds` with the bucket where it is.
    pub fn settle(&mut self, seconds: f64) {
        bucket::settle(&mut self.world, self.cell.as_mut(), self.dt, seconds);
    }

    /// Angle of this episode's settled face, fitted to its surface [rad].
    pub fn face_angle_rad(&self) -> f64 {
        self.snapshot.face_slope.atan()
    }

    /// Porosity of this episode's pile as settled (1 - fragment volume / volume under
    /// its surface) [-].
    pub fn porosity(&self) -> f64 {
        self.snapshot.porosity
    }

    /// Height of this episode's pile as settled [m].
    pub fn height_m(&self) -> f64 {
        self.snapshot.height_m
    }

    fn physics_step(&mut self, target: Pose) {
        let dt = self.dt as f32;
        let Some(cell) = &mut self.cell else { return };
        cell.drive(&mut self.world, target, dt);
        self.world.step();
        cell.read(&self.world, dt);
        self.reaction = cell.wrench(&self.world, &target);
        self.in_contact = self.reaction.force.norm() > 1e-3 * self.shape.mass_kg * 9.81;
        let bucket = cell.body;
        self.oversize_contact =
            self.world.fragments.iter().filter(|f| f.oversize).any(|f| bucket::touches(&self.world, f.collider, bucket));
        let to_bucket = self.world.bodies[cell.body].position().inverse();
        let (mut count, mut mass) = (0, 0.0);
        for f in &self.world.fragments {
            let b = &self.world.bodies[f.body];
            if self.shape.holds(&to_bucket, b.mass_properties().world_com) {
                count += 1;
                mass += b.mass() as f64;
            }
        }
        self.contents_count = count;
        self.contents_mass = mass;
    }
}

/// The snapshot an episode's seed picks (its family and settled state; physics step
/// `dt`), with the episode's random stream after the pick.
fn pick(pile: &PileParams, rocks: &RockParams, bucket_width_m: f64, dt: f64, seed: u64) -> (Rng, bool, Arc<Snapshot>) {
    let mut rng = Rng::stream(seed, streams::ROCK_PILE);
    let family = (rng.next_u64() % rocks.families as u64) as u32;
    let settled = rng.uniform() < pile.settled_probability;
    let mut rocks = rocks.clone();
    rocks.physics_dt_s = dt;
    let spec = PourSpec { pile: pile.clone(), rocks, bucket_width_m, family, settled };
    (rng, settled, snapshot(&spec))
}

impl Pile for RockPile {
    fn reset(&mut self, seed: u64, _sample_volume_m3: f64, variation: &Variation) {
        let p = self.pile.clone();
        let (mut rng, settled, snap) = pick(&p, &self.rocks, self.shape.width_m, self.dt, seed);
        self.settled = settled;
        self.world = snap.world.clone();
        self.snapshot = snap;
        // Per-fragment density (bounded to 0.4-1.6 of the mean), friction scaled by the
        // episode's resistance scale, and a small jitter of every awake fragment.
        let rho = p.rock_density_kg_m3;
        let friction = (self.rocks.rock_friction * variation.resistance_scale).min(1.5) as f32;
        let jitter = self.rocks.jitter_m * variation.heterogeneity;
        for f in &self.world.fragments {
            let d = variation.density_scale
                * (rho + variation.heterogeneity * p.rock_density_sd_kg_m3 * rng.normal()).clamp(0.4 * rho, 1.6 * rho);
            let c = &mut self.world.colliders[f.collider];
            c.set_density(d as f32);
            c.set_friction(friction);
            if !f.frozen {
                let b = &mut self.world.bodies[f.body];
                let t = b.translation()
                    + Vector::new(rng.range(-jitter, jitter) as f32, rng.range(-jitter, jitter) as f32, rng.range(0.0, jitter) as f32);
                b.set_translation(t, true);
            }
        }
        let packing = if self.settled { 1.0 } else { p.unsettled_density_factor };
        self.bulk_density = variation.density_scale * rho * (1.0 - p.porosity) * packing;
        let mut shape = self.shape;
        shape.friction = (p.tool_friction * variation.resistance_scale).min(1.5);
        self.cell = Some(shape.insert(&mut self.world, Pose::from_translation(PARK)));
        self.placed = false;
        self.counter = 0;
        self.reaction = Wrench::default();
        self.in_contact = false;
        self.oversize_contact = false;
        self.reported_mass = 0.0;
        self.contents_mass = 0.0;
        self.contents_count = 0;
        self.settle(self.rocks.resettle_s);
    }

    fn engagement(&self, lip: Vector2<f64>, _width_m: f64) -> Engagement {
        // Depth and penetration against the settled pile's envelope, for the record;
        // the forces are the measured ones.
        let slope = self.snapshot.face_slope;
        let surface = (lip.x * slope).clamp(0.0, self.snapshot.height_m);
        let depth = surface - lip.y;
        let penetration = lip.x - lip.y.max(0.0) / slope;
        Engagement {
            in_pile: self.in_contact,
            depth_m: depth.max(0.0),
            penetration_m: penetration.max(0.0),
            tool_friction: self.pile.tool_friction,
            oversize: self.oversize_contact,
            coupling: Coupling::Measured(self.reaction),
        }
    }

    fn capture(&mut self, sweep: &Sweep) -> Capture {
        let target = bucket::bucket_pose(sweep.lip_to, sweep.floor_dir);
        if !self.placed {
            if let Some(cell) = &self.cell {
                self.world.bodies[cell.body].set_position(target, true);
            }
            self.placed = true;
        }
        self.counter += 1;
        if self.counter.is_multiple_of(self.stride) {
            self.physics_step(target);
        }
        let delta = self.contents_mass - self.reported_mass;
        self.reported_mass = self.contents_mass;
        Capture { volume_m3: delta / self.bulk_density.max(1.0), mass_kg: delta }
    }

    fn bulk_density(&self) -> f64 {
        self.bulk_density
    }

    fn floor(&self) -> &FloorParams {
        &self.pile.floor
    }

    fn settled(&self) -> bool {
        self.settled
    }

    fn simulates_contents(&self) -> bool {
        true
    }

    fn fragment_discs(&self, out: &mut Vec<Disc>) {
        let b = &self.world.bodies;
        out.extend(self.world.fragments.iter().map(|f| {
            let t = b[f.body].translation();
            Disc { x_m: t.x as f64, z_m: t.z as f64, radius_m: 0.5 * f.size_m, oversize: f.oversize }
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{PlantParams, machine_preset, pile_preset};

    /// Drives the bucket, level, lip `height_m` above the floor, from `from_x` to
    /// `to_x` at 0.5 m/s; returns (lip x, oversize contact) after every step.
    fn sweep(pile: &mut RockPile, height_m: f64, from_x: f64, to_x: f64, dt: f64) -> Vec<(f64, bool)> {
        let shape = pile.shape;
        let steps = ((to_x - from_x) / (0.5 * dt)).ceil() as usize;
        (0..steps)
            .map(|i| {
                let x = |k: usize| from_x + 0.5 * dt * k as f64;
                pile.capture(&Sweep {
                    lip_from: Vector2::new(x(i), height_m),
                    lip_to: Vector2::new(x(i + 1), height_m),
                    floor_dir: Vector2::new(1.0, 0.0),
                    floor_dir_from: Vector2::new(1.0, 0.0),
                    curl_arc_m: 0.0,
                    width_m: shape.width_m,
                    opening_height_m: shape.height_m,
                    room_m3: 10.0,
                    dt_s: dt,
                });
                (x(i + 1), pile.engagement(Vector2::new(x(i + 1), height_m), shape.width_m).oversize)
            })
            .collect()
    }

    #[test]
    fn oversize_contact_is_flagged_when_and_only_when_the_bucket_touches_an_oversize_fragment() {
        let mut params = PlantParams::new(machine_preset("st14").unwrap(), pile_preset("drift165_granite").unwrap());
        params.rocks.families = 1;
        let (pile, rocks, shape) = (Arc::new(params.pile.clone()), Arc::new(params.rocks.clone()), params.rock_bucket());
        let dt = params.rocks.physics_dt_s;
        // A seed whose pile has an oversize fragment within the bucket's width of the
        // centre line (the bucket digs along it).
        let (mut rock_pile, target) = (1..20)
            .find_map(|seed| {
                let p = RockPile::new(pile.clone(), rocks.clone(), shape, dt, seed);
                let t = p.oversize_positions().into_iter().find(|o| o[1].abs() < 0.3 * shape.width_m)?;
                Some((p, t))
            })
            .expect("a pile with an oversize fragment in the bucket's path");
        let trace = sweep(&mut rock_pile, (target[2] - 0.3).max(0.05), -2.0, target[0] + 0.5, dt);
        assert!(trace.iter().filter(|(x, _)| *x < -0.5).all(|(_, c)| !c), "flagged before the bucket reached the pile");
        let first = trace.iter().find(|(_, c)| *c).map(|(x, _)| *x);
        assert!(first.is_some(), "the bucket ploughed to the oversize fragment at {target:?} without touching it");
    }
}
