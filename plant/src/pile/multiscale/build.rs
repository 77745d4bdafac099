//! Building a multiscale pile: the continuum as a wedge set back from the preset's
//! surface by the coarse layer's thickness, the oversize boulders laid on its face,
//! the layer's fragments rained over the whole footprint and settled onto it, the
//! far part frozen, and the result measured (height, face, bulk density) and kept as
//! a snapshot. Snapshots are built once per process for each (pile, parameters,
//! bucket width, family) and shared; every episode clones one.

use std::collections::HashMap;
use std::sync::Arc;

use rapier3d::prelude::*;

use super::continuum::{Continuum, Wedge};
use super::params::MultiscaleParams;
use super::surface::Surface;
use crate::pile::PileParams;
use crate::pile::rocks::RockParams;
use crate::pile::rocks::fragments::{Fragment, fragment, mean_volume, ordinary_size};
use crate::pile::rocks::pour::POUR_DAMPING;
use crate::pile::rocks::shared::shared;
use crate::pile::rocks::world::{FEET, FragmentRecord, RockWorld, SURFACE};
use crate::rng::Rng;
use crate::streams;

/// Length of continuum in front of the toe, where slumped material can run [m].
const FRONT_M: f64 = 2.0;

/// What a snapshot is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildSpec {
    /// The rock and pile geometry.
    pub pile: PileParams,
    /// How the rapier world is built and stepped.
    pub rocks: RockParams,
    /// The split between continuum and bodies.
    pub multiscale: MultiscaleParams,
    /// Bucket width, which sets the pile's width and the continuum's cells [m].
    pub bucket_width_m: f64,
    /// Seed family [-].
    pub family: u32,
}

/// A built pile, ready to be cloned into an episode.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The rapier world: floor, walls, the continuum's surface, the fragments.
    pub world: RockWorld,
    /// The continuum's surface as the fragments' feet meet it.
    pub surface: Surface,
    /// Index in `world.fragments` of each fragment's (hull) collider.
    pub fragment_of: HashMap<ColliderHandle, usize>,
    /// The continuum.
    pub continuum: Continuum,
    /// Where the continuum's face meets the floor [m].
    pub continuum_toe_m: f64,
    /// Rise per metre of the continuum's face [-].
    pub continuum_slope: f64,
    /// Width between the side walls [m].
    pub width_m: f64,
    /// Factor the layer's fragment sizes were scaled by (1: the preset's) [-].
    pub coarse_grain: f64,
    /// Height of the pile as built (95th percentile of the surface over the
    /// fragments and the continuum) [m].
    pub height_m: f64,
    /// Rise per metre of the built face, fitted to its surface [-].
    pub face_slope: f64,
    /// Bulk density as built at the preset's rock density: fragments' and continuum's
    /// mass over the volume under the surface [kg/m^3].
    pub bulk_density_kg_m3: f64,
    /// Share of the pile's mass in rigid fragments [-].
    pub body_mass_share: f64,
}

/// The shared snapshot for `spec`, built on first use.
pub fn snapshot(spec: &BuildSpec) -> Arc<Snapshot> {
    shared(format!("{spec:?}"), || build(spec))
}

fn build(spec: &BuildSpec) -> Snapshot {
    let (p, r, m) = (&spec.pile, &spec.rocks, &spec.multiscale);
    let mut rng = Rng::stream(spec.family as u64, streams::MULTISCALE_BUILD);
    let width = spec.bucket_width_m * (1.0 + 2.0 * r.side_clearance_widths);
    let (h, slope) = (p.height_m, p.face_angle_rad.tan());
    let back_x = h / slope + r.top_length_widths * spec.bucket_width_m;

    // The coarse layer's fragments: the preset's sizes (scaled), coarse-grained if
    // the layer would need more than `max_fragments`.
    let (mut mean, mut sd) = (p.fragment_size_m * m.body_size_scale, p.fragment_size_sd_m * m.body_size_scale);
    let thickness = m.layer_sizes * mean;
    // The continuum: the preset's wedge set back by the layer's thickness, normal to
    // the face.
    let setback = thickness / p.face_angle_rad.sin();
    let cell = spec.bucket_width_m / m.cells_across_bucket;
    let repose = (p.face_angle_rad + m.repose_margin_rad).tan();
    let continuum = Continuum::wedge(&Wedge {
        front_m: -FRONT_M,
        back_m: back_x,
        width_m: width,
        cell_m: cell,
        toe_m: setback,
        face_slope: slope,
        height_m: h - thickness,
        repose_slope: repose,
    });
    let preset_section = 0.5 * h * h / slope + h * (back_x - h / slope);
    let layer_m3 = (preset_section * width - continuum.volume_m3()).max(0.0);
    let solid = layer_m3 * (1.0 - m.layer_porosity);
    let real = solid / mean_volume(mean, sd, r.max_size_sd);
    let coarse_grain = (real / r.max_fragments as f64).cbrt().max(1.0);
    mean *= coarse_grain;
    sd *= coarse_grain;
    let count = (solid / mean_volume(mean, sd, r.max_size_sd)).round() as usize;

    let mut world = RockWorld::new(r.physics_dt_s, r.substeps);
    world.add_enclosure(width, back_x, h, r.rock_friction);
    let surface_stride = ((m.surface_spacing_sizes * mean / cell).floor() as usize).max(1);
    let surface = Surface::build(&mut world, &continuum, surface_stride, m.surface_tile_m, m.surface_friction);

    // Oversize boulders first, on the continuum's face where a bucket digs, then the
    // layer rained over the footprint in sheets following the surface, largest first.
    let mut placed: Vec<(Vector, Fragment, bool)> = Vec::new();
    let toe_to_top = (h - thickness) / slope;
    for _ in 0..(rng.poisson(p.oversize_mean_count) as usize).min(8) {
        let size = p.fragment_size_m + rng.range(2.5, 4.0) * p.fragment_size_sd_m;
        let frag = fragment(&mut rng, size);
        let rad = frag.bounding_radius_m;
        let x = setback + rng.range(0.15, 0.8) * toe_to_top;
        let y = (rng.uniform() - 0.5) * (width - 2.0 * rad).max(0.0);
        let centre = Vector::new(x as f32, y as f32, (continuum.height_at(x, y) + rad) as f32);
        if placed.iter().all(|(c, f, _)| (c.distance(centre) as f64) > f.bounding_radius_m + rad) {
            placed.push((centre, frag, true));
        }
    }
    let mut sizes: Vec<f64> = (0..count).map(|_| ordinary_size(&mut rng, mean, sd, r.max_size_sd)).collect();
    sizes.sort_by(|a, b| b.total_cmp(a));
    let mut next = 0;
    let mut lift = 0.0;
    while next < sizes.len() {
        let spacing = sizes[next] * 1.2;
        let nx = ((back_x / spacing).floor() as usize).max(1);
        let ny = ((width / spacing).floor() as usize).max(1);
        for i in 0..nx * ny {
            if next >= sizes.len() {
                break;
            }
            let (x, y) = ((i % nx) as f64 * spacing + 0.5 * spacing, ((i / nx) as f64 + 0.5) * spacing - 0.5 * ny as f64 * spacing);
            let z = continuum.height_at(x, y) + lift + 0.6 * spacing;
            let centre = Vector::new(x as f32, y as f32, z as f32);
            let clear =
                placed.iter().filter(|(_, _, big)| *big).all(|(c, f, _)| (c.distance(centre) as f64) > f.bounding_radius_m + 0.5 * spacing);
            if clear {
                placed.push((centre, fragment(&mut rng, sizes[next]), false));
                next += 1;
            }
        }
        lift += spacing;
    }
    for (centre, frag, big) in placed {
        let axis = Vector::new(rng.normal() as f32, rng.normal() as f32, rng.normal() as f32).normalize_or_zero();
        let rotation = Rotation::from_scaled_axis(axis * (rng.uniform() * std::f64::consts::PI) as f32);
        let feet = feet(&frag);
        let pose = Pose::from_parts(centre, rotation);
        let (body, handle) = world.add_fragment(pose, frag.shape, p.rock_density_kg_m3, r.rock_friction, POUR_DAMPING, false);
        let feet =
            ColliderBuilder::new(feet).density(0.0).friction(m.surface_friction as f32).restitution(0.0).collision_groups(FEET_ON_SURFACE);
        let feet = world.colliders.insert_with_parent(feet, body, &mut world.bodies);
        world.fragments.push(FragmentRecord {
            body,
            collider: handle,
            size_m: frag.size_m,
            oversize: big,
            frozen: false,
            feet: Some(feet),
        });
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

    let body_mass = world.fragments.iter().map(|f| world.colliders[f.collider].mass() as f64).sum::<f64>();
    let continuum_mass = continuum.volume_m3() * p.rock_density_kg_m3 * (1.0 - p.porosity);
    let built = measure(&world, &continuum, back_x, width, mean);
    let bulk_density_kg_m3 = (body_mass + continuum_mass) / (built.section_m2 * width).max(1e-9);
    let fragment_of = world.fragments.iter().enumerate().map(|(i, f)| (f.collider, i)).collect();
    Snapshot {
        world,
        surface,
        fragment_of,
        continuum,
        continuum_toe_m: setback,
        continuum_slope: slope,
        width_m: width,
        coarse_grain,
        height_m: built.height_m,
        face_slope: built.slope,
        bulk_density_kg_m3,
        body_mass_share: body_mass / (body_mass + continuum_mass),
    }
}

/// The collision groups of feet that rest on the continuum.
pub const FEET_ON_SURFACE: InteractionGroups = InteractionGroups::new(FEET, SURFACE, InteractionTestMode::And);

/// Radius of a fragment's feet, in its sizes [-].
const FOOT_SIZES: f64 = 0.08;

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

/// The built pile's surface as measured.
struct Built {
    height_m: f64,
    slope: f64,
    section_m2: f64,
}

/// Measures the built surface on a grid of squares one mean fragment size across,
/// from the toe to the back wall and across the walls: each square's height is the
/// higher of the continuum at its centre and the tops of the fragments whose centres
/// lie in it; the profile along x is the mean across. Height: the profile's 95th
/// percentile; face: the rise from 20 % to 80 % of that height over the run between
/// where the profile first reaches each; section: the area under the profile from
/// the toe (x = 0) back.
fn measure(world: &RockWorld, continuum: &Continuum, back_x: f64, width: f64, bin: f64) -> Built {
    let (nx, ny) = (((back_x / bin).ceil() as usize).max(1), ((width / bin).floor() as usize).max(1));
    let dy = width / ny as f64;
    let mut grid = vec![0.0f64; nx * ny];
    for iy in 0..ny {
        for ix in 0..nx {
            grid[iy * nx + ix] = continuum.height_at((ix as f64 + 0.5) * bin, (iy as f64 + 0.5) * dy - 0.5 * width);
        }
    }
    for f in &world.fragments {
        let t = world.bodies[f.body].translation();
        let (x, y) = (t.x as f64, t.y as f64 + 0.5 * width);
        if x < 0.0 || y < 0.0 {
            continue;
        }
        let (ix, iy) = ((x / bin) as usize, (y / dy) as usize);
        if ix < nx && iy < ny {
            let g = &mut grid[iy * nx + ix];
            *g = g.max(t.z as f64 + 0.5 * f.size_m);
        }
    }
    let profile: Vec<f64> = (0..nx).map(|ix| (0..ny).map(|iy| grid[iy * nx + ix]).sum::<f64>() / ny as f64).collect();
    let mut sorted = profile.clone();
    sorted.sort_by(f64::total_cmp);
    let height_m = sorted[sorted.len() * 95 / 100];
    let reach = |frac: f64| profile.iter().position(|&z| z >= frac * height_m).map(|i| (i as f64 + 0.5) * bin).unwrap_or(back_x);
    let slope = 0.6 * height_m / (reach(0.8) - reach(0.2)).max(bin);
    Built { height_m, slope, section_m2: profile.iter().sum::<f64>() * bin }
}
