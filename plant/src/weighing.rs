//! Payload weighing: a linear calibration from sensed boom force to payload mass,
//! found on the real machine by weighing known masses in the weighing pose.

use serde::{Deserialize, Serialize};

use crate::check;
use crate::error::ParamError;

/// `payload = (sensed boom force - offset) / slope`, valid in the weighing pose at rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeighingParams {
    /// Sensed boom force with an empty bucket [sensed-force units].
    pub offset: f64,
    /// Sensed boom force per kilogram of payload [sensed-force units per kg].
    pub slope_per_kg: f64,
    /// Boom extension of the weighing pose the calibration holds at [m].
    pub boom_extension_m: f64,
    /// Bucket extension of the weighing pose [m].
    pub bucket_extension_m: f64,
}

impl WeighingParams {
    /// Payload estimate from a sensed boom force [kg].
    #[inline]
    pub fn payload(&self, sensed_boom_force: f64) -> f64 {
        (sensed_boom_force - self.offset) / self.slope_per_kg
    }

    /// Checks ranges.
    pub fn validate(&self, prefix: &str, boom_stroke: f64, bucket_stroke: f64) -> Result<(), ParamError> {
        check::range(&check::path(prefix, "offset"), self.offset, -1e9, 1e9)?;
        check::positive(&check::path(prefix, "slope_per_kg"), self.slope_per_kg, 1e6)?;
        check::range(&check::path(prefix, "boom_extension_m"), self.boom_extension_m, 0.0, boom_stroke)?;
        check::range(&check::path(prefix, "bucket_extension_m"), self.bucket_extension_m, 0.0, bucket_stroke)
    }
}
