//! The bucket as a container: width, heaped capacity, and how much it holds at a
//! pitch: by a linear rule capped at `fill_factor_max`, or, with a `profile`, by its
//! geometry and the material's angle of repose (`bucket_heap`).

use serde::{Deserialize, Serialize};

use crate::bucket_heap::BucketProfile;
use crate::check;
use crate::error::ParamError;

/// Bucket dimensions and capacity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BucketParams {
    /// Cutting width [m].
    pub width_m: f64,
    /// Heaped capacity (SAE J742) [m^3].
    pub heaped_volume_m3: f64,
    /// Fraction of the heaped capacity held with a level floor (pitch 0) [-].
    pub level_fraction: f64,
    /// Pitch at and above which the bucket holds its most [rad].
    pub full_pitch_rad: f64,
    /// Most the bucket holds, curled back, as a multiple of the heaped capacity [-]
    /// (well-fragmented rock heaps above the SAE rating).
    pub fill_factor_max: f64,
    /// Height of the opening above the lip: the tallest slice of material the lip can capture [m].
    pub opening_height_m: f64,
    /// Where along the floor, from lip (0) to heel (1), the pile's reaction to
    /// penetration acts; it acts a third of the engaged height above the floor [-].
    pub pressure_centre_fraction: f64,
    /// The cross-section beyond the floor: when set, what the bucket holds at a pitch
    /// is the heap its geometry holds at the pile's angle of repose, and
    /// `level_fraction`, `full_pitch_rad` and `fill_factor_max` are not used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<BucketProfile>,
}

impl BucketParams {
    /// Volume the bucket holds at a pitch before material spills over the lip, by the
    /// linear rule (without a `profile`) [m^3].
    #[inline]
    pub fn linear_capacity(&self, pitch: f64) -> f64 {
        let full = self.fill_factor_max;
        let frac = self.level_fraction + (full - self.level_fraction) * (pitch / self.full_pitch_rad);
        self.heaped_volume_m3 * frac.clamp(0.0, full)
    }

    /// Checks ranges.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        check::positive(&check::path(prefix, "width_m"), self.width_m, 10.0)?;
        check::positive(&check::path(prefix, "heaped_volume_m3"), self.heaped_volume_m3, 50.0)?;
        check::range(&check::path(prefix, "level_fraction"), self.level_fraction, 0.0, 1.0)?;
        check::range(&check::path(prefix, "fill_factor_max"), self.fill_factor_max, self.level_fraction, 2.0)?;
        check::positive(&check::path(prefix, "full_pitch_rad"), self.full_pitch_rad, 1.6)?;
        check::positive(&check::path(prefix, "opening_height_m"), self.opening_height_m, 5.0)?;
        check::range(&check::path(prefix, "pressure_centre_fraction"), self.pressure_centre_fraction, 0.0, 1.0)
    }

    /// Checks the profile against the floor it stands on (the linkage's lip to heel).
    pub fn validate_profile(&self, prefix: &str, floor_length_m: f64) -> Result<(), ParamError> {
        self.profile.map_or(Ok(()), |p| p.validate(&check::path(prefix, "profile"), floor_length_m))
    }
}
