//! Sensors at their real rates: sample-and-hold with Gaussian noise drawn from the
//! episode's seed, and the machine's sensed-force scale.
//!
//! Between samples a reading holds its last value, as a real machine's bus does; each
//! group carries the time it was sampled so a controller can tell new data from old.
//! The ST14 reports boom force as a vehicle signal on a scale several times the
//! physical cylinder force (see the domain brief's force-unit caution); the plant keeps
//! physical forces inside and multiplies only the sensed force by `force_scale`.
//!
//! A sample draws its noise when it is taken (`sample`), so the stream advances as it
//! always has, but the noise's value (a logarithm and a sine and cosine per pair) is
//! computed only when the readings are brought up to date (`read`, once at the end of
//! each `Plant::step`): a 50 ms control period takes five 100 Hz extension samples and
//! shows only the last. The readings are the same, bit for bit, as reading after
//! every sample (tested).

use serde::{Deserialize, Serialize};

use crate::check;
use crate::command::Gear;
use crate::error::ParamError;
use crate::hydraulic_cylinder::{CylinderParams, Solution};
use crate::rng::{Normal, Rng};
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
    /// Resolution of the extension readings, the logger's least significant bit over
    /// the transducer's span: each reading is rounded to it [m] (0: not rounded).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub extension_resolution_m: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// `x` rounded to a multiple of `step` (unchanged for a step of 0).
#[inline]
fn quantised(x: f64, step: f64) -> f64 {
    if step > 0.0 { (x / step).round() * step } else { x }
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
        check::range(&check::path(prefix, "extension_resolution_m"), self.extension_resolution_m, 0.0, 0.01)?;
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

/// A reading sampled and not yet read: its noiseless value (offset included), the
/// noise's standard deviation, and the noise drawn for it, whose value is computed
/// only when the reading is read.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Noisy {
    base: f64,
    sd: f64,
    noise: Normal,
}

impl Noisy {
    #[inline]
    fn new(base: f64, sd: f64, noise: &mut Rng) -> Self {
        Noisy { base, sd, noise: noise.normal_deferred() }
    }

    #[inline]
    fn value(self) -> f64 {
        self.base + self.sd * self.noise.value()
    }
}

/// Each group's last sample since the readings were last brought up to date
/// (`read`): a control period holds several samples of a fast group (a 50 ms period
/// five of a 100 Hz one), and only the last of them is ever seen.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pending {
    /// Sample time, boom and bucket extensions, boom angle.
    extension: Option<(f64, [Noisy; 3])>,
    /// Sample time; boom cap and rod, bucket cap and rod pressures.
    pressure: Option<(f64, [Noisy; 4])>,
    /// Wheel speed, and the engine's speed (noiseless).
    speed: Option<(Noisy, f64)>,
}

/// Samples every sensor group whose next sample time has come, drawing its noise;
/// `read` computes the readings from the last samples.
#[inline]
pub(crate) fn sample(
    m: &Instruments<'_>,
    x: &Physical<'_>,
    noise: &mut Rng,
    clock: &mut SampleClock,
    r: &mut Readings,
    pending: &mut Pending,
) {
    let sp = m.sensors;
    let k = m.noise_scale;
    let t = x.time_s;
    r.time_s = t;
    r.gear = x.gear;
    if t + 1e-9 >= clock.extension {
        let boom = Noisy::new(x.boom_extension_m + m.extension_bias[0], k * sp.extension_noise_m, noise);
        let bucket = Noisy::new(x.bucket_extension_m + m.extension_bias[1], k * sp.extension_noise_m, noise);
        let angle = Noisy::new(x.boom_angle_rad, k * sp.angle_noise_rad, noise);
        pending.extension = Some((t, [boom, bucket, angle]));
        clock.extension += 1.0 / sp.extension_rate_hz;
    }
    if t + 1e-9 >= clock.pressure {
        let sd = k * sp.pressure_noise_pa;
        let boom_cap = Noisy::new(x.boom.cap_pa, sd, noise);
        let boom_rod = Noisy::new(x.boom.rod_pa, sd, noise);
        let bucket_cap = Noisy::new(x.bucket.cap_pa, sd, noise);
        let bucket_rod = Noisy::new(x.bucket.rod_pa, sd, noise);
        pending.pressure = Some((t, [boom_cap, boom_rod, bucket_cap, bucket_rod]));
        clock.pressure += 1.0 / m.pressure_rate_hz;
    }
    if t + 1e-9 >= clock.speed {
        pending.speed = Some((Noisy::new(x.wheel_speed_mps, k * sp.speed_noise_mps, noise), x.engine_speed_rad_s));
        clock.speed += 1.0 / sp.speed_rate_hz;
    }
}

/// Brings the readings up to date with the samples taken since they last were: the
/// noisy values, the sensed forces and the payload estimate from the sampled
/// pressures.
#[inline]
pub(crate) fn read(m: &Instruments<'_>, pending: &mut Pending, r: &mut Readings) {
    let sp = m.sensors;
    if let Some((t, [boom, bucket, angle])) = pending.extension.take() {
        r.boom_extension_m = quantised(boom.value(), sp.extension_resolution_m);
        r.bucket_extension_m = quantised(bucket.value(), sp.extension_resolution_m);
        r.boom_angle_rad = angle.value();
        r.extension_time_s = t;
    }
    if let Some((t, [boom_cap, boom_rod, bucket_cap, bucket_rod])) = pending.pressure.take() {
        r.boom_cap_pa = boom_cap.value();
        r.boom_rod_pa = boom_rod.value();
        r.bucket_cap_pa = bucket_cap.value();
        r.bucket_rod_pa = bucket_rod.value();
        r.boom_force = sp.force_scale * (r.boom_cap_pa * m.boom_cylinder.cap_area() - r.boom_rod_pa * m.boom_cylinder.rod_area());
        r.bucket_force = sp.force_scale * (r.bucket_cap_pa * m.bucket_cylinder.cap_area() - r.bucket_rod_pa * m.bucket_cylinder.rod_area());
        r.payload_estimate_kg = m.weighing.payload(r.boom_force);
        r.pressure_time_s = t;
    }
    if let Some((wheel, engine)) = pending.speed.take() {
        r.wheel_speed_mps = wheel.value();
        r.engine_speed_rad_s = engine;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::machine_preset;

    #[test]
    fn readings_read_once_a_call_are_those_read_after_every_sample() {
        // Samples of every group at 2 ms for 0.3 s, with changing physical values:
        // read after each sample (as the plant read before it deferred the noise) and
        // read only at the end give the same readings, bit for bit, and the noise
        // stream stays in step.
        let m = machine_preset("r520s").unwrap();
        let instruments = Instruments {
            sensors: &m.sensors,
            boom_cylinder: &m.boom_cylinder,
            bucket_cylinder: &m.bucket_cylinder,
            weighing: &m.weighing,
            noise_scale: 1.3,
            extension_bias: [0.004, -0.002],
            pressure_rate_hz: m.sensors.pressure_rate_hz,
        };
        let (mut every, mut once) =
            ((Rng::new(3), SampleClock::default(), Readings::default()), (Rng::new(3), SampleClock::default(), Readings::default()));
        let (mut p_every, mut p_once) = (Pending::default(), Pending::default());
        for step in 0..150 {
            let t = step as f64 * 0.002;
            let sol = Solution { cap_pa: 5e6 + 1e5 * t.sin(), rod_pa: 1e6 - 2e4 * t, ..Default::default() };
            let x = Physical {
                time_s: t,
                boom_extension_m: 0.1 + 0.05 * t,
                bucket_extension_m: 0.2 - 0.03 * t,
                boom_angle_rad: -0.3 + 0.1 * t,
                boom: &sol,
                bucket: &sol,
                wheel_speed_mps: 0.5 * t,
                engine_speed_rad_s: 200.0,
                gear: Gear::Forward(1),
            };
            sample(&instruments, &x, &mut every.0, &mut every.1, &mut every.2, &mut p_every);
            read(&instruments, &mut p_every, &mut every.2);
            sample(&instruments, &x, &mut once.0, &mut once.1, &mut once.2, &mut p_once);
        }
        assert_ne!(p_once, Pending::default(), "samples waiting to be read");
        read(&instruments, &mut p_once, &mut once.2);
        let bits = |r: &Readings| {
            [r.boom_extension_m, r.bucket_extension_m, r.boom_angle_rad, r.extension_time_s, r.boom_cap_pa, r.boom_rod_pa]
                .into_iter()
                .chain([r.bucket_cap_pa, r.bucket_rod_pa, r.pressure_time_s, r.boom_force, r.bucket_force, r.payload_estimate_kg])
                .chain([r.wheel_speed_mps, r.engine_speed_rad_s, r.time_s])
                .map(f64::to_bits)
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&every.2), bits(&once.2));
        assert_ne!(every.2.boom_cap_pa, sol_free_cap(), "the pressures carry noise");
        assert_eq!(every.0.normal().to_bits(), once.0.normal().to_bits());
        assert_eq!(every.0.next_u64(), once.0.next_u64());
    }

    #[test]
    fn extension_readings_are_rounded_to_the_resolution() {
        let mut m = machine_preset("r520s").unwrap();
        m.sensors.extension_resolution_m = 0.000_15;
        let instruments = Instruments {
            sensors: &m.sensors,
            boom_cylinder: &m.boom_cylinder,
            bucket_cylinder: &m.bucket_cylinder,
            weighing: &m.weighing,
            noise_scale: 1.0,
            extension_bias: [0.0, 0.0],
            pressure_rate_hz: m.sensors.pressure_rate_hz,
        };
        let (mut rng, mut clock, mut r, mut pending) = (Rng::new(5), SampleClock::default(), Readings::default(), Pending::default());
        let sol = Solution::default();
        let mut seen = std::collections::BTreeSet::new();
        for step in 0..40 {
            let x = Physical {
                time_s: step as f64 * 0.1,
                boom_extension_m: 0.1 + 1e-4 * step as f64,
                bucket_extension_m: 0.2,
                boom_angle_rad: 0.0,
                boom: &sol,
                bucket: &sol,
                wheel_speed_mps: 0.0,
                engine_speed_rad_s: 200.0,
                gear: Gear::Neutral,
            };
            sample(&instruments, &x, &mut rng, &mut clock, &mut r, &mut pending);
            read(&instruments, &mut pending, &mut r);
            for v in [r.boom_extension_m, r.bucket_extension_m] {
                let lsb = v / 0.000_15;
                assert!((lsb - lsb.round()).abs() < 1e-6, "{v} is not a multiple of the resolution");
            }
            seen.insert((r.boom_extension_m / 0.000_15).round() as i64);
        }
        assert!(seen.len() > 10, "the readings follow the extension: {seen:?}");
    }

    /// The last sample's noiseless boom cap pressure.
    fn sol_free_cap() -> f64 {
        let t = 149.0 * 0.002_f64;
        5e6 + 1e5 * t.sin()
    }
}
