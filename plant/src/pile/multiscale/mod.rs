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
//! - The rigid fragments are the coarse layer on the surface and the oversize boulders
//!   under it, resting on the continuum through a height field brought up to it as it
//!   changes (`layer.rs`): either the rock pile's hulls and load cell in rapier3d
//!   (`rapier_layer.rs`) or spheres in the plant's own solver (`sphere_layer.rs`).
//!   Their reaction on the bucket, friction and the weight of those it holds
//!   included, is measured.
//!
//! The plant gets both (`Coupling::Combined`) and adds the weight of the continuum the
//! bucket holds; the payload is that continuum at its bulk density plus the fragments
//! in the bucket at their true masses.

mod build;
mod continuum;
mod layer;
mod layer_io;
mod params;
mod rapier_layer;
mod sphere_layer;
mod surface;

use std::sync::Arc;

use nalgebra::Vector2;

pub use build::{BuildSpec, Snapshot, snapshot};
pub use continuum::{Continuum, Wedge};
use layer::Layer;
use layer_io::Episode;
pub use params::{CoarseSolver, MultiscaleParams};
pub use rapier_layer::FEET_ON_SURFACE;

use super::rocks::bucket::BucketShape;
use super::{Capture, Coupling, Disc, Engagement, FloorParams, Pile, PileParams, ReducedPile, Sweep, Wrench};
use crate::pile::rocks::RockParams;
use crate::rng::Rng;
use crate::streams;
use crate::variation::Variation;

/// Where the bucket waits before the machine first places it, in the pile's x-z
/// plane [m].
const PARK: Vector2<f64> = Vector2::new(-50.0, 20.0);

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
    /// The coarse layer and the bucket in it.
    layer: Layer,
    /// True when the continuum changed since the surface was rebuilt.
    surface_stale: bool,
    /// Time since the surface was last updated [s].
    since_surface_s: f64,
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
        let snapshot = pick(&pile, &rocks, &multiscale, &shape, dt, seed).1;
        // The laws' pile: the bodies carry the oversize boulders.
        let law_params = Arc::new(PileParams { oversize_mean_count: 0.0, ..(*pile).clone() });
        let mut p = MultiscalePile {
            laws: ReducedPile::new(law_params, seed, sample_volume_m3),
            continuum: snapshot.continuum.clone(),
            layer: snapshot.layer.clone(),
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
        self.layer.fragment_count()
    }

    /// Number of fragments that move now (awake, not frozen).
    pub fn awake_fragments(&self) -> usize {
        self.layer.awake_fragments()
    }

    /// Largest fragment speed [m/s] (a pile at rest is near zero).
    pub fn max_fragment_speed(&self) -> f64 {
        self.layer.max_fragment_speed()
    }

    /// Position of the fastest fragment, world frame [m] (for diagnosing a pile that
    /// does not come to rest).
    pub fn fastest_fragment(&self) -> [f64; 3] {
        self.layer.fastest_fragment()
    }

    /// Centre positions of every fragment, world frame [m] (for tests and plots).
    pub fn fragment_positions(&self) -> Vec<[f64; 3]> {
        self.layer.positions(false)
    }

    /// Centre positions of the oversize fragments, world frame [m].
    pub fn oversize_positions(&self) -> Vec<[f64; 3]> {
        self.layer.positions(true)
    }

    /// What the bucket holds now: fragments (count, true mass [kg]) and continuum
    /// (bulk volume moved in [m^3]; the plant spills the excess over capacity).
    pub fn contents(&self) -> (usize, f64, f64) {
        (self.held.0, self.held.1, self.continuum_in_m3)
    }

    /// Advances the rock world by `seconds` with the bucket where it is.
    pub fn settle(&mut self, seconds: f64) {
        self.layer.settle(self.dt, seconds);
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
        // The opening sweeps through the material ahead of the lip by the pile's intake
        // rule (`intake.rs`), as the reduced pile's does.
        let advance = self.laws.params().intake.advance_m(sweep, sweep.opening_height_m);
        let fraction = advance / self.continuum.cell_m();
        let taken = self.continuum.scoop(lip.x, lip.y, sweep.opening_height_m, half, fraction, sweep.room_m3);
        let (lo, hi) = (lip.x.min(heel.x) - RELAX_REACH_M, lip.x.max(heel.x) + RELAX_REACH_M);
        let share = self.multiscale.flow_rate_per_s * self.plant_dt;
        let flowed = self.continuum.relax(lo, hi, self.multiscale.relax_sweeps, share);
        self.surface_stale |= taken > 0.0 || flowed;
        taken
    }

    fn physics_step(&mut self, sweep: &Sweep) {
        self.since_surface_s += self.dt;
        if self.surface_stale && self.since_surface_s + 1e-9 >= self.multiscale.surface_update_s {
            self.since_surface_s = 0.0;
            self.layer.update_surface(&self.continuum);
            self.surface_stale = false;
        }
        if let Some(step) = self.layer.step(sweep.lip_to, sweep.floor_dir, &self.shape, self.dt) {
            self.reaction = step.reaction;
            self.oversize_contact = step.oversize_contact;
            self.held = step.held;
        }
    }
}

/// The episode's random stream and the snapshot its seed picks (its family).
fn pick(
    pile: &PileParams,
    rocks: &RockParams,
    multiscale: &MultiscaleParams,
    bucket: &BucketShape,
    dt: f64,
    seed: u64,
) -> (Rng, Arc<Snapshot>) {
    let mut rng = Rng::stream(seed, streams::MULTISCALE_PILE);
    let family = (rng.next_u64() % rocks.families as u64) as u32;
    let rocks = RockParams { physics_dt_s: dt, ..rocks.clone() };
    let spec = BuildSpec { pile: pile.clone(), rocks, multiscale: multiscale.clone(), bucket: *bucket, family };
    (rng, snapshot(&spec))
}

impl Pile for MultiscalePile {
    fn reset(&mut self, seed: u64, sample_volume_m3: f64, variation: &Variation) {
        let p = self.pile.clone();
        let (rng, snap) = pick(&p, &self.rocks, &self.multiscale, &self.shape, self.dt, seed);
        self.laws.reset(seed, sample_volume_m3, variation);
        self.continuum = snap.continuum.clone();
        self.layer = snap.layer.clone();
        self.snapshot = snap;
        self.surface_stale = false;
        self.since_surface_s = 0.0;
        // Per-fragment density (bounded to 0.4-1.6 of the mean) and friction scaled by
        // the episode's resistance scale. No jitter (`RockParams::jitter_m` is the rock
        // pile's): a coarse layer on a face at its angle of repose is marginal, and a
        // 2 mm jitter set off slides of up to 2.9 m down it (measured); the episodes
        // differ by the continuum's heterogeneity, the densities and the family.
        let mut episode = Episode {
            rng,
            density_kg_m3: p.rock_density_kg_m3,
            density_sd_kg_m3: variation.heterogeneity * p.rock_density_sd_kg_m3,
            density_scale: variation.density_scale,
            rock_friction: ((self.rocks.rock_friction * variation.resistance_scale).min(1.5) as f32) as f64,
        };
        let mut shape = self.shape;
        shape.friction = (p.tool_friction * variation.resistance_scale).min(1.5);
        self.layer.prepare(&mut episode, &shape, PARK);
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
        if !self.placed {
            self.layer.place(sweep.lip_to, sweep.floor_dir);
            self.placed = true;
        }
        let (depth, penetration) = self.cut(sweep.lip_to, sweep.width_m);
        self.laws.advance(sweep, depth > 0.0 && penetration > 0.0);
        let taken = self.dig_continuum(sweep);
        self.continuum_in_m3 += taken;
        let before = self.held;
        self.counter += 1;
        if self.counter.is_multiple_of(self.stride) {
            self.physics_step(sweep);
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
        self.layer.discs(out);
    }
}
