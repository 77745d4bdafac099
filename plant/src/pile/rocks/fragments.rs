//! Fragment shapes and sizes: convex hulls of random points on a squashed,
//! elongated ellipsoid, scaled to the volume of the drawn size (size = diameter of
//! the sphere of equal volume), so mass follows density exactly.

use rapier3d::prelude::{SharedShape, Vector};

use crate::rng::Rng;
use crate::streams;

/// Points on each fragment's hull [-].
const HULL_POINTS: usize = 10;

/// One fragment's shape, scaled to its size.
pub struct Fragment {
    /// Equivalent diameter [m].
    pub size_m: f64,
    /// The convex hull, centred on its centre of mass.
    pub shape: SharedShape,
    /// Radius of the sphere around the centre that holds the hull [m].
    pub bounding_radius_m: f64,
}

/// A fragment of equivalent diameter `size_m` with a shape drawn from `rng`:
/// axes in the ratio 1 : 0.6-0.9 : 0.35-0.6 (blasted rock is blocky and flattish),
/// points at 70-100 % of the ellipsoid's radius (angular faces).
pub fn fragment(rng: &mut Rng, size_m: f64) -> Fragment {
    let axes = [1.0, rng.range(0.6, 0.9), rng.range(0.35, 0.6)];
    let mut points = Vec::with_capacity(HULL_POINTS);
    for _ in 0..HULL_POINTS {
        // A direction uniform on the sphere, then a radius.
        let (x, y, z) = (rng.normal(), rng.normal(), rng.normal());
        let n = (x * x + y * y + z * z).sqrt().max(1e-9);
        let r = rng.range(0.7, 1.0);
        points.push([x / n * r * axes[0], y / n * r * axes[1], z / n * r * axes[2]]);
    }
    let unit = hull(&points, 1.0);
    let mp = unit.mass_properties(1.0);
    let volume = mp.mass() as f64;
    let target = std::f64::consts::PI / 6.0 * size_m.powi(3);
    let scale = (target / volume).cbrt();
    let com = mp.local_com;
    let centred: Vec<[f64; 3]> = points.iter().map(|p| [p[0] - com.x as f64, p[1] - com.y as f64, p[2] - com.z as f64]).collect();
    let shape = hull(&centred, scale);
    let bounding = centred.iter().map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()).fold(0.0, f64::max) * scale;
    Fragment { size_m, shape, bounding_radius_m: bounding }
}

fn hull(points: &[[f64; 3]], scale: f64) -> SharedShape {
    let pts: Vec<Vector> =
        points.iter().map(|p| Vector::new((p[0] * scale) as f32, (p[1] * scale) as f32, (p[2] * scale) as f32)).collect();
    SharedShape::convex_hull(&pts).expect("10 points in general position span a hull")
}

/// Fragment sizes: normal with the pile's mean and sd, truncated to
/// [0.4 mean, mean + `max_sd` sd] [m].
pub fn ordinary_size(rng: &mut Rng, mean_m: f64, sd_m: f64, max_sd: f64) -> f64 {
    let lo = 0.4 * mean_m;
    let hi = mean_m + max_sd * sd_m;
    loop {
        let s = mean_m + sd_m * rng.normal();
        if s >= lo && s <= hi.max(lo) {
            return s;
        }
    }
}

/// Mean volume of a fragment of the truncated distribution, by sampling [m^3].
pub fn mean_volume(mean_m: f64, sd_m: f64, max_sd: f64) -> f64 {
    let mut rng = Rng::stream(7, streams::FRAGMENT_SHAPES);
    let n = 4000;
    let sum: f64 = (0..n).map(|_| ordinary_size(&mut rng, mean_m, sd_m, max_sd).powi(3)).sum();
    std::f64::consts::PI / 6.0 * sum / n as f64
}
