//! From a commanded actuator velocity to a normalized valve command: deadband
//! compensation and saturation.
//!
//! `u = 0` for `vA = 0`; otherwise `u = sign(vA) * min(1, u0 + (1 - u0) |vA| / v_full)`,
//! with `u0` the deadband compensation (the command at which flow is expected to
//! begin) and `v_full` the velocity command that opens the valve fully. `v_full` is
//! not the cylinder's top speed: the field study's gains (1e-7 to 1e-5 (m/s)/N) only
//! produce its reported valve activity with a full scale of about 0.012 m/s on the
//! R520S and 0.005 m/s on the ST14 (estimates, fitted to the paper's saturation
//! findings; see the presets).

use loader_gym_plant::{ParamError, check};
use serde::{Deserialize, Serialize};

/// Velocity-to-valve mapping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValveMap {
    /// Command at which flow is expected to begin [-], in [0, 1).
    pub deadband_compensation: f64,
    /// Velocity command that saturates the valve [m/s].
    pub full_scale_velocity_mps: f64,
}

impl ValveMap {
    /// Checks ranges; `prefix` is the dotted path.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        check::range(&check::path(prefix, "deadband_compensation"), self.deadband_compensation, 0.0, 0.99)?;
        check::positive(&check::path(prefix, "full_scale_velocity_mps"), self.full_scale_velocity_mps, 10.0)
    }

    /// Valve command in [-1, 1] for a velocity command [m/s].
    pub fn command(&self, velocity: f64) -> f64 {
        if velocity == 0.0 || !velocity.is_finite() {
            return 0.0;
        }
        let u0 = self.deadband_compensation;
        let m = (u0 + (1.0 - u0) * velocity.abs() / self.full_scale_velocity_mps).min(1.0);
        velocity.signum() * m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compensates_the_deadband_and_saturates() {
        let m = ValveMap { deadband_compensation: 0.5, full_scale_velocity_mps: 0.012 };
        assert_eq!(m.command(0.0), 0.0);
        assert!((m.command(0.006) - 0.75).abs() < 1e-12);
        assert!((m.command(-0.006) + 0.75).abs() < 1e-12);
        assert_eq!(m.command(0.1), 1.0);
        assert!((m.command(1e-9) - 0.5).abs() < 1e-6, "a tiny velocity sits at the deadband edge");
    }
}
