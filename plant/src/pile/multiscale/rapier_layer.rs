//! The multiscale pile's coarse layer in rapier3d (`CoarseSolver::Rapier`): the rock
//! pile's convex hulls, each resting on the continuum's tiled surface (`surface.rs`)
//! on balls at its vertices (its feet), with the rock pile's bucket and load cell.

use std::collections::HashMap;
use std::sync::Arc;

use nalgebra::Vector2;
use rapier3d::prelude::*;

use super::continuum::Continuum;
use super::layer_io::{Episode, LayerStep, Placed};
use super::params::MultiscaleParams;
use super::surface::Surface;
use crate::pile::rocks::RockParams;
use crate::pile::rocks::bucket::{BucketShape, LoadCell, bucket_pose, settle as settle_world};
use crate::pile::rocks::fragments::Fragment;
use crate::pile::rocks::pour::POUR_DAMPING;
use crate::pile::rocks::world::{FEET, FragmentRecord, RockWorld, SURFACE};
use crate::pile::{Disc, PileParams};
use crate::rng::Rng;

/// The collision groups of feet that rest on the continuum.
pub const FEET_ON_SURFACE: InteractionGroups = InteractionGroups::new(FEET, SURFACE, InteractionTestMode::And);

/// Radius of a fragment's feet, in its sizes [-].
const FOOT_SIZES: f64 = 0.08;

/// The rapier world of a coarse layer and its bucket.
#[derive(Debug, Clone)]
pub struct RapierLayer {
    /// Floor, walls, the continuum's surface, the fragments and the bucket.
    world: RockWorld,
    /// The continuum's surface as the fragments' feet meet it.
    surface: Surface,
    /// Index in `world.fragments` of each fragment's (hull) collider.
    fragment_of: Arc<HashMap<ColliderHandle, usize>>,
    cell: Option<LoadCell>,
}

impl RapierLayer {
    /// Builds the layer: the enclosure, the continuum's surface, the fragments placed
    /// as `placed` (oriented by `rng`), poured damped and settled, then settled again
    /// undamped, the far ones frozen.
    pub fn build(
        (p, r, m): (&PileParams, &RockParams, &MultiscaleParams),
        continuum: &Continuum,
        (width, back_x, mean): (f64, f64, f64),
        placed: Vec<Placed<Fragment>>,
        rng: &mut Rng,
    ) -> Self {
        let mut world = RockWorld::new(r.physics_dt_s, r.substeps);
        world.add_enclosure(width, back_x, p.height_m, r.rock_friction);
        let surface_stride = ((m.surface_spacing_sizes * mean / continuum.cell_m()).floor() as usize).max(1);
        let surface = Surface::build(&mut world, continuum, surface_stride, m.surface_tile_m, m.surface_friction);
        for Placed { centre, fragment: frag, oversize, .. } in placed {
            let axis = Vector::new(rng.normal() as f32, rng.normal() as f32, rng.normal() as f32).normalize_or_zero();
            let rotation = Rotation::from_scaled_axis(axis * (rng.uniform() * std::f64::consts::PI) as f32);
            let feet = feet(&frag);
            let pose = Pose::from_parts(centre, rotation);
            let (body, handle) = world.add_fragment(pose, frag.shape, p.rock_density_kg_m3, r.rock_friction, POUR_DAMPING, false);
            let feet = ColliderBuilder::new(feet)
                .density(0.0)
                .friction(m.surface_friction as f32)
                .restitution(0.0)
                .collision_groups(FEET_ON_SURFACE);
            let feet = world.colliders.insert_with_parent(feet, body, &mut world.bodies);
            world.fragments.push(FragmentRecord { body, collider: handle, size_m: frag.size_m, oversize, frozen: false, feet: Some(feet) });
        }
        for _ in 0..(r.settle_s / r.physics_dt_s).ceil() as usize {
            world.step();
        }
        // Undamped and settled again, none asleep: the pour's damping would let fragments
        // rest on slopes they slide down without it. Then they may sleep.
        for f in &world.fragments {
            let b = &mut world.bodies[f.body];
            b.set_linear_damping(0.0);
            b.set_angular_damping(r.rolling_damping_per_s as f32);
        }
        for _ in 0..(r.settle_s / r.physics_dt_s).ceil() as usize {
            world.step();
        }
        for f in &mut world.fragments {
            let b = &mut world.bodies[f.body];
            *b.activation_mut() = if r.sleep { RigidBodyActivation::active() } else { RigidBodyActivation::cannot_sleep() };
            if b.translation().x as f64 > r.freeze_beyond_m {
                b.set_body_type(RigidBodyType::Fixed, false);
                f.frozen = true;
            }
        }
        let fragment_of = Arc::new(world.fragments.iter().enumerate().map(|(i, f)| (f.collider, i)).collect());
        RapierLayer { world, surface, fragment_of, cell: None }
    }

    /// Each fragment's centre [m], size [m] and mass at the preset's density [kg].
    pub fn fragments(&self) -> Vec<([f64; 3], f64, f64)> {
        let w = &self.world;
        w.fragments
            .iter()
            .map(|f| {
                let t = w.bodies[f.body].translation();
                ([t.x as f64, t.y as f64, t.z as f64], f.size_m, w.colliders[f.collider].mass() as f64)
            })
            .collect()
    }

    /// Number of fragments.
    pub fn fragment_count(&self) -> usize {
        self.world.fragments.len()
    }

    /// Fragments that are dynamic and awake now.
    pub fn awake_fragments(&self) -> usize {
        self.world.awake_fragments()
    }

    /// Largest fragment speed [m/s].
    pub fn max_fragment_speed(&self) -> f64 {
        self.world.max_fragment_speed()
    }

    /// Position of the fastest fragment [m].
    pub fn fastest_fragment(&self) -> [f64; 3] {
        let b = &self.world.bodies;
        let f = self.world.fragments.iter().max_by(|a, c| b[a.body].linvel().length().total_cmp(&b[c.body].linvel().length()));
        f.map(|f| b[f.body].translation()).map(|t| [t.x as f64, t.y as f64, t.z as f64]).unwrap_or_default()
    }

    /// Centres of the fragments (only the oversize ones if `oversize_only`) [m].
    pub fn positions(&self, oversize_only: bool) -> Vec<[f64; 3]> {
        let b = &self.world.bodies;
        self.world
            .fragments
            .iter()
            .filter(|f| f.oversize || !oversize_only)
            .map(|f| b[f.body].translation())
            .map(|t| [t.x as f64, t.y as f64, t.z as f64])
            .collect()
    }

    /// Every fragment as a disc in the pile's x-z plane.
    pub fn discs(&self, out: &mut Vec<Disc>) {
        let b = &self.world.bodies;
        out.extend(self.world.fragments.iter().map(|f| {
            let t = b[f.body].translation();
            Disc { x_m: t.x as f64, z_m: t.z as f64, radius_m: 0.5 * f.size_m, oversize: f.oversize }
        }));
    }

    /// Advances `seconds` in steps of `dt_s` with the bucket where it is.
    pub fn settle(&mut self, dt_s: f64, seconds: f64) {
        settle_world(&mut self.world, self.cell.as_mut(), dt_s, seconds);
    }

    /// Rebuilds the tiles of the surface under which the continuum changed.
    pub fn update_surface(&mut self, continuum: &Continuum) {
        self.surface.update(&mut self.world, continuum);
    }

    /// Gives each fragment the episode's density and friction (`episode.density` draws
    /// each in turn) and parks the bucket at `park`.
    pub fn prepare(&mut self, episode: &mut Episode, shape: &BucketShape, park: Vector2<f64>) {
        for f in &self.world.fragments {
            let c = &mut self.world.colliders[f.collider];
            c.set_density(episode.density() as f32);
            c.set_friction(episode.rock_friction as f32);
        }
        let park = Pose::from_translation(Vector::new(park.x as f32, 0.0, park.y as f32));
        self.cell = Some(shape.insert(&mut self.world, park));
    }

    /// Puts the bucket at the lip `lip` with its floor along `floor_dir`.
    pub fn place(&mut self, lip: Vector2<f64>, floor_dir: Vector2<f64>) {
        if let Some(cell) = &self.cell {
            self.world.bodies[cell.body].set_position(bucket_pose(lip, floor_dir), true);
        }
    }

    /// One physics step of `dt_s` with the bucket driven onto the lip `lip` and its
    /// floor along `floor_dir`; None before the bucket is in the world.
    pub fn step(&mut self, lip: Vector2<f64>, floor_dir: Vector2<f64>, shape: &BucketShape, dt_s: f64) -> Option<LayerStep> {
        let target = bucket_pose(lip, floor_dir);
        let dt = dt_s as f32;
        let cell = self.cell.as_mut()?;
        cell.drive(&mut self.world, target, dt);
        self.world.step();
        cell.read(&self.world, dt);
        let reaction = cell.wrench(&self.world, &target);
        let bucket = cell.body;
        let touching = self.touching(bucket);
        let oversize_contact = self.world.fragments.iter().zip(&touching).any(|(f, &t)| f.oversize && t);
        self.yield_to_bucket(&touching);
        let to_bucket = self.world.bodies[bucket].position().inverse();
        let mut held = (0, 0.0, 0.0);
        for f in &self.world.fragments {
            let b = &self.world.bodies[f.body];
            if shape.holds(&to_bucket, b.mass_properties().world_com) {
                held.0 += 1;
                held.1 += b.mass() as f64;
                held.2 += std::f64::consts::PI / 6.0 * f.size_m.powi(3);
            }
        }
        Some(LayerStep { reaction, oversize_contact, held })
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
                if let Some(&i) = self.fragment_of.get(&other)
                    && pair.has_any_active_contact()
                {
                    touching[i] = true;
                }
            }
        }
        touching
    }
}

/// The balls a fragment rests on the continuum with: one at every vertex of its hull,
/// inside it and reaching it. The continuum's surface touches only these (a ball on a
/// triangle is a cheap contact; a hull on a triangle costs a polyhedral clipping per
/// triangle under it: 2.4x the whole step's time on the coarse layer, measured),
/// while rock, bucket, floor and walls touch the hull. Massless: the hull carries the
/// fragment's mass.
fn feet(frag: &Fragment) -> SharedShape {
    let r = (FOOT_SIZES * frag.size_m) as f32;
    let balls = frag
        .shape
        .as_convex_polyhedron()
        .expect("fragments are convex hulls")
        .points()
        .iter()
        .map(|v| {
            let inward = if v.length() > r { *v * (1.0 - r / v.length()) } else { Vector::ZERO };
            (Pose::from_translation(inward), SharedShape::ball(r))
        })
        .collect();
    SharedShape::compound(balls)
}
