//! Planar boom/bucket linkage: cylinder extensions <-> joint angles <-> bucket pose,
//! and the moment arms (the Jacobian) that map a wrench on the bucket to cylinder forces.
//!
//! Frame: the machine frame, origin on the ground under the front axle, x forward,
//! z up, angles counter-clockwise positive (a positive boom angle raises the boom, a
//! positive curl angle curls the bucket back). Each cylinder acts across a triangle
//! whose apex is the joint it turns: anchors at distances `a` and `b` from the joint,
//! the included angle `gamma = joint angle + gamma_offset`, so the cylinder length is
//! `l^2 = a^2 + b^2 - 2ab cos(gamma)` and its moment arm is `dl/dq = ab sin(gamma) / l`.
//! A real loader's bucket has a Z-bar or parallel linkage; here the bucket cylinder is
//! its equivalent single triangle, which keeps the moment arm's order of magnitude and
//! sign but not its exact variation over the stroke (documented simplification).

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::check;
use crate::error::ParamError;
use crate::math;

/// A cylinder acting across a joint through a triangle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TriangleParams {
    /// Distance from the joint to the cylinder's base anchor [m].
    pub a_m: f64,
    /// Distance from the joint to the cylinder's rod anchor [m].
    pub b_m: f64,
    /// Included angle at the joint minus the joint angle [rad].
    pub gamma_offset_rad: f64,
    /// Joint angle when the cylinder is fully retracted (extension 0) [rad].
    pub angle_at_retracted_rad: f64,
}

impl TriangleParams {
    fn length(&self, angle: f64) -> f64 {
        let g = angle + self.gamma_offset_rad;
        (self.a_m * self.a_m + self.b_m * self.b_m - 2.0 * self.a_m * self.b_m * math::cos(g)).sqrt()
    }

    /// Cylinder length when retracted [m].
    pub fn retracted_length(&self) -> f64 {
        self.length(self.angle_at_retracted_rad)
    }

    /// Joint angle for a cylinder extension [rad].
    pub fn angle(&self, extension: f64) -> f64 {
        let l = self.retracted_length() + extension;
        let c = (self.a_m * self.a_m + self.b_m * self.b_m - l * l) / (2.0 * self.a_m * self.b_m);
        math::acos(c.clamp(-1.0, 1.0)) - self.gamma_offset_rad
    }

    /// Cylinder extension for a joint angle [m].
    pub fn extension(&self, angle: f64) -> f64 {
        self.length(angle) - self.retracted_length()
    }

    /// Joint angle, its (cos, sin), and the moment arm for a cylinder length, with one
    /// inverse cosine and one square root: the included angle's sine follows from the
    /// law of cosines, and the joint angle's direction from rotating it back by the
    /// offset (`offset_dir` = (cos, sin) of the offset).
    #[inline]
    fn solve_length(&self, length: f64, offset_dir: Vector2<f64>) -> (f64, Vector2<f64>, f64) {
        let c = ((self.a_m * self.a_m + self.b_m * self.b_m - length * length) / (2.0 * self.a_m * self.b_m)).clamp(-1.0, 1.0);
        let s = (1.0 - c * c).sqrt();
        let dir = Vector2::new(c * offset_dir.x + s * offset_dir.y, s * offset_dir.x - c * offset_dir.y);
        (math::acos(c) - self.gamma_offset_rad, dir, self.a_m * self.b_m * s / length)
    }

    /// Moment arm dl/dq at a joint angle [m/rad]: joint torque = cylinder force * arm.
    pub fn arm(&self, angle: f64) -> f64 {
        let g = angle + self.gamma_offset_rad;
        self.a_m * self.b_m * math::sin(g) / self.length(angle)
    }

    fn validate(&self, prefix: &str, stroke: f64) -> Result<(), ParamError> {
        check::positive(&check::path(prefix, "a_m"), self.a_m, 10.0)?;
        check::positive(&check::path(prefix, "b_m"), self.b_m, 10.0)?;
        check::range(&check::path(prefix, "gamma_offset_rad"), self.gamma_offset_rad, -6.3, 6.3)?;
        check::range(&check::path(prefix, "angle_at_retracted_rad"), self.angle_at_retracted_rad, -3.2, 3.2)?;
        // The triangle must not pass through a straight line over the stroke, or
        // the moment arm changes sign and the cylinder no longer drives the joint.
        let g0 = self.angle_at_retracted_rad + self.gamma_offset_rad;
        let g1 = self.angle(stroke) + self.gamma_offset_rad;
        let lmax = self.a_m + self.b_m;
        if !(0.05..=3.09).contains(&g0) || !(0.05..=3.09).contains(&g1) || self.retracted_length() + stroke >= lmax {
            return Err(ParamError {
                field: check::path(prefix, "gamma_offset_rad"),
                value: format!("{}", self.gamma_offset_rad),
                allowed: "a value keeping the included angle in (0.05, 3.09) rad over the whole stroke".into(),
            });
        }
        Ok(())
    }
}

/// Geometry and mass distribution of the boom and bucket.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkageParams {
    /// Boom pivot on the front frame, machine frame [m] (x, z).
    pub boom_pivot_m: [f64; 2],
    /// Boom pivot to bucket pivot [m].
    pub boom_length_m: f64,
    /// Boom cylinder triangle about the boom pivot; its joint angle is the boom angle.
    pub boom_triangle: TriangleParams,
    /// Bucket cylinder triangle about the bucket pivot; its joint angle is the curl angle.
    pub bucket_triangle: TriangleParams,
    /// Bucket pitch = boom angle + curl angle + this offset [rad]; pitch 0 is a level floor.
    pub bucket_pitch_offset_rad: f64,
    /// Cutting lip relative to the bucket pivot, bucket frame at pitch 0 [m].
    pub lip_m: [f64; 2],
    /// Heel (rear bottom of the bucket floor) relative to the bucket pivot [m].
    pub heel_m: [f64; 2],
    /// Empty bucket's centre of mass relative to the bucket pivot [m].
    pub bucket_cg_m: [f64; 2],
    /// Payload's centre of mass relative to the bucket pivot [m].
    pub load_cg_m: [f64; 2],
    /// Boom's centre of mass as a fraction of the boom length from its pivot [-].
    pub boom_cg_fraction: f64,
}

/// Where everything is for one pair of cylinder extensions (machine frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Boom angle from horizontal [rad].
    pub boom_angle: f64,
    /// Curl angle of the bucket relative to the boom [rad].
    pub curl_angle: f64,
    /// Absolute bucket pitch; 0 is a level bucket floor, positive curled back [rad].
    pub bucket_pitch: f64,
    /// Unit vector along the bucket floor towards the lip: (cos pitch, sin pitch).
    pub floor_dir: Vector2<f64>,
    /// Bucket pivot [m].
    pub bucket_pivot: Vector2<f64>,
    /// Cutting lip [m].
    pub lip: Vector2<f64>,
    /// Heel [m].
    pub heel: Vector2<f64>,
    /// Empty bucket's centre of mass [m].
    pub bucket_cg: Vector2<f64>,
    /// Payload's centre of mass [m].
    pub load_cg: Vector2<f64>,
    /// Boom's centre of mass [m].
    pub boom_cg: Vector2<f64>,
    /// Boom cylinder moment arm about the boom pivot [m].
    pub boom_arm: f64,
    /// Bucket cylinder moment arm about the bucket pivot [m].
    pub bucket_arm: f64,
}

/// Constants of a linkage for the stepping hot path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkageCache {
    /// Boom and bucket cylinder lengths when retracted [m].
    pub retracted: [f64; 2],
    boom_offset: Vector2<f64>,
    bucket_offset: Vector2<f64>,
    pitch_offset: Vector2<f64>,
}

/// Product of two unit vectors read as complex numbers: adds their angles.
#[inline]
fn complex_mul(a: Vector2<f64>, b: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x)
}

#[inline]
fn rotate(v: [f64; 2], dir: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(v[0] * dir.x - v[1] * dir.y, v[0] * dir.y + v[1] * dir.x)
}

/// z-component of the planar cross product: the torque of `force` applied at `r`.
#[inline]
pub fn torque(r: Vector2<f64>, force: Vector2<f64>) -> f64 {
    r.x * force.y - r.y * force.x
}

impl LinkageParams {
    /// Boom pivot as a vector [m].
    #[inline]
    pub fn boom_pivot(&self) -> Vector2<f64> {
        Vector2::new(self.boom_pivot_m[0], self.boom_pivot_m[1])
    }

    /// The pose at the given boom and bucket cylinder extensions [m].
    pub fn pose(&self, boom_extension: f64, bucket_extension: f64) -> Pose {
        self.pose_with(&self.cache(), boom_extension, bucket_extension)
    }

    /// Constants for `pose_with`, computed once.
    pub fn cache(&self) -> LinkageCache {
        let dir = |a: f64| Vector2::new(math::cos(a), math::sin(a));
        LinkageCache {
            retracted: [self.boom_triangle.retracted_length(), self.bucket_triangle.retracted_length()],
            boom_offset: dir(self.boom_triangle.gamma_offset_rad),
            bucket_offset: dir(self.bucket_triangle.gamma_offset_rad),
            pitch_offset: dir(self.bucket_pitch_offset_rad),
        }
    }

    /// `pose` with constants from `cache` (the stepping hot path: two inverse cosines,
    /// no other trigonometry).
    #[inline]
    pub fn pose_with(&self, cache: &LinkageCache, boom_extension: f64, bucket_extension: f64) -> Pose {
        let (boom_angle, boom_dir, boom_arm) = self.boom_triangle.solve_length(cache.retracted[0] + boom_extension, cache.boom_offset);
        let (curl_angle, curl_dir, bucket_arm) =
            self.bucket_triangle.solve_length(cache.retracted[1] + bucket_extension, cache.bucket_offset);
        let floor_dir = complex_mul(complex_mul(boom_dir, curl_dir), cache.pitch_offset);
        self.pose_from_dirs([boom_angle, curl_angle], boom_dir, floor_dir, [boom_arm, bucket_arm])
    }

    /// The pose at the given joint angles [rad].
    pub fn pose_from_angles(&self, boom_angle: f64, curl_angle: f64) -> Pose {
        let dir = |a: f64| Vector2::new(math::cos(a), math::sin(a));
        let pitch = boom_angle + curl_angle + self.bucket_pitch_offset_rad;
        let arms = [self.boom_triangle.arm(boom_angle), self.bucket_triangle.arm(curl_angle)];
        self.pose_from_dirs([boom_angle, curl_angle], dir(boom_angle), dir(pitch), arms)
    }

    /// The pose from the joint angles [rad], the boom's and the bucket floor's
    /// directions (cos, sin), and the cylinders' moment arms [m/rad].
    #[inline]
    fn pose_from_dirs(&self, [boom_angle, curl_angle]: [f64; 2], dir: Vector2<f64>, floor_dir: Vector2<f64>, arms: [f64; 2]) -> Pose {
        let pivot = self.boom_pivot();
        let bucket_pivot = pivot + dir * self.boom_length_m;
        let bucket_pitch = boom_angle + curl_angle + self.bucket_pitch_offset_rad;
        Pose {
            boom_angle,
            curl_angle,
            bucket_pitch,
            floor_dir,
            bucket_pivot,
            lip: bucket_pivot + rotate(self.lip_m, floor_dir),
            heel: bucket_pivot + rotate(self.heel_m, floor_dir),
            bucket_cg: bucket_pivot + rotate(self.bucket_cg_m, floor_dir),
            load_cg: bucket_pivot + rotate(self.load_cg_m, floor_dir),
            boom_cg: pivot + dir * (self.boom_length_m * self.boom_cg_fraction),
            boom_arm: arms[0],
            bucket_arm: arms[1],
        }
    }

    /// Boom and bucket cylinder extensions [m] that hold the bucket level with its lip
    /// `lip_height_m` above the floor (the entry pose a technician teaches), found by
    /// bisection on the boom angle; not clamped to the strokes.
    pub fn level_bucket_extensions(&self, lip_height_m: f64) -> (f64, f64) {
        let lip_z = |boom: f64| self.pose_from_angles(boom, -boom - self.bucket_pitch_offset_rad).lip.y;
        let (mut lo, mut hi) = (-1.5, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if lip_z(mid) > lip_height_m {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        (self.boom_triangle.extension(lo), self.bucket_triangle.extension(-lo - self.bucket_pitch_offset_rad))
    }

    /// Distance from the bucket pivot to the lip [m].
    pub fn lip_radius(&self) -> f64 {
        math::hypot(self.lip_m[0], self.lip_m[1])
    }

    /// Checks the geometry against the cylinders' strokes.
    pub fn validate(&self, prefix: &str, boom_stroke: f64, bucket_stroke: f64) -> Result<(), ParamError> {
        check::range(&check::path(prefix, "boom_pivot_m[0]"), self.boom_pivot_m[0], -10.0, 10.0)?;
        check::range(&check::path(prefix, "boom_pivot_m[1]"), self.boom_pivot_m[1], 0.1, 10.0)?;
        check::positive(&check::path(prefix, "boom_length_m"), self.boom_length_m, 20.0)?;
        self.boom_triangle.validate(&check::path(prefix, "boom_triangle"), boom_stroke)?;
        self.bucket_triangle.validate(&check::path(prefix, "bucket_triangle"), bucket_stroke)?;
        check::range(&check::path(prefix, "bucket_pitch_offset_rad"), self.bucket_pitch_offset_rad, -6.3, 6.3)?;
        for (name, v) in [("lip_m", self.lip_m), ("heel_m", self.heel_m), ("bucket_cg_m", self.bucket_cg_m), ("load_cg_m", self.load_cg_m)]
        {
            check::range(&check::path(prefix, &format!("{name}[0]")), v[0], -5.0, 5.0)?;
            check::range(&check::path(prefix, &format!("{name}[1]")), v[1], -5.0, 5.0)?;
        }
        check::range(&check::path(prefix, "boom_cg_fraction"), self.boom_cg_fraction, 0.0, 1.0)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle() -> TriangleParams {
        TriangleParams { a_m: 1.0, b_m: 0.5, gamma_offset_rad: 1.2, angle_at_retracted_rad: -0.6 }
    }

    #[test]
    fn extension_and_angle_are_inverse() {
        let t = triangle();
        for e in [0.0, 0.1, 0.25, 0.4] {
            let q = t.angle(e);
            assert!((t.extension(q) - e).abs() < 1e-12, "e {e}");
        }
        assert!(t.extension(t.angle_at_retracted_rad).abs() < 1e-12);
    }

    #[test]
    fn fast_pose_matches_the_angle_form() {
        let l = crate::machine_presets::st14().linkage;
        for (b, k) in [(0.1, 0.1), (0.5, 0.3), (0.8, 0.5)] {
            let fast = l.pose(b, k);
            let slow = l.pose_from_angles(l.boom_triangle.angle(b), l.bucket_triangle.angle(k));
            assert!((fast.lip - slow.lip).norm() < 1e-12);
            assert!((fast.floor_dir - slow.floor_dir).norm() < 1e-12);
            assert!((fast.boom_arm - slow.boom_arm).abs() < 1e-12 && (fast.bucket_arm - slow.bucket_arm).abs() < 1e-12);
        }
    }

    #[test]
    fn arm_is_the_derivative_of_length() {
        let t = triangle();
        for q in [-0.5, 0.0, 0.4] {
            let h = 1e-6;
            let numeric = (t.extension(q + h) - t.extension(q - h)) / (2.0 * h);
            assert!((numeric - t.arm(q)).abs() < 1e-8, "q {q}: {numeric} vs {}", t.arm(q));
        }
    }
}
