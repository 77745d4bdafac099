//! The ALC's parameters: the dig law, poses, thresholds, time limits and stuck
//! handling, checked by `validate` (dotted path and allowed range, the plant's
//! `ParamError`), and settable field by field by name (`params::set_by_name`).

use loader_gym_plant::check;
use loader_gym_plant::{MachineParams, ParamError};
use serde::{Deserialize, Serialize};

use crate::dig_law::DigLaw;
use crate::pose_control::PoseControl;

/// A boom/bucket pose by cylinder extensions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// Boom cylinder extension [m].
    pub boom_extension_m: f64,
    /// Bucket cylinder extension [m].
    pub bucket_extension_m: f64,
}

/// Stuck handling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StuckParams {
    /// Bucket extension rate below which the bucket counts as stuck [m/s].
    pub rate_tolerance_mps: f64,
    /// Window over which the rate is measured [s].
    pub window_s: f64,
    /// Time in neutral per loop [s].
    pub neutral_wait_s: f64,
    /// Loops before digging on regardless (paper: more than 5) [-].
    pub max_loops: u32,
    /// With loops exhausted, no bucket progress (1 cm) for this long is a stall [s].
    pub stall_time_s: f64,
    /// Brake while waiting in neutral [-]. Estimate: 0, released: the machine springs
    /// back off the pile's elastic reaction, so that forward gear drives it in again.
    #[serde(default)]
    pub neutral_brake: f64,
}

/// Everything fixed about an ALC (or a baseline run through the ALC's phases).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlcParams {
    /// The dig law.
    pub law: DigLaw,
    /// Control period [s] (paper, R520S: 0.099 s).
    pub control_period_s: f64,
    /// Entry pose.
    pub entry_pose: Pose,
    /// Weighing pose.
    pub weigh_pose: Pose,
    /// Pose controller.
    pub pose_control: PoseControl,
    /// Time allowed to reach a pose [s].
    pub pose_timeout_s: f64,
    /// Sensed boom force that marks entry into the pile [sensed-force units].
    pub entry_force: f64,
    /// Time allowed from the start of the approach to entry [s].
    pub approach_timeout_s: f64,
    /// Throttle during approach and dig [-].
    pub throttle: f64,
    /// Brake during approach and dig [-] (paper, R520S: about 0.5).
    pub brake: f64,
    /// Forward gear during approach and dig.
    pub gear: u8,
    /// Bucket extension that marks breakout [m] (paper, ST14: 0.500 m, later 0.520 m).
    pub breakout_extension_m: f64,
    /// Time allowed from entry to breakout [s].
    pub dig_timeout_s: f64,
    /// Stuck handling.
    pub stuck: StuckParams,
    /// Time in the weighing pose before weighing [s].
    pub settle_s: f64,
    /// Time the payload estimate is averaged over [s].
    pub weigh_s: f64,
}

impl Pose {
    /// Checks both extensions against the strokes; `prefix` is the dotted path.
    pub fn validate(&self, prefix: &str, boom_stroke_m: f64, bucket_stroke_m: f64) -> Result<(), ParamError> {
        check::range(&check::path(prefix, "boom_extension_m"), self.boom_extension_m, 0.0, boom_stroke_m)?;
        check::range(&check::path(prefix, "bucket_extension_m"), self.bucket_extension_m, 0.0, bucket_stroke_m)
    }
}

impl StuckParams {
    /// Checks ranges; `prefix` is the dotted path.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        check::range(&p("rate_tolerance_mps"), self.rate_tolerance_mps, 0.0, 1.0)?;
        check::positive(&p("window_s"), self.window_s, 60.0)?;
        check::range(&p("neutral_wait_s"), self.neutral_wait_s, 0.0, 60.0)?;
        check::range(&p("max_loops"), self.max_loops as f64, 0.0, 1000.0)?;
        check::positive(&p("stall_time_s"), self.stall_time_s, 3600.0)?;
        check::range(&p("neutral_brake"), self.neutral_brake, 0.0, 1.0)
    }
}

/// Longest pose, approach or dig time limit accepted [s].
const MAX_TIME_LIMIT_S: f64 = 3600.0;
/// Largest extension accepted for a pose or the breakout when the machine is not
/// known (machines' strokes are under 2 m) [m].
const MAX_EXTENSION_M: f64 = 10.0;

impl AlcParams {
    /// Checks every field that does not depend on the machine; `prefix` is the dotted
    /// path (`""` for none, `"policy"` in a config).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        self.validate_within(prefix, MAX_EXTENSION_M, MAX_EXTENSION_M, u8::MAX as usize)
    }

    /// Checks every field, poses and breakout within the machine's strokes and the
    /// gear among its forward gears.
    pub fn validate_for(&self, prefix: &str, machine: &MachineParams) -> Result<(), ParamError> {
        self.validate_within(
            prefix,
            machine.boom_cylinder.stroke_m,
            machine.bucket_cylinder.stroke_m,
            machine.drivetrain.forward_gears.len(),
        )?;
        if let DigLaw::Admittance { law, valve } = &self.law {
            // The boom's cap side at the higher of its port relief and the supply's.
            let boom = &machine.boom_cylinder;
            let pressure = boom.port_relief_pa.max(machine.supply.max_pressure());
            let largest = boom.cap_area() * pressure * machine.sensors.force_scale;
            law.validate_for(&check::path(&check::path(prefix, "law"), "law"), largest, valve.full_scale_velocity_mps)?;
        }
        Ok(())
    }

    fn validate_within(&self, prefix: &str, boom_stroke: f64, bucket_stroke: f64, gears: usize) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        self.law.validate(&p("law"))?;
        check::positive(&p("control_period_s"), self.control_period_s, 1.0)?;
        self.entry_pose.validate(&p("entry_pose"), boom_stroke, bucket_stroke)?;
        self.weigh_pose.validate(&p("weigh_pose"), boom_stroke, bucket_stroke)?;
        self.pose_control.validate(&p("pose_control"))?;
        check::positive(&p("pose_timeout_s"), self.pose_timeout_s, MAX_TIME_LIMIT_S)?;
        // Physical signs: the entry force is a push on the pile, and a machine at zero
        // throttle never reaches it.
        check::positive(&p("entry_force"), self.entry_force, 1e12)?;
        check::positive(&p("approach_timeout_s"), self.approach_timeout_s, MAX_TIME_LIMIT_S)?;
        check::positive(&p("throttle"), self.throttle, 1.0)?;
        check::range(&p("brake"), self.brake, 0.0, 1.0)?;
        check::range(&p("gear"), self.gear as f64, 1.0, gears as f64)?;
        check::positive(&p("breakout_extension_m"), self.breakout_extension_m, bucket_stroke)?;
        check::positive(&p("dig_timeout_s"), self.dig_timeout_s, MAX_TIME_LIMIT_S)?;
        self.stuck.validate(&p("stuck"))?;
        check::range(&p("settle_s"), self.settle_s, 0.0, 60.0)?;
        check::positive(&p("weigh_s"), self.weigh_s, 60.0)
    }
}
