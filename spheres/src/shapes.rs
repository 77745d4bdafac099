//! What spheres touch besides each other: half-spaces, boxes the caller moves, and a
//! height field. Each is static unless the caller moves it (`SphereWorld::move_box`).

use nalgebra::{Matrix3, Vector3};

/// A shape's index in its world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ShapeId(pub usize);

/// A static or kinematic shape.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// The side of the plane through `point` that `normal` points away from is solid.
    HalfSpace {
        /// A point on the plane [m].
        point: Vector3<f64>,
        /// Unit normal, out of the solid [-].
        normal: Vector3<f64>,
        /// Friction with spheres [-].
        friction: f64,
    },
    /// A box, moved by the caller (the solver carries it along its velocities within
    /// a step).
    Box {
        /// Centre [m].
        centre: Vector3<f64>,
        /// World from box frame [-].
        rotation: Matrix3<f64>,
        /// Half extents along the box's axes [m].
        half: Vector3<f64>,
        /// Velocity of the centre [m/s].
        velocity: Vector3<f64>,
        /// Angular velocity [rad/s].
        angular_velocity: Vector3<f64>,
        /// Friction with spheres [-].
        friction: f64,
    },
    /// A height field over the x-y plane, solid below its surface and one-sided: it
    /// touches only spheres whose centres are above it.
    HeightField(HeightField),
}

impl Shape {
    /// Friction with spheres [-].
    pub fn friction(&self) -> f64 {
        match self {
            Shape::HalfSpace { friction, .. } | Shape::Box { friction, .. } => *friction,
            Shape::HeightField(h) => h.friction,
        }
    }

    /// The point a shape's moment is taken about: a box's centre, else the origin [m].
    pub fn reference(&self) -> Vector3<f64> {
        match self {
            Shape::Box { centre, .. } => *centre,
            _ => Vector3::zeros(),
        }
    }

    /// Velocity of the shape's material at `point` [m/s].
    pub fn velocity_at(&self, point: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Shape::Box { centre, velocity, angular_velocity, .. } => velocity + angular_velocity.cross(&(point - centre)),
            _ => Vector3::zeros(),
        }
    }

    /// Outward normal and separation of a sphere of radius `r` at `c` from this
    /// shape [-, m], or None when it is farther than `reach`.
    pub fn separation(&self, c: &Vector3<f64>, r: f64, reach: f64) -> Option<(Vector3<f64>, f64)> {
        match self {
            Shape::HalfSpace { point, normal, .. } => {
                let sep = (c - point).dot(normal) - r;
                (sep < reach).then_some((*normal, sep))
            }
            Shape::Box { centre, rotation, half, .. } => {
                let local = rotation.transpose() * (c - centre);
                let outside = local.zip_map(half, |p, h| (p.abs() - h).max(0.0));
                if outside.iter().any(|&o| o > r + reach) {
                    return None;
                }
                let (n_local, dist) = if outside == Vector3::zeros() {
                    // Centre inside: out through the nearest face.
                    let depth = half - local.abs();
                    let k = depth.imin();
                    let mut n = Vector3::zeros();
                    n[k] = if local[k] >= 0.0 { 1.0 } else { -1.0 };
                    (n, -depth[k])
                } else {
                    let d = local.zip_map(&outside, |p, o| o * p.signum());
                    let dist = d.norm();
                    (d / dist, dist)
                };
                let sep = dist - r;
                (sep < reach).then(|| (rotation * n_local, sep))
            }
            Shape::HeightField(h) => {
                let (z, gx, gy) = h.height_and_slope(c.x, c.y);
                // One-sided: a sphere whose centre is under the surface is inside the
                // material, which flows around it; the field holds spheres up, never
                // pushes them down or out from within.
                if c.z < z {
                    return None;
                }
                let n = Vector3::new(-gx, -gy, 1.0);
                let norm = n.norm();
                // Distance to the tangent plane under the centre.
                let sep = (c.z - z) / norm - r;
                (sep < reach).then(|| (n / norm, sep))
            }
        }
    }
}

/// Heights on a regular grid over x-y, bilinear between nodes, held at the edge
/// values beyond them.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightField {
    /// Position of node (0, 0) [m].
    pub origin: [f64; 2],
    /// Node spacing [m].
    pub spacing_m: f64,
    /// Nodes along x and y [-].
    pub nodes: [usize; 2],
    /// Heights, x fastest [m].
    pub heights: Vec<f64>,
    /// Friction with spheres [-].
    pub friction: f64,
}

impl HeightField {
    /// Height and slopes dz/dx, dz/dy at (x, y) [m, -, -].
    pub fn height_and_slope(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let [nx, ny] = self.nodes;
        let s = self.spacing_m;
        let clamp = |v: f64, n: usize| (v / s).clamp(0.0, (n - 1) as f64 - 1e-9);
        let (fx, fy) = (clamp(x - self.origin[0], nx), clamp(y - self.origin[1], ny));
        let (ix, iy) = ((fx as usize).min(nx.saturating_sub(2)), (fy as usize).min(ny.saturating_sub(2)));
        let (tx, ty) = (fx - ix as f64, fy - iy as f64);
        let at = |i: usize, j: usize| self.heights[(iy + j).min(ny - 1) * nx + (ix + i).min(nx - 1)];
        let (z00, z10, z01, z11) = (at(0, 0), at(1, 0), at(0, 1), at(1, 1));
        let z = z00 * (1.0 - tx) * (1.0 - ty) + z10 * tx * (1.0 - ty) + z01 * (1.0 - tx) * ty + z11 * tx * ty;
        // Beyond the edge the field is flat in that direction.
        let inside_x = x > self.origin[0] && x < self.origin[0] + (nx - 1) as f64 * s;
        let inside_y = y > self.origin[1] && y < self.origin[1] + (ny - 1) as f64 * s;
        let gx = if inside_x { ((z10 - z00) * (1.0 - ty) + (z11 - z01) * ty) / s } else { 0.0 };
        let gy = if inside_y { ((z01 - z00) * (1.0 - tx) + (z11 - z10) * tx) / s } else { 0.0 };
        (z, gx, gy)
    }
}
