//! The weighing calibration procedure: the physical boom force that holds a payload
//! at rest in the weighing pose, and the linear calibration a technician finds by
//! weighing an empty bucket and a known mass.

use nalgebra::Vector2;

use crate::linkage::torque;
use crate::machine::MachineParams;

const G: f64 = 9.81;

/// Physical boom cylinder force holding `payload_kg` at rest in free space at the
/// given extensions [N]: what the weighing calibration relates to payload.
pub fn static_boom_force(m: &MachineParams, boom_extension: f64, bucket_extension: f64, payload_kg: f64) -> f64 {
    let pose = m.linkage.pose(boom_extension, bucket_extension);
    let bp = m.linkage.boom_pivot();
    let tau = torque(pose.boom_cg - bp, Vector2::new(0.0, -m.body.boom_mass_kg * G))
        + torque(pose.bucket_cg - bp, Vector2::new(0.0, -m.body.bucket_mass_kg * G))
        + torque(pose.load_cg - bp, Vector2::new(0.0, -payload_kg * G));
    -tau / pose.boom_arm
}

/// The weighing calibration a technician would find by weighing an empty bucket and
/// `reference_kg` at the machine's weighing pose, in sensed-force units.
pub fn calibrate_weighing(m: &MachineParams, reference_kg: f64) -> (f64, f64) {
    let w = &m.weighing;
    let f0 = m.sensors.force_scale * static_boom_force(m, w.boom_extension_m, w.bucket_extension_m, 0.0);
    let f1 = m.sensors.force_scale * static_boom_force(m, w.boom_extension_m, w.bucket_extension_m, reference_kg);
    (f0, (f1 - f0) / reference_kg)
}
