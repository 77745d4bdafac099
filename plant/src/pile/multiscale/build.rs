//! Building a multiscale pile: the continuum as a wedge set back from the preset's
//! surface by the coarse layer's thickness, the oversize boulders laid on its face,
//! the layer's fragments rained over the whole footprint and settled onto it, the
//! far part frozen, and the result measured (height, face, bulk density) and kept as
//! a snapshot. Snapshots are built once per process for each (pile, parameters,
//! bucket width, family) and shared; every episode clones one.

use std::sync::Arc;

use rapier3d::prelude::*;

use super::continuum::{Continuum, Wedge};
use super::layer::Layer;
use super::layer_io::Placed;
use super::params::{CoarseSolver, MultiscaleParams};
use super::rapier_layer::RapierLayer;
use super::sphere_layer::SphereLayer;
use crate::pile::PileParams;
use crate::pile::rocks::RockParams;
use crate::pile::rocks::bucket::BucketShape;
use crate::pile::rocks::fragments::{Fragment, fragment, mean_volume, ordinary_size};
use crate::pile::rocks::shared::shared;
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
    /// The bucket, whose width sets the pile's width and the continuum's cells.
    pub bucket: BucketShape,
    /// Seed family [-].
    pub family: u32,
}

/// A built pile, ready to be cloned into an episode.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The coarse layer: its fragments, the surface they rest on, and the bucket.
    pub(crate) layer: Layer,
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
    let width = spec.bucket.width_m * (1.0 + 2.0 * r.side_clearance_widths);
    let (h, slope) = (p.height_m, p.face_angle_rad.tan());
    let back_x = h / slope + r.top_length_widths * spec.bucket.width_m;

    // The coarse layer's fragments: the preset's sizes (scaled), coarse-grained if
    // the layer would need more than `max_fragments`.
    let (mut mean, mut sd) = (p.fragment_size_m * m.body_size_scale, p.fragment_size_sd_m * m.body_size_scale);
    let thickness = m.layer_sizes * mean;
    // The continuum: the preset's wedge set back by the layer's thickness, normal to
    // the face.
    let setback = thickness / p.face_angle_rad.sin();
    let cell = spec.bucket.width_m / m.cells_across_bucket;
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

    // Oversize boulders first, on the continuum's face where a bucket digs, then the
    // layer rained over the footprint in sheets following the surface, largest first.
    let mut placed: Vec<Placed<Fragment>> = Vec::new();
    let toe_to_top = (h - thickness) / slope;
    for _ in 0..(rng.poisson(p.oversize_mean_count) as usize).min(8) {
        let size = p.fragment_size_m + rng.range(2.5, 4.0) * p.fragment_size_sd_m;
        let frag = fragment(&mut rng, size);
        let rad = frag.bounding_radius_m;
        let x = setback + rng.range(0.15, 0.8) * toe_to_top;
        let y = (rng.uniform() - 0.5) * (width - 2.0 * rad).max(0.0);
        let centre = Vector::new(x as f32, y as f32, (continuum.height_at(x, y) + rad) as f32);
        if placed.iter().all(|f| (f.centre.distance(centre) as f64) > f.fragment.bounding_radius_m + rad) {
            placed.push(Placed { centre, size_m: frag.size_m, oversize: true, fragment: frag });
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
            let clear = placed
                .iter()
                .filter(|f| f.oversize)
                .all(|f| (f.centre.distance(centre) as f64) > f.fragment.bounding_radius_m + 0.5 * spacing);
            if clear {
                let frag = fragment(&mut rng, sizes[next]);
                placed.push(Placed { centre, size_m: frag.size_m, oversize: false, fragment: frag });
                next += 1;
            }
        }
        lift += spacing;
    }
    let layer = match m.coarse_solver {
        CoarseSolver::Rapier => Layer::Rapier(Box::new(RapierLayer::build((p, r, m), &continuum, (width, back_x, mean), placed, &mut rng))),
        CoarseSolver::Spheres => Layer::Spheres(Box::new(SphereLayer::build((p, r, m), &continuum, (width, back_x), &spec.bucket, placed))),
    };

    let fragments = layer.fragments();
    let body_mass = fragments.iter().map(|f| f.2).sum::<f64>();
    let continuum_mass = continuum.volume_m3() * p.rock_density_kg_m3 * (1.0 - p.porosity);
    let built = measure(&fragments, &continuum, back_x, width, mean);
    let bulk_density_kg_m3 = (body_mass + continuum_mass) / (built.section_m2 * width).max(1e-9);
    Snapshot {
        layer,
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
fn measure(fragments: &[([f64; 3], f64, f64)], continuum: &Continuum, back_x: f64, width: f64, bin: f64) -> Built {
    let (nx, ny) = (((back_x / bin).ceil() as usize).max(1), ((width / bin).floor() as usize).max(1));
    let dy = width / ny as f64;
    let mut grid = vec![0.0f64; nx * ny];
    for iy in 0..ny {
        for ix in 0..nx {
            grid[iy * nx + ix] = continuum.height_at((ix as f64 + 0.5) * bin, (iy as f64 + 0.5) * dy - 0.5 * width);
        }
    }
    for &(t, size_m, _) in fragments {
        let (x, y) = (t[0], t[1] + 0.5 * width);
        if x < 0.0 || y < 0.0 {
            continue;
        }
        let (ix, iy) = ((x / bin) as usize, (y / dy) as usize);
        if ix < nx && iy < ny {
            let g = &mut grid[iy * nx + ix];
            *g = g.max(t[2] + 0.5 * size_m);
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
