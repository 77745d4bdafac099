//! What the simulator knows and a real machine's sensors do not: ground truth for
//! metrics, tests, rewards and plots. Controllers must not read it.

use serde::Serialize;

/// Ground truth after a step. Pile frame: x from the pile's toe into the pile, z up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Truth {
    /// Front axle position along the ground [m].
    pub machine_x_m: f64,
    /// Ground speed [m/s].
    pub machine_speed_mps: f64,
    /// Lip position x [m].
    pub lip_x_m: f64,
    /// Lip height above the floor under it [m].
    pub lip_z_m: f64,
    /// Bucket pitch; 0 level, positive curled back [rad].
    pub bucket_pitch_rad: f64,
    /// Boom angle [rad].
    pub boom_angle_rad: f64,
    /// Boom cylinder extension [m].
    pub boom_extension_m: f64,
    /// Bucket cylinder extension [m].
    pub bucket_extension_m: f64,
    /// Boom rod velocity [m/s].
    pub boom_velocity_mps: f64,
    /// Bucket rod velocity [m/s].
    pub bucket_velocity_mps: f64,
    /// Physical boom cylinder force Pc Ac - Pr Ar [N].
    pub boom_force_n: f64,
    /// Physical bucket cylinder force [N].
    pub bucket_force_n: f64,
    /// Supply pressure [Pa].
    pub supply_pa: f64,
    /// Mass in the bucket [kg].
    pub payload_kg: f64,
    /// Bulk volume in the bucket [m^3].
    pub payload_m3: f64,
    /// Bulk volume the bucket holds at its pitch before material spills [m^3].
    pub capacity_m3: f64,
    /// Pile's horizontal reaction on the bucket (positive pushes back) [N].
    pub pile_force_n: f64,
    /// Pile's resistance to curl at the lip [N].
    pub curl_force_n: f64,
    /// Floor's upward reaction on the bucket, spill included [N].
    pub floor_force_n: f64,
    /// The part of it carried by material spilled in front of the toe [N].
    pub spill_force_n: f64,
    /// Front axle load [N].
    pub front_axle_n: f64,
    /// Rear axle load [N].
    pub rear_axle_n: f64,
    /// True when the front wheels have lifted off.
    pub front_lifted: bool,
    /// Force the tyres transmit to the ground [N].
    pub traction_n: f64,
    /// True when the tyres slip.
    pub wheel_slip: bool,
    /// True when a boom port relief is open: the load exceeds what the boom can hold.
    pub boom_relieving: bool,
    /// True when the boom valve is open but the boom cannot move.
    pub boom_stalled: bool,
    /// True when the bucket valve is open but the bucket cannot move.
    pub bucket_stalled: bool,
    /// Material above the lip [m].
    pub depth_m: f64,
    /// Lip's penetration past the face [m].
    pub penetration_m: f64,
    /// True when the lip is inside the pile.
    pub in_pile: bool,
    /// True when the lip presses on an oversize fragment.
    pub oversize_contact: bool,
    /// True when this episode's pile is settled.
    pub settled: bool,
    /// This episode's boom valve deadband [-].
    pub boom_deadband: f64,
    /// This episode's bucket valve deadband [-].
    pub bucket_deadband: f64,
    /// Physical actuator work since reset, the study's Wd integrand on the true
    /// forces and rod velocities at every physics step:
    /// `sum (F_boom |v_boom| + F_bucket |v_bucket|) dt` [J].
    pub actuator_work_j: f64,
}
