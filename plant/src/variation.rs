//! How much an episode varies, source by source: multipliers on the spreads the
//! machine and pile parameters give (1 = the study's estimate, 0 = off), and two
//! scales on the pile itself. The plant draws each source from its own random
//! stream of the episode seed, so widening one source never shifts another.
//!
//! The sources, each with its magnitude in the parameters it names:
//! - `entry`: the pose the entry controller reaches: extension sensor zero offsets
//!   (`SensorParams::extension_bias_sd_m`), the valve servos' backlash
//!   (`ValveParams::servo_backlash`) and the episode's deadband
//!   (`ValveParams::deadband_sd`);
//! - `floor`: the floor's height along the path and its softness
//!   (`FloorParams::roughness_sd_m`, `roughness_length_m`, `stiffness_log_sd`);
//! - `face`: the pile toe's position and the face's angle (`PileParams::toe_sd_m`,
//!   `face_angle_sd_rad`);
//! - `spillage`: material rolled off the face into the bucket's path before entry
//!   (`PileParams::spill_mean_m`, `spill_length_m`);
//! - `heterogeneity`: the dig-scale pile: moisture and cohesion, packing (settled or
//!   disturbed), fluctuation along the path, hidden oversize fragments, fragment size
//!   and density (`PileParams::cohesion_log_sd`, `settled_probability`,
//!   `fluctuation_log_sd`, `oversize_mean_count`, `rock_density_sd_kg_m3`,
//!   `fragment_size_sd_m`);
//! - `sensors`: sensor noise and the pressure sampling rate
//!   (`SensorParams::*_noise_*`, `pressure_rate_alt_hz`).

/// One episode's variation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variation {
    /// Multiplies every resistance of the pile [-].
    pub resistance_scale: f64,
    /// Multiplies the rock density [-].
    pub density_scale: f64,
    /// Entry pose: sensor offsets, servo backlash, deadband spread [-].
    pub entry: f64,
    /// Floor roughness and softness [-].
    pub floor: f64,
    /// Toe position and face angle [-].
    pub face: f64,
    /// Spillage before entry [-].
    pub spillage: f64,
    /// Dig-scale heterogeneity of the pile [-].
    pub heterogeneity: f64,
    /// Sensor noise and rates [-].
    pub sensors: f64,
}

impl Variation {
    /// Every source at the study's estimate, the pile at its preset.
    pub const STUDY: Variation = Variation {
        resistance_scale: 1.0,
        density_scale: 1.0,
        entry: 1.0,
        floor: 1.0,
        face: 1.0,
        spillage: 1.0,
        heterogeneity: 1.0,
        sensors: 1.0,
    };

    /// Every source off: the nominal machine on the nominal pile, for debugging. Two
    /// seeds then give the same trajectory.
    pub const NOMINAL: Variation = Variation {
        resistance_scale: 1.0,
        density_scale: 1.0,
        entry: 0.0,
        floor: 0.0,
        face: 0.0,
        spillage: 0.0,
        heterogeneity: 0.0,
        sensors: 0.0,
    };

    /// The names of the source multipliers, as configs spell them.
    pub const SOURCES: [&'static str; 6] = ["entry", "floor", "face", "spillage", "heterogeneity", "sensors"];
}

impl Default for Variation {
    fn default() -> Self {
        Variation::STUDY
    }
}
