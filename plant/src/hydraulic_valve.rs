//! Proportional directional valve: spool lag, deadband and saturation.
//!
//! The command in [-1, 1] drives the spool through a first-order lag (the servo or
//! pilot stage). The spool passes no flow inside the deadband; outside it the
//! opening rises linearly to 1 at full spool travel. The R520S's valves are moved by
//! hobby-grade servos whose deadband varies from day to day (up to about 0.5 in the
//! field study), so each episode draws its own deadband around the nominal value.

use serde::{Deserialize, Serialize};

use crate::check;
use crate::error::ParamError;
use crate::math;

/// Parameters of one valve section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValveParams {
    /// Nominal deadband: spool travel below which no flow passes [-], in [0, 0.9).
    pub deadband: f64,
    /// Standard deviation of the deadband between episodes [-].
    pub deadband_sd: f64,
    /// Time constant of the spool's first-order response to the command [s].
    pub spool_time_constant_s: f64,
    /// Orifice coefficient at full opening, per metering edge: Q = k * opening * sqrt(dp) [m^3 s^-1 Pa^-0.5].
    pub flow_coefficient: f64,
    /// Backlash of the servo that moves the spool, in command units [-]: reversing,
    /// the command must travel this far before the spool follows, so the same command
    /// reached from above or below gives a different opening.
    #[serde(default)]
    pub servo_backlash: f64,
}

impl ValveParams {
    /// Checks ranges; `prefix` is the dotted path of this valve.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        check::range(&check::path(prefix, "deadband"), self.deadband, 0.0, 0.89)?;
        check::range(&check::path(prefix, "deadband_sd"), self.deadband_sd, 0.0, 0.2)?;
        check::range(&check::path(prefix, "spool_time_constant_s"), self.spool_time_constant_s, 0.0, 2.0)?;
        check::positive(&check::path(prefix, "flow_coefficient"), self.flow_coefficient, 1.0)?;
        check::range(&check::path(prefix, "servo_backlash"), self.servo_backlash, 0.0, 0.5)?;
        Ok(())
    }
}

impl ValveParams {
    /// Fraction of the gap to the command the spool covers in one step of `dt`
    /// (exact discretisation of the first-order lag).
    pub fn spool_step_fraction(&self, dt: f64) -> f64 {
        if self.spool_time_constant_s <= 0.0 { 1.0 } else { 1.0 - math::exp(-dt / self.spool_time_constant_s) }
    }
}

/// The servo's output through its backlash: it follows the command once the command
/// has moved half the backlash past it, and stays put otherwise.
#[inline]
pub fn servo_output(backlash: f64, output: f64, command: f64) -> f64 {
    let half = 0.5 * backlash;
    if command > output + half {
        command - half
    } else if command < output - half {
        command + half
    } else {
        output
    }
}

/// Moves the spool one step towards the command; `fraction` from `spool_step_fraction`.
#[inline]
pub fn advance_spool(fraction: f64, spool: f64, command: f64) -> f64 {
    spool + fraction * (command - spool)
}

/// Effective metering opening in [-1, 1] for a spool position and this episode's deadband.
#[inline]
pub fn opening(spool: f64, deadband: f64) -> f64 {
    let m = spool.abs().min(1.0);
    if m <= deadband { 0.0 } else { spool.signum() * (m - deadband) / (1.0 - deadband) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadband_blocks_and_full_command_opens_fully() {
        assert_eq!(opening(0.45, 0.5), 0.0);
        assert_eq!(opening(-0.45, 0.5), 0.0);
        assert!((opening(0.75, 0.5) - 0.5).abs() < 1e-12);
        assert!((opening(-1.0, 0.5) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn backlash_makes_the_same_command_give_two_outputs() {
        // Up to 0.5 from below, then down to 0.5 from above: 0.04 apart.
        let up = [0.0, 0.3, 0.5].iter().fold(0.0, |o, &c| servo_output(0.04, o, c));
        let down = [0.8, 0.5].iter().fold(up, |o, &c| servo_output(0.04, o, c));
        assert!((up - 0.48).abs() < 1e-12 && (down - 0.52).abs() < 1e-12, "{up} {down}");
        assert_eq!(servo_output(0.0, 0.3, 0.7), 0.7);
    }

    #[test]
    fn spool_lags_the_command() {
        let p = ValveParams { deadband: 0.0, deadband_sd: 0.0, spool_time_constant_s: 0.1, flow_coefficient: 1e-7, servo_backlash: 0.0 };
        let mut s = 0.0;
        let f = p.spool_step_fraction(0.002);
        for _ in 0..50 {
            s = advance_spool(f, s, 1.0);
        }
        // After one time constant the spool has covered 1 - 1/e of the step.
        assert!((s - (1.0 - (-1.0f64).exp())).abs() < 1e-9, "{s}");
    }
}
