//! Proportional pose control of a cylinder with deadband compensation, as the ALC
//! uses to reach its entry and weighing poses.

use loader_gym_plant::{ParamError, check};
use serde::{Deserialize, Serialize};

/// Pose controller gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseControl {
    /// Valve command per metre of extension error, above the deadband compensation [1/m].
    pub gain_per_m: f64,
    /// Command at which flow is expected to begin [-].
    pub deadband_compensation: f64,
    /// Extension error accepted as "at the pose" [m].
    pub tolerance_m: f64,
}

impl PoseControl {
    /// Valve command moving `now` towards `target` [m]; zero inside the tolerance.
    pub fn command(&self, target: f64, now: f64) -> f64 {
        let e = target - now;
        if e.abs() <= self.tolerance_m { 0.0 } else { e.signum() * (self.deadband_compensation + self.gain_per_m * e.abs()).min(1.0) }
    }

    /// Checks ranges; `prefix` is the dotted path.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        check::range(&check::path(prefix, "gain_per_m"), self.gain_per_m, 0.0, 1e4)?;
        check::range(&check::path(prefix, "deadband_compensation"), self.deadband_compensation, 0.0, 0.99)?;
        check::positive(&check::path(prefix, "tolerance_m"), self.tolerance_m, 1.0)
    }

    /// True when `now` is within tolerance of `target`.
    pub fn at(&self, target: f64, now: f64) -> bool {
        (target - now).abs() <= self.tolerance_m
    }
}
