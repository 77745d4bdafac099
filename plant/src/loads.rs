//! Statics of one pose: the loads on the boom and bucket cylinders from the weights,
//! the pile and the floor, and the axle loads that limit traction and tell when the
//! front wheels lift.
//!
//! Moments are taken about the boom pivot (boom cylinder), the bucket pivot (bucket
//! cylinder) and the rear tyre contact (axle loads), machine frame (x forward, z up).

use nalgebra::Vector2;

use crate::coupling::PileCoupling;
use crate::hydraulic_cylinder::Load;
use crate::linkage::{Pose, torque};
use crate::machine::MachineParams;
use crate::pile::{Engagement, FloorParams};

const G: f64 = 9.81;

/// What of the evolving state the statics need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LoadState {
    /// The pile's reaction to penetration by the laws, last step [N].
    pub pile_force: f64,
    /// Ground speed [m/s].
    pub speed: f64,
    /// Most the floor can push up before the front wheels lift, last step [N].
    pub floor_limit: f64,
    /// Mobilised curl resistance at the lip [N].
    pub curl_mobilised: f64,
    /// The pile's curl reaction at the lip by the laws, last step [N].
    pub curl_force: Vector2<f64>,
}

/// The floor under the bucket: its height under the lip and the heel measured from
/// the line the wheels stand on, the spill lying on it, its stiffness, and what the
/// spill can carry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FloorContact {
    /// Floor height under the lip, from the wheels' line [m].
    pub lip_floor_m: f64,
    /// Floor height under the heel [m].
    pub heel_floor_m: f64,
    /// Spill thickness under the lip [m].
    pub lip_spill_m: f64,
    /// Spill thickness under the heel [m].
    pub heel_spill_m: f64,
    /// The floor's stiffness (tyres included) [N/m].
    pub stiffness_n_per_m: f64,
    /// Most the spill carries before it is pushed aside [N].
    pub spill_capacity_n: f64,
}

/// Loads on both cylinders and on the axles for the current pose.
pub(crate) struct Loads {
    pub boom: Load,
    pub bucket: Load,
    /// The bucket cylinder's load without the pile's curl resistance [N].
    pub bucket_without_pile: f64,
    /// Lip radius over bucket arm: lip force -> bucket cylinder force [-].
    pub lip_lever: f64,
    /// Unit direction the lip moves when the bucket curls back.
    pub curl_tangent: Vector2<f64>,
    pub floor_force: f64,
    /// The spill's part of `floor_force` [N].
    pub spill_force: f64,
    pub floor_limit: f64,
    pub front_axle: f64,
    pub rear_axle: f64,
    pub front_lifted: bool,
}

/// `carried_kg` is the payload whose weight the plant adds (zero when the pile
/// simulates the bucket's contents: their weight is in the measured reaction).
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn cylinder_loads(
    m: &MachineParams,
    pose: &Pose,
    s: &LoadState,
    carried_kg: f64,
    eng: &Engagement,
    coupling: &PileCoupling,
    floor: &FloorParams,
    ground: &FloorContact,
    lip_radius: f64,
) -> Loads {
    let w_boom = Vector2::new(0.0, -m.body.boom_mass_kg * G);
    let w_bucket = Vector2::new(0.0, -m.body.bucket_mass_kg * G);
    let w_load = Vector2::new(0.0, -carried_kg * G);

    // Pile reaction to penetration: back, and down by rock-on-steel friction, acting
    // at the centre of pressure on the floor, a third of the engaged height up. A
    // measured reaction replaces it (force at the lip plus a moment).
    let measured = coupling.measured;
    let f_pen = if coupling.laws { Vector2::new(-s.pile_force, -eng.tool_friction * s.pile_force) } else { Vector2::zeros() };
    let up = Vector2::new(-pose.floor_dir.y, pose.floor_dir.x);
    let engaged = eng.depth_m.clamp(0.0, m.bucket.opening_height_m);
    let p_pen = pose.lip + (pose.heel - pose.lip) * m.bucket.pressure_centre_fraction + up * (engaged / 3.0);
    // Floor: the lower of lip and heel above the floor under it presses into it, and
    // into the spill lying on it (up to what the spill bears), up to what lifts the
    // front axle.
    let lip_h = pose.lip.y - ground.lip_floor_m;
    let heel_h = pose.heel.y - ground.heel_floor_m;
    let (contact, h, spill) =
        if lip_h <= heel_h { (pose.lip, lip_h, ground.lip_spill_m) } else { (pose.heel, heel_h, ground.heel_spill_m) };
    let k = ground.stiffness_n_per_m;
    let spill_force = ((spill - h.max(0.0)).clamp(0.0, spill) * k).min(ground.spill_capacity_n);
    let floor_force = ((-h * k).max(0.0) + spill_force).clamp(0.0, s.floor_limit);
    // Friction opposes sliding along the floor; none at rest (f64::signum(0) is 1).
    let sliding = if s.speed > 0.0 {
        1.0
    } else if s.speed < 0.0 {
        -1.0
    } else {
        0.0
    };
    let f_floor = Vector2::new(-floor.steel_friction * floor_force * sliding, floor_force);

    let r_lip = pose.lip - pose.bucket_pivot;
    let curl_tangent = Vector2::new(-r_lip.y, r_lip.x) / lip_radius;

    // Bucket: torques about the bucket pivot; the cylinder must supply the opposite.
    let kp = pose.bucket_pivot;
    let tau_bucket = torque(pose.bucket_cg - kp, w_bucket)
        + torque(pose.load_cg - kp, w_load)
        + torque(p_pen - kp, f_pen)
        + torque(contact - kp, f_floor);
    let lip_lever = lip_radius / pose.bucket_arm;
    let bucket_without_pile = -tau_bucket / pose.bucket_arm;
    // The pile's resistance to curl: mobilised (laws) or measured, as a cylinder force.
    let curl_load = s.curl_mobilised * lip_lever - (measured.moment_at_lip + torque(pose.lip - kp, measured.force)) / pose.bucket_arm;
    let bucket = Load { force: bucket_without_pile + curl_load, resistance: 0.0, damping: coupling.curl_damping * lip_lever * lip_lever };

    // Boom: torques about the boom pivot of everything the boom carries; the pile's
    // curl reaction is last step's (it depends on the bucket's solution).
    let bp = m.linkage.boom_pivot();
    let tau_boom = torque(pose.boom_cg - bp, w_boom)
        + torque(pose.bucket_cg - bp, w_bucket)
        + torque(pose.load_cg - bp, w_load)
        + torque(p_pen - bp, f_pen)
        + torque(pose.lip - bp, s.curl_force)
        + torque(contact - bp, f_floor)
        + measured.moment_at_lip
        + torque(pose.lip - bp, measured.force);
    let boom = Load { force: -tau_boom / pose.boom_arm, resistance: 0.0, damping: 0.0 };

    // Axle loads: moments about the rear tyre contact.
    let xr = -m.body.wheelbase_m;
    let wb = m.body.wheelbase_m;
    let weights = m.body.mass_kg * G * (m.body.cg_x_m - xr)
        + m.body.boom_mass_kg * G * (pose.boom_cg.x - xr)
        + m.body.bucket_mass_kg * G * (pose.bucket_cg.x - xr)
        + carried_kg * G * (pose.load_cg.x - xr);
    let total_weight = (m.total_mass() + carried_kg) * G - measured.force.y;
    let f_lip = s.curl_force;
    let rear = Vector2::new(xr, 0.0);
    let front_without_floor = (weights - (pose.lip.x - xr) * f_lip.y + pose.lip.y * f_lip.x - (p_pen.x - xr) * f_pen.y
        + p_pen.y * f_pen.x
        + measured.moment_at_lip
        + torque(pose.lip - rear, measured.force))
        / wb;
    // The floor can push up only until the front wheels leave the ground.
    let floor_limit = (front_without_floor * wb / (contact.x - xr)).max(0.0);
    let front_raw = front_without_floor - (contact.x - xr) * f_floor.y / wb + contact.y * f_floor.x / wb;
    let total = total_weight - f_lip.y - f_pen.y - f_floor.y;
    let front_axle = front_raw.max(0.0);
    Loads {
        boom,
        bucket,
        bucket_without_pile,
        lip_lever,
        curl_tangent,
        floor_force,
        spill_force: spill_force.min(floor_force),
        floor_limit,
        front_axle,
        rear_axle: (total - front_axle).max(0.0),
        front_lifted: front_raw <= 1.0,
    }
}
