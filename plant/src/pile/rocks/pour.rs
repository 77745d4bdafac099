//! Building a pile: pour fragments as a column against the back wall, let it
//! collapse and settle into a face at the rock's angle of repose, move the toe to
//! x = 0, freeze the far part, and keep the result as a snapshot. Snapshots are
//! built once per process for each (pile, rock parameters, bucket width, family,
//! settled) and shared; every episode clones one.

use std::sync::Arc;

use rapier3d::prelude::*;

use super::fragments::{Fragment, fragment, mean_volume, ordinary_size};
use super::params::RockParams;
use super::shared::shared;
use super::world::{FragmentRecord, RockWorld};
use crate::pile::PileParams;
use crate::rng::Rng;
use crate::streams;

/// Linear and angular damping of fragments while a pile is poured [1/s]; removed
/// once it has settled.
pub(crate) const POUR_DAMPING: f32 = 2.0;

/// What a snapshot is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct PourSpec {
    /// The rock and pile geometry.
    pub pile: PileParams,
    /// How the rock world is built and stepped.
    pub rocks: RockParams,
    /// Bucket width, which sets the pile's width and length [m].
    pub bucket_width_m: f64,
    /// Seed family [-].
    pub family: u32,
    /// Settled (densely packed) rather than freshly disturbed.
    pub settled: bool,
}

/// A settled pile, ready to be cloned into an episode.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The world, toe at x = 0.
    pub world: RockWorld,
    /// Factor every fragment size was scaled by (1: the pile's own sizes) [-].
    pub coarse_grain: f64,
    /// Height of the settled pile (95th percentile of fragment tops) [m].
    pub height_m: f64,
    /// Rise per metre of the settled face, fitted to its surface [-].
    pub face_slope: f64,
    /// Porosity of the settled pile: 1 - fragment volume / volume under its surface [-].
    pub porosity: f64,
}

/// The shared snapshot for `spec`, built on first use.
pub fn snapshot(spec: &PourSpec) -> Arc<Snapshot> {
    shared(format!("{spec:?}"), || pour(spec))
}

/// Geometry of the pile as built.
struct Layout {
    width: f64,
    back_x: f64,
    column_length: f64,
    mean: f64,
    sd: f64,
    coarse_grain: f64,
    count: usize,
}

fn layout(spec: &PourSpec) -> Layout {
    let (p, r) = (&spec.pile, &spec.rocks);
    let width = spec.bucket_width_m * (1.0 + 2.0 * r.side_clearance_widths);
    let toe_to_top = p.height_m / p.face_angle_rad.tan();
    let top = r.top_length_widths * spec.bucket_width_m;
    let area = 0.5 * p.height_m * toe_to_top + p.height_m * top;
    let solid = area * width * (1.0 - p.porosity);
    let real = solid / mean_volume(p.fragment_size_m, p.fragment_size_sd_m, r.max_size_sd);
    let coarse_grain = (real / r.max_fragments as f64).cbrt().max(1.0);
    let (mean, sd) = (p.fragment_size_m * coarse_grain, p.fragment_size_sd_m * coarse_grain);
    let count = (solid / mean_volume(mean, sd, r.max_size_sd)).round() as usize;
    Layout { width, back_x: toe_to_top + top, column_length: top + 0.75 * toe_to_top, mean, sd, coarse_grain, count }
}

fn pour(spec: &PourSpec) -> Snapshot {
    let (p, r) = (&spec.pile, &spec.rocks);
    let lay = layout(spec);
    let mut rng = Rng::stream(spec.family as u64 ^ if spec.settled { streams::ROCK_POUR_SETTLED } else { 0 }, streams::ROCK_POUR);
    let mut world = RockWorld::new(r.physics_dt_s, r.substeps);
    world.add_enclosure(lay.width, lay.back_x, p.height_m, r.rock_friction);

    // Oversize fragments first, at the bottom of the column, then the lattice.
    let friction = if spec.settled { r.settling_friction } else { r.rock_friction };
    let mut placed: Vec<(Vector, Fragment, bool)> = Vec::new();
    let oversize = (rng.poisson(p.oversize_mean_count) as usize).min(8);
    for _ in 0..oversize {
        let size = lay.mean + rng.range(2.5, 4.0) * lay.sd;
        let frag = fragment(&mut rng, size);
        let rad = frag.bounding_radius_m;
        let x = lay.back_x - lay.column_length + rad + rng.uniform() * (lay.column_length - 2.0 * rad).max(0.0);
        let y = (rng.uniform() - 0.5) * (lay.width - 2.0 * rad).max(0.0);
        let centre = Vector::new(x as f32, y as f32, (rad + 0.01) as f32);
        if placed.iter().all(|(c, f, _)| (c.distance(centre) as f64) > f.bounding_radius_m + rad) {
            placed.push((centre, frag, true));
        }
    }
    // Ordinary fragments, largest first, in layers whose spacing is the layer's largest
    // size: a compact block over the back of the footprint that collapses forward.
    let mut sizes: Vec<f64> = (0..lay.count).map(|_| ordinary_size(&mut rng, lay.mean, lay.sd, r.max_size_sd)).collect();
    sizes.sort_by(|a, b| b.total_cmp(a));
    let mut next = 0usize;
    let mut z = 0.0;
    while next < sizes.len() {
        let cell = sizes[next] * 1.25;
        let nx = ((lay.column_length / cell).floor() as usize).max(1);
        let ny = ((lay.width / cell).floor() as usize).max(1);
        for i in 0..nx * ny {
            if next >= sizes.len() {
                break;
            }
            let (ix, iy) = (i % nx, i / nx);
            let centre = Vector::new(
                (lay.back_x - (ix as f64 + 0.5) * cell) as f32,
                ((iy as f64 + 0.5) * cell - 0.5 * ny as f64 * cell) as f32,
                (z + 0.5 * cell) as f32,
            );
            let clear =
                placed.iter().filter(|(_, _, big)| *big).all(|(c, f, _)| (c.distance(centre) as f64) > f.bounding_radius_m + 0.5 * cell);
            if clear {
                placed.push((centre, fragment(&mut rng, sizes[next]), false));
                next += 1;
            }
        }
        z += cell;
    }
    for (centre, frag, big) in placed {
        let axis = Vector::new(rng.normal() as f32, rng.normal() as f32, rng.normal() as f32).normalize_or_zero();
        let rotation = Rotation::from_scaled_axis(axis * (rng.uniform() * std::f64::consts::PI) as f32);
        // Damped while poured so the collapse comes to rest in the settling time.
        let pose = Pose::from_parts(centre, rotation);
        let (body, handle) = world.add_fragment(pose, frag.shape, p.rock_density_kg_m3, friction, POUR_DAMPING, r.sleep);
        world.fragments.push(FragmentRecord { body, collider: handle, size_m: frag.size_m, oversize: big, frozen: false, feet: None });
    }

    // Collapse and settle; a settled pile gets its friction back and settles again.
    let steps = (r.settle_s / r.physics_dt_s).ceil() as usize;
    for _ in 0..steps {
        world.step();
    }
    if spec.settled {
        for f in &world.fragments {
            world.colliders[f.collider].set_friction(r.rock_friction as f32);
        }
        for _ in 0..steps / 3 {
            world.step();
        }
    }
    for f in &world.fragments {
        let b = &mut world.bodies[f.body];
        b.set_linear_damping(0.0);
        b.set_angular_damping(r.rolling_damping_per_s as f32);
    }

    // Toe: the 2nd percentile of the front edges of fragments on the floor (a few
    // strays roll out in front of it). The face's slope and the pile's section are
    // measured from its surface.
    let mut fronts: Vec<f64> = world
        .fragments
        .iter()
        .filter_map(|f| {
            let t = world.bodies[f.body].translation();
            ((t.z as f64) < f.size_m).then_some(t.x as f64 - 0.5 * f.size_m)
        })
        .collect();
    fronts.sort_by(f64::total_cmp);
    let toe = fronts.get(fronts.len() / 50).copied().unwrap_or(0.0);
    let tops: Vec<(f64, f64, f64)> = world
        .fragments
        .iter()
        .map(|f| {
            let t = world.bodies[f.body].translation();
            (t.x as f64, t.y as f64, t.z as f64 + 0.5 * f.size_m)
        })
        .collect();
    let mut heights: Vec<f64> = tops.iter().map(|t| t.2).collect();
    heights.sort_by(f64::total_cmp);
    let height_m = heights.get(heights.len() * 95 / 100).copied().unwrap_or(0.0);
    let face = fit_face(&tops, lay.mean, 0.5 * lay.width - lay.mean, height_m);
    let shift = Vector::new(-toe as f32, 0.0, 0.0);
    let handles: Vec<RigidBodyHandle> = world.bodies.iter().map(|(h, _)| h).collect();
    for hdl in handles {
        let b = &mut world.bodies[hdl];
        let t = b.translation() + shift;
        b.set_translation(t, false);
    }
    for f in &mut world.fragments {
        if world.bodies[f.body].translation().x as f64 > r.freeze_beyond_m {
            world.bodies[f.body].set_body_type(RigidBodyType::Fixed, false);
            f.frozen = true;
        }
    }
    let mass_kg = world.fragments.iter().map(|f| world.colliders[f.collider].mass() as f64).sum::<f64>();
    let porosity = 1.0 - mass_kg / p.rock_density_kg_m3 / (face.section_m2 * lay.width);
    Snapshot { world, coarse_grain: lay.coarse_grain, height_m, face_slope: face.slope, porosity }
}

/// The pile's face as measured from its surface.
struct Face {
    /// Rise of the face per metre [-].
    slope: f64,
    /// Area under the surface in the x-z plane [m^2].
    section_m2: f64,
}

/// The pile's face from its surface (the highest fragment top in every bin of
/// `bin_m` along x, over fragments within `half_width_m` of the centre line): the
/// slope is a line fitted where the surface rises from 20 % to 80 % of `height_m`,
/// in front of the flat top; the section is the area under the surface. `tops` are
/// (x, y, top z).
fn fit_face(tops: &[(f64, f64, f64)], bin_m: f64, half_width_m: f64, height_m: f64) -> Face {
    let x0 = tops.iter().map(|t| t.0).fold(f64::INFINITY, f64::min);
    let x1 = tops.iter().map(|t| t.0).fold(f64::NEG_INFINITY, f64::max);
    let bins = (((x1 - x0) / bin_m).ceil() as usize).max(1);
    let mut surface = vec![0.0f64; bins];
    for &(x, _, z) in tops.iter().filter(|t| t.1.abs() <= half_width_m) {
        let i = (((x - x0) / bin_m) as usize).min(bins - 1);
        surface[i] = surface[i].max(z);
    }
    let mut points = Vec::new();
    for (i, &z) in surface.iter().enumerate() {
        if z > 0.8 * height_m {
            break;
        }
        if z >= 0.2 * height_m {
            points.push((x0 + (i as f64 + 0.5) * bin_m, z));
        }
    }
    let n = points.len() as f64;
    let (mx, mz) = (points.iter().map(|p| p.0).sum::<f64>() / n, points.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxz: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - mz)).sum();
    let fitted = sxz / sxx;
    let slope = if points.len() >= 3 && fitted > 0.05 { fitted } else { height_m / (x1 - x0).max(bin_m) };
    let section_m2 = surface.iter().sum::<f64>() * bin_m;
    Face { slope, section_m2 }
}
