//! The multiscale pile: the fine fraction as a continuum, the coarse fraction as
//! rigid bodies, after the real-time terrain models of earthmoving simulators
//! (Servin, Berglund and Nystedt, Adv. Model. Simul. Eng. Sci. 8:11, 2021: a
//! continuum with particles where they matter, within 10-25 % of full DEM at more
//! than 1,000x its speed).
//!
//! - The continuum (`continuum.rs`) is the pile's core of fines and small fragments:
//!   a height field at the pile's bulk density. The bucket's opening scoops the band
//!   it sweeps through ahead of the lip (as the lip advances and curls), up to the
//!   room left, and the face around the dent flows into it by an avalanche rule. Its resistance is the
//!   FEE-shaped law of the reduced pile (with the same heterogeneity: cohesion,
//!   settled state, fluctuation along the path) evaluated on the dug surface: the
//!   depth of material standing ahead of the lip, not a fixed wedge.
//! - The rigid fragments (rapier3d, the rock pile's hulls and load cell) are the coarse
//!   layer on the surface and the oversize boulders under it, resting on the
//!   continuum through a height field rebuilt as it changes. Their reaction on the
//!   bucket, friction and the weight of those it holds included, is measured.
//!
//! The plant gets both (`Coupling::Combined`) and adds the weight of the continuum the
//! bucket holds; the payload is that continuum at its bulk density plus the fragments
//! in the bucket at their true masses.

mod build;
mod continuum;
mod params;
mod surface;

use std::sync::Arc;

use nalgebra::Vector2;
use rapier3d::prelude::*;

pub use build::{BuildSpec, FEET_ON_SURFACE, Snapshot, snapshot};
pub use continuum::{Continuum, Wedge};
pub use params::MultiscaleParams;
use surface::Surface;

use super::rocks::bucket::{BucketShape, LoadCell, bucket_pose, settle as settle_world};
use super::rocks::world::RockWorld;
use super::{Capture, Coupling, Disc, Engagement, FloorParams, Pile, PileParams, ReducedPile, Sweep, Wrench};
use crate::pile::rocks::RockParams;
use crate::rng::Rng;
use crate::streams;
use crate::variation::Variation;

/// Where the bucket waits before the machine first places it [m].
const PARK: Vector = Vector::new(-50.0, 0.0, 20.0);

/// Length of continuum behind the heel and ahead of the lip that relaxes each step [m].
const RELAX_REACH_M: f64 = 3.0;

/// A multiscale pile for one plant.
#[derive(Debug, Clone)]
pub struct MultiscalePile {
    pile: Arc<PileParams>,
    rocks: Arc<RockParams>,
    multiscale: Arc<MultiscaleParams>,
    shape: BucketShape,
    /// Plant steps per physics step [-].
    stride: u32,
    /// Physics step [s].
    dt: f64,
    /// Plant step [s].
    plant_dt: f64,
    counter: u32,
    snapshot: Arc<Snapshot>,
    /// The continuum's laws and heterogeneity (its own wedge is not used).
    laws: ReducedPile,
    continuum: Continuum,
    /// The fragments' feet rest on this surface of the continuum.
    surface: Surface,
    /// True when the continuum changed since the surface was rebuilt.
    surface_stale: bool,
    /// Time since the surface was last updated [s].
    since_surface_s: f64,
    world: RockWorld,
    cell: Option<LoadCell>,
    placed: bool,
    reaction: Wrench,
    oversize_contact: bool,
    /// Fragments in the bucket now: count, true mass [kg] and solid volume [m^3].
    held: (usize, f64, f64),
    /// Continuum moved into the bucket this episode: bulk volume [m^3].
    continuum_in_m3: f64,
    /// Time the coarse layer resettled for at the last reset [s].
    resettled_s: f64,
}

impl MultiscalePile {
    /// A multiscale pile for these parameters and this bucket, stepped by a plant with
    /// step `plant_dt_s`; reset to `seed`.
    pub fn new(
        pile: Arc<PileParams>,
        rocks: Arc<RockParams>,
        multiscale: Arc<MultiscaleParams>,
        shape: BucketShape,
        plant_dt_s: f64,
        seed: u64,
        sample_volume_m3: f64,
    ) -> Self {
        let stride = ((rocks.physics_dt_s / plant_dt_s).round() as u32).max(1);
        let dt = stride as f64 * plant_dt_s;
        let snapshot = pick(&pile, &rocks, &multiscale, shape.width_m, dt, seed).1;
        // The laws' pile: the bodies carry the oversize boulders.
        let law_params = Arc::new(PileParams { oversize_mean_count: 0.0, ..(*pile).clone() });
        let mut p = MultiscalePile {
            laws: ReducedPile::new(law_params, seed, sample_volume_m3),
            continuum: snapshot.continuum.clone(),
            surface: snapshot.surface.clone(),
            world: snapshot.world.clone(),
            snapshot,
            pile,
            rocks,
            multiscale,
            shape,
            stride,
            dt,
            plant_dt: plant_dt_s,
            counter: 0,
            surface_stale: false,
            since_surface_s: 0.0,
            cell: None,
            placed: false,
            reaction: Wrench::default(),
            oversize_contact: false,
            held: (0, 0.0, 0.0),
            continuum_in_m3: 0.0,
            resettled_s: 0.0,
        };
        p.reset(seed, sample_volume_m3, &Variation::default());
        p
    }

    /// The pile as built for this episode (its measured height, face and density).
    pub fn built(&self) -> &Snapshot {
        &self.snapshot
    }

    /// The continuum now.
    pub fn continuum(&self) -> &Continuum {
        &self.continuum
    }

    /// Number of rigid fragments.
    pub fn fragment_count(&self) -> usize {
        self.world.fragments.len()
    }

    /// Number of fragments that are dynamic and awake now.
    pub fn awake_fragments(&self) -> usize {
        self.world.awake_fragments()
    }

    /// Largest fragment speed [m/s] (a pile at rest is near zero).
    pub fn max_fragment_speed(&self) -> f64 {
        self.world.max_fragment_speed()
    }

    /// Position of the fastest fragment, world frame [m] (for diagnosing a pile that
    /// does not come to rest).
    pub fn fastest_fragment(&self) -> [f64; 3] {
        let b = &self.world.bodies;
        let f = self.world.fragments.iter().max_by(|a, c| b[a.body].linvel().length().total_cmp(&b[c.body].linvel().length()));
        f.map(|f| b[f.body].translation()).map(|t| [t.x as f64, t.y as f64, t.z as f64]).unwrap_or_default()
    }

    /// Centre positions of every fragment, world frame [m] (for tests and plots).
    pub fn fragment_positions(&self) -> Vec<[f64; 3]> {
        self.positions(false)
    }

    /// Centre positions of the oversize fragments, world frame [m].
    pub fn oversize_positions(&self) -> Vec<[f64; 3]> {
        self.positions(true)
    }

    fn positions(&self, oversize_only: bool) -> Vec<[f64; 3]> {
        let b = &self.world.bodies;
        self.world
            .fragments
            .iter()
            .filter(|f| f.oversize || !oversize_only)
            .map(|f| b[f.body].translation())
            .map(|t| [t.x as f64, t.y as f64, t.z as f64])
            .collect()
    }

    /// What the bucket holds now: fragments (count, true mass [kg]) and continuum
    /// (bulk volume moved in [m^3]; the plant spills the excess over capacity).
    pub fn contents(&self) -> (usize, f64, f64) {
        (self.held.0, self.held.1, self.continuum_in_m3)
    }

    /// Advances the rock world by `seconds` with the bucket where it is.
    pub fn settle(&mut self, seconds: f64) {
        settle_world(&mut self.world, self.cell.as_mut(), self.dt, seconds);
    }

    /// Lets the coarse layer come to rest under this episode's densities and friction:
    /// `RockParams::resettle_s`, then on in steps of 0.1 s while a fragment moves
    /// faster than `MultiscaleParams::resettle_speed_mps`, up to `resettle_max_s`.
    fn resettle(&mut self) {
        let (max_s, speed) = (self.multiscale.resettle_max_s, self.multiscale.resettle_speed_mps);
        let mut t = self.rocks.resettle_s;
        self.settle(t);
        while t + 1e-9 < max_s && self.max_fragment_speed() > speed {
            self.settle(0.1);
            t += 0.1;
        }
        self.resettled_s = t;
    }

    /// Simulated time the coarse layer resettled for at the last reset [s].
    pub fn resettled_s(&self) -> f64 {
        self.resettled_s
    }

    /// The lip's depth in the material and its penetration past the continuum's face
    /// as built (along x; the core stiffens with it) [m]; the lip is in the material
    /// when both are positive. The depth is the height of the material standing at the
    /// lip: the continuum's surface one cell ahead of it, averaged across the cutting
    /// width, above the lip. The cut's face slumps towards the lip at the angle of
    /// repose, so this is the FEE's depth of cut at the blade. (Measured alternatives,
    /// ten study digs each: the highest surface within half an opening height ahead
    /// gave the ST14 11.6 t at 50 % success, within one opening height 6.7 t at 80 %
    /// and the R520S 0.30 t: the resistance of the whole face, not of the material at
    /// the blade.)
    fn cut(&self, lip: Vector2<f64>, width_m: f64) -> (f64, f64) {
        let depth = self.continuum.mean_height(lip.x + self.continuum.cell_m(), 0.5 * width_m) - lip.y;
        let face_x = self.snapshot.continuum_toe_m + lip.y.max(0.0) / self.snapshot.continuum_slope;
        (depth, lip.x - face_x)
    }

    /// Scoops the band the bucket's opening sweeps through, as much as fits into the
    /// bucket, and lets the material around the bucket flow; returns the bulk volume
    /// that entered the bucket [m^3]. (Measured: taking everything above the bucket's
    /// floor between heel and lip instead, the column over the bucket included, filled
    /// the ST14 with 6 t within 1.5 s of entry and 4 of its 10 study digs finished,
    /// against 6 of 10 with the band.)
    fn dig_continuum(&mut self, sweep: &Sweep) -> f64 {
        let (lip, dir) = (sweep.lip_to, sweep.floor_dir);
        let heel = lip - dir * self.shape.floor_length_m;
        let half = 0.5 * self.shape.width_m;
        // The opening sweeps through the material ahead of the lip as the lip advances
        // along the floor and as it curls up.
        let moved = sweep.lip_to - sweep.lip_from;
        let advance = moved.dot(&dir).max(0.0) + sweep.curl_arc_m;
        let fraction = advance / self.continuum.cell_m();
        let taken = self.continuum.scoop(lip.x, lip.y, sweep.opening_height_m, half, fraction, sweep.room_m3);
        let (lo, hi) = (lip.x.min(heel.x) - RELAX_REACH_M, lip.x.max(heel.x) + RELAX_REACH_M);
        let share = self.multiscale.flow_rate_per_s * self.plant_dt;
        let flowed = self.continuum.relax(lo, hi, self.multiscale.relax_sweeps, share);
        self.surface_stale |= taken > 0.0 || flowed;
        taken
    }

    fn physics_step(&mut self, target: Pose) {
        let dt = self.dt as f32;
        self.since_surface_s += self.dt;
        if self.surface_stale && self.since_surface_s + 1e-9 >= self.multiscale.surface_update_s {
            self.since_surface_s = 0.0;
            self.surface.update(&mut self.world, &self.continuum);
            self.surface_stale = false;
        }
        let Some(cell) = &mut self.cell else { return };
        cell.drive(&mut self.world, target, dt);
        self.world.step();
        cell.read(&self.world, dt);
        self.reaction = cell.wrench(&self.world, &target);
        let bucket = cell.body;
        let touching = self.touching(bucket);
        self.oversize_contact = self.world.fragments.iter().zip(&touching).any(|(f, &t)| f.oversize && t);
        self.yield_to_bucket(&touching);
        let to_bucket = self.world.bodies[bucket].position().inverse();
        let mut held = (0, 0.0, 0.0);
        for f in &self.world.fragments {
            let b = &self.world.bodies[f.body];
            if self.shape.holds(&to_bucket, b.mass_properties().world_com) {
                held.0 += 1;
                held.1 += b.mass() as f64;
                held.2 += std::f64::consts::PI / 6.0 * f.size_m.powi(3);
            }
        }
        self.held = held;
    }

    /// Fragments the bucket touches are in the material it moves: the continuum
    /// yields to them (their feet leave its surface) until the bucket lets go, so a
    /// fragment the bucket pushes is carried through the fines, not jammed between the
    /// bucket and a rigid surface (which measured 150-200 kN of rearward reaction and
    /// stalled most ST14 digs).
    fn yield_to_bucket(&mut self, touching: &[bool]) {
        for (f, &touch) in self.world.fragments.iter().zip(touching) {
            let Some(feet) = f.feet else { continue };
            let groups = if touch { InteractionGroups::none() } else { FEET_ON_SURFACE };
            let c = &mut self.world.colliders[feet];
            if c.collision_groups() != groups {
                c.set_collision_groups(groups);
            }
        }
    }

    /// Whether each fragment is in contact with the bucket now: the fragments among
    /// the plates' contact pairs with active contacts.
    fn touching(&self, bucket: RigidBodyHandle) -> Vec<bool> {
        let mut touching = vec![false; self.world.fragments.len()];
        for &plate in self.world.bodies[bucket].colliders() {
            for pair in self.world.narrow_phase.contact_pairs_with(plate) {
                let other = if pair.collider1 == plate { pair.collider2 } else { pair.collider1 };
                if let Some(&i) = self.snapshot.fragment_of.get(&other)
                    && pair.has_any_active_contact()
                {
                    touching[i] = true;
                }
            }
        }
        touching
    }
}

/// The episode's random stream and the snapshot its seed picks (its family).
fn pick(
    pile: &PileParams,
    rocks: &RockParams,
    multiscale: &MultiscaleParams,
    bucket_width_m: f64,
    dt: f64,
    seed: u64,
) -> (Rng, Arc<Snapshot>) {
    let mut rng = Rng::stream(seed, streams::MULTISCALE_PILE);
    let family = (rng.next_u64() % rocks.families as u64) as u32;
    let rocks = RockParams { physics_dt_s: dt, ..rocks.clone() };
    let spec = BuildSpec { pile: pile.clone(), rocks, multiscale: multiscale.clone(), bucket_width_m, family };
    (rng, snapshot(&spec))
}

impl Pile for MultiscalePile {
    fn reset(&mut self, seed: u64, sample_volume_m3: f64, variation: &Variation) {
        let p = self.pile.clone();
        let (mut rng, snap) = pick(&p, &self.rocks, &self.multiscale, self.shape.width_m, self.dt, seed);
        self.laws.reset(seed, sample_volume_m3, variation);
        self.continuum = snap.continuum.clone();
        self.surface = snap.surface.clone();
        self.world = snap.world.clone();
        self.snapshot = snap;
        self.surface_stale = false;
        self.since_surface_s = 0.0;
        // Per-fragment density (bounded to 0.4-1.6 of the mean) and friction scaled by
        // the episode's resistance scale. No jitter (`RockParams::jitter_m` is the rock
        // pile's): a coarse layer on a face at its angle of repose is marginal, and a
        // 2 mm jitter set off slides of up to 2.9 m down it (measured); the episodes
        // differ by the continuum's heterogeneity, the densities and the family.
        let rho = p.rock_density_kg_m3;
        let friction = (self.rocks.rock_friction * variation.resistance_scale).min(1.5) as f32;
        for f in &self.world.fragments {
            let d = variation.density_scale
                * (rho + variation.heterogeneity * p.rock_density_sd_kg_m3 * rng.normal()).clamp(0.4 * rho, 1.6 * rho);
            let c = &mut self.world.colliders[f.collider];
            c.set_density(d as f32);
            c.set_friction(friction);
        }
        let mut shape = self.shape;
        shape.friction = (p.tool_friction * variation.resistance_scale).min(1.5);
        self.cell = Some(shape.insert(&mut self.world, Pose::from_translation(PARK)));
        self.placed = false;
        self.counter = 0;
        self.reaction = Wrench::default();
        self.oversize_contact = false;
        self.held = (0, 0.0, 0.0);
        self.continuum_in_m3 = 0.0;
        self.resettle();
    }

    fn engagement(&self, lip: Vector2<f64>, width_m: f64) -> Engagement {
        let (depth, penetration) = self.cut(lip, width_m);
        let mut eng = self.laws.laws(lip, width_m, depth, penetration);
        let laws = match eng.coupling {
            Coupling::Laws(l) => l,
            _ => Default::default(),
        };
        eng.coupling = Coupling::Combined(laws, self.reaction);
        eng.oversize = self.oversize_contact;
        eng
    }

    fn capture(&mut self, sweep: &Sweep) -> Capture {
        let target = bucket_pose(sweep.lip_to, sweep.floor_dir);
        if !self.placed {
            if let Some(cell) = &self.cell {
                self.world.bodies[cell.body].set_position(target, true);
            }
            self.placed = true;
        }
        let (depth, penetration) = self.cut(sweep.lip_to, sweep.width_m);
        if depth > 0.0 && penetration > 0.0 {
            self.laws.advance_path((sweep.lip_to - sweep.lip_from).norm() + sweep.curl_arc_m);
        }
        let taken = self.dig_continuum(sweep);
        self.continuum_in_m3 += taken;
        let before = self.held;
        self.counter += 1;
        if self.counter.is_multiple_of(self.stride) {
            self.physics_step(target);
        }
        // Fragments count at the bulk volume they take up in the bucket.
        let bulk = |solid: f64| solid / (1.0 - self.multiscale.layer_porosity);
        Capture {
            volume_m3: taken + bulk(self.held.2) - bulk(before.2),
            mass_kg: taken * self.laws.bulk_density() + self.held.1 - before.1,
        }
    }

    fn bulk_density(&self) -> f64 {
        self.laws.bulk_density()
    }

    fn floor(&self) -> &FloorParams {
        &self.pile.floor
    }

    fn settled(&self) -> bool {
        self.laws.settled()
    }

    fn simulated_contents_kg(&self) -> f64 {
        self.held.1
    }

    fn has_bodies(&self) -> bool {
        true
    }

    fn surface_height_m(&self, x: f64) -> Option<f64> {
        Some(self.continuum.height_at(x, 0.0))
    }

    fn fragment_discs(&self, out: &mut Vec<Disc>) {
        let b = &self.world.bodies;
        out.extend(self.world.fragments.iter().map(|f| {
            let t = b[f.body].translation();
            Disc { x_m: t.x as f64, z_m: t.z as f64, radius_m: 0.5 * f.size_m, oversize: f.oversize }
        }));
    }
}
