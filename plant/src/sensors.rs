//! Sensors at their real rates: sample-and-hold with Gaussian noise drawn from the
//! episode's seed, and the machine's sensed-force scale.
//!
//! Between samples a reading holds its last value, as a real machine's bus does; each
//! group carries the time it was sampled so a controller can tell new data from old.
//! The ST14 reports boom force as a vehicle signal on a scale several times the
//! physical cylinder force (see the domain brief's force-unit caution); the plant keeps
//! physical forces inside and multiplies only the sensed force by `force_scale`.

use serde::{Deserialize, Serialize};

use crate::check;
use crate::command::Gear;
use crate::error::ParamError;
use crate::hydraulic_cylinder::{CylinderParams, Solution};
use crate::rng::Rng;
use crate::weighing::WeighingParams;

/// Sensor rates, noise and scale.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorParams {
    /// Sample rate of the cylinder extension (and boom angle) sensors [Hz].
    pub extension_rate_hz: f64,
    /// Sample rate of the pressure transducers [Hz].
    pub pressure_rate_hz: f64,
    /// Sample rate of wheel and engine speed [Hz].
    pub speed_rate_hz: f64,
    /// Standard deviation of extension noise [m].
    pub extension_noise_m: f64,
    /// Standard deviation of boom angle noise [rad].
    pub angle_noise_rad: f64,
    /// Standard deviation of pressure noise [Pa].
    pub pressure_noise_pa: f64,
    /// Standard deviation of wheel speed noise [m/s].
    pub speed_noise_mps: f64,
    /// Sensed-force units per newton of physical cylinder force [-].
    pub force_scale: f64,
    /// Standard deviation of each extension sensor's zero offset between episodes
    /// (calibration drift of the string potentiometers) [m].
    #[serde(default)]
    pub extension_bias_sd_m: f64,
    /// A pressure sampling rate the logger sometimes runs at instead [Hz] (0: none).
    #[serde(default)]
    pub pressure_rate_alt_hz: f64,
    /// Probability that an episode samples pressures at `pressure_rate_alt_hz` [-].
    #[serde(default)]
    pub pressure_rate_alt_probability: f64,
}

impl SensorParams {
    /// Checks ranges.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        check::range(&check::path(prefix, "extension_rate_hz"), self.extension_rate_hz, 1.0, 1000.0)?;
        check::range(&check::path(prefix, "pressure_rate_hz"), self.pressure_rate_hz, 1.0, 1000.0)?;
        check::range(&check::path(prefix, "speed_rate_hz"), self.speed_rate_hz, 1.0, 1000.0)?;
        check::range(&check::path(prefix, "extension_noise_m"), self.extension_noise_m, 0.0, 0.1)?;
        check::range(&check::path(prefix, "angle_noise_rad"), self.angle_noise_rad, 0.0, 0.1)?;
        check::range(&check::path(prefix, "pressure_noise_pa"), self.pressure_noise_pa, 0.0, 5e6)?;
        check::range(&check::path(prefix, "speed_noise_mps"), self.speed_noise_mps, 0.0, 1.0)?;
        check::positive(&check::path(prefix, "force_scale"), self.force_scale, 1e3)?;
        check::range(&check::path(prefix, "extension_bias_sd_m"), self.extension_bias_sd_m, 0.0, 0.1)?;
        if self.pressure_rate_alt_hz != 0.0 {
            check::range(&check::path(prefix, "pressure_rate_alt_hz"), self.pressure_rate_alt_hz, 1.0, 1000.0)?;
        }
        check::range(&check::path(prefix, "pressure_rate_alt_probability"), self.pressure_rate_alt_probability, 0.0, 1.0)
    }
}

/// What the machine's sensors read: all a controller may see.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Readings {
    /// Simulated time since reset [s].
    pub time_s: f64,
    /// Boom cylinder extension [m].
    pub boom_extension_m: f64,
    /// Bucket cylinder extension [m].
    pub bucket_extension_m: f64,
    /// Boom angle from horizontal [rad].
    pub boom_angle_rad: f64,
    /// Time of the last extension/angle sample [s].
    pub extension_time_s: f64,
    /// Boom cap-side pressure [Pa].
    pub boom_cap_pa: f64,
    /// Boom rod-side pressure [Pa].
    pub boom_rod_pa: f64,
    /// Bucket cap-side pressure [Pa].
    pub bucket_cap_pa: f64,
    /// Bucket rod-side pressure [Pa].
    pub bucket_rod_pa: f64,
    /// Time of the last pressure sample [s].
    pub pressure_time_s: f64,
    /// Sensed boom force `force_scale * (Pc Ac - Pr Ar)` [sensed-force units; N on the R520S].
    pub boom_force: f64,
    /// Sensed bucket force [sensed-force units].
    pub bucket_force: f64,
    /// Wheel speed from the odometer; differs from ground speed when the tyres slip [m/s].
    pub wheel_speed_mps: f64,
    /// Engine speed [rad/s].
    pub engine_speed_rad_s: f64,
    /// Gear engaged.
    pub gear: Gear,
    /// Payload from the weighing calibration applied to the sensed boom force [kg];
    /// meaningful in the weighing pose at rest only.
    pub payload_estimate_kg: f64,
}

/// Next sample times of each sensor group.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SampleClock {
    /// Next extension sample [s].
    pub extension: f64,
    /// Next pressure sample [s].
    pub pressure: f64,
    /// Next speed sample [s].
    pub speed: f64,
}

/// The physical quantities the sensors measure at one instant.
pub(crate) struct Physical<'a> {
    /// Simulated time [s].
    pub time_s: f64,
    /// Boom cylinder extension [m].
    pub boom_extension_m: f64,
    /// Bucket cylinder extension [m].
    pub bucket_extension_m: f64,
    /// Boom angle [rad].
    pub boom_angle_rad: f64,
    /// Boom cylinder pressures.
    pub boom: &'a Solution,
    /// Bucket cylinder pressures.
    pub bucket: &'a Solution,
    /// Wheel speed [m/s].
    pub wheel_speed_mps: f64,
    /// Engine speed [rad/s].
    pub engine_speed_rad_s: f64,
    /// Gear engaged.
    pub gear: Gear,
}

/// What the sensed forces and the payload estimate are computed from.
pub(crate) struct Instruments<'a> {
    /// Rates, noise and scale.
    pub sensors: &'a SensorParams,
    /// The boom cylinder (areas).
    pub boom_cylinder: &'a CylinderParams,
    /// The bucket cylinder (areas).
    pub bucket_cylinder: &'a CylinderParams,
    /// The weighing calibration.
    pub weighing: &'a WeighingParams,
    /// Multiplier of every noise this episode [-].
    pub noise_scale: f64,
    /// Zero offsets of the boom and bucket extension sensors this episode [m].
    pub extension_bias: [f64; 2],
    /// Pressure sampling rate this episode [Hz].
    pub pressure_rate_hz: f64,
}

/// Samples every sensor group whose next sample time has come, adding noise, and
/// computes the sensed forces and the payload estimate from the sampled pressures.
#[inline]
pub(crate) fn sample(m: &Instruments<'_>, x: &Physical<'_>, noise: &mut Rng, clock: &mut SampleClock, r: &mut Readings) {
    let sp = m.sensors;
    let k = m.noise_scale;
    let t = x.time_s;
    r.time_s = t;
    r.gear = x.gear;
    if t + 1e-9 >= clock.extension {
        r.boom_extension_m = x.boom_extension_m + m.extension_bias[0] + k * sp.extension_noise_m * noise.normal();
        r.bucket_extension_m = x.bucket_extension_m + m.extension_bias[1] + k * sp.extension_noise_m * noise.normal();
        r.boom_angle_rad = x.boom_angle_rad + k * sp.angle_noise_rad * noise.normal();
        r.extension_time_s = t;
        clock.extension += 1.0 / sp.extension_rate_hz;
    }
    if t + 1e-9 >= clock.pressure {
        r.boom_cap_pa = x.boom.cap_pa + k * sp.pressure_noise_pa * noise.normal();
        r.boom_rod_pa = x.boom.rod_pa + k * sp.pressure_noise_pa * noise.normal();
        r.bucket_cap_pa = x.bucket.cap_pa + k * sp.pressure_noise_pa * noise.normal();
        r.bucket_rod_pa = x.bucket.rod_pa + k * sp.pressure_noise_pa * noise.normal();
        r.boom_force = sp.force_scale * (r.boom_cap_pa * m.boom_cylinder.cap_area() - r.boom_rod_pa * m.boom_cylinder.rod_area());
        r.bucket_force = sp.force_scale * (r.bucket_cap_pa * m.bucket_cylinder.cap_area() - r.bucket_rod_pa * m.bucket_cylinder.rod_area());
        r.payload_estimate_kg = m.weighing.payload(r.boom_force);
        r.pressure_time_s = t;
        clock.pressure += 1.0 / m.pressure_rate_hz;
    }
    if t + 1e-9 >= clock.speed {
        r.wheel_speed_mps = x.wheel_speed_mps + k * sp.speed_noise_mps * noise.normal();
        r.engine_speed_rad_s = x.engine_speed_rad_s;
        clock.speed += 1.0 / sp.speed_rate_hz;
    }
}
