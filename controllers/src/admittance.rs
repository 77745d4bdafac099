//! The field study's three admittance laws: bucket actuator velocity from the boom
//! force error `ef = fT - fS` (positive velocity curls the bucket back).
//!
//! - Case 1, one-sided P: `vA = -kp * ef` when `ef <= 0`, else 0. Never curls down.
//! - Case 2, double-sided PI: `vA = kp * ef + ki * Ef`, with `Ef` the trapezoid
//!   integral `Ef_i = Ef_(i-1) + (ef_i + ef_(i-1)) dt / 2` clamped to `[-Efmax, Efmax]`
//!   (anti-windup).
//! - Case 3, two-sided P: `vA = kA * ef`.
//!
//! Forces are in the machine's sensed-force units (N on the R520S; vehicle units on
//! the ST14, so its paper values fT = 10 MN and kA = 0.001 (m/s)/MN are typed as
//! `target = 10e6`, `kp = 1e-9`).

use loader_gym_plant::{ParamError, check};
use serde::{Deserialize, Serialize};

/// One admittance law with its gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "case", rename_all = "snake_case", deny_unknown_fields)]
pub enum AdmittanceLaw {
    /// Case 1: one-sided proportional.
    OneSidedP {
        /// Target boom force fT [sensed-force units].
        target: f64,
        /// Gain kp [(m/s) per sensed-force unit].
        kp: f64,
    },
    /// Case 2: double-sided PI with trapezoid integral and anti-windup clamp.
    Pi {
        /// Target boom force fT.
        target: f64,
        /// Proportional gain kp [(m/s) per unit].
        kp: f64,
        /// Integral gain ki [(m/s) per unit-second].
        ki: f64,
        /// Integral clamp Efmax [unit s].
        integral_max: f64,
    },
    /// Case 3: two-sided proportional.
    TwoSidedP {
        /// Target boom force fT.
        target: f64,
        /// Gain kA [(m/s) per unit].
        kp: f64,
    },
}

/// The law's own state: the integral and the previous error.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AdmittanceState {
    /// Ef, the clamped trapezoid integral of the error [unit s].
    pub integral: f64,
    /// The previous error, once there is one.
    pub previous_error: Option<f64>,
}

impl AdmittanceLaw {
    /// The target force fT.
    pub fn target(&self) -> f64 {
        match self {
            AdmittanceLaw::OneSidedP { target, .. } | AdmittanceLaw::Pi { target, .. } | AdmittanceLaw::TwoSidedP { target, .. } => *target,
        }
    }

    /// Checks the gains; `prefix` is the dotted path. A proportional law's gain is
    /// positive (zero never curls, a negative gain reverses the sign rule that makes
    /// every case finish), the PI's gains non-negative, each at most 1 (m/s) per
    /// sensed-force unit; the target is a positive force (the boom pushes on the
    /// pile) up to 1e12 units.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        check::positive(&p("target"), self.target(), 1e12)?;
        match *self {
            AdmittanceLaw::OneSidedP { kp, .. } | AdmittanceLaw::TwoSidedP { kp, .. } => check::positive(&p("kp"), kp, 1.0),
            AdmittanceLaw::Pi { kp, ki, integral_max, .. } => {
                check::range(&p("kp"), kp, 0.0, 1.0)?;
                check::range(&p("ki"), ki, 0.0, 1.0)?;
                check::range(&p("integral_max"), integral_max, 0.0, 1e12)
            }
        }
    }

    /// Checks the target and gains against a machine whose largest sensed boom force
    /// is `largest_force` [sensed units] and whose valve opens fully at
    /// `full_scale_mps`: a target at most twice that force (above it the law could
    /// never see fS over fT), and gains at most what opens the valve fully at an
    /// error of a thousandth of it (beyond, the law is a switch; ki per second).
    pub fn validate_for(&self, prefix: &str, largest_force: f64, full_scale_mps: f64) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        let refuse = |field: &str, value: f64, allowed: String| Err(ParamError { field: p(field), value: format!("{value}"), allowed });
        let gain = |field: &str, value: f64| {
            let hi = 1000.0 * full_scale_mps / largest_force;
            if value.is_finite() && (0.0..=hi).contains(&value) {
                return Ok(());
            }
            refuse(
                field,
                value,
                format!(
                    "0 to {hi:.3e} on this machine: above it the valve opens fully at an error of a thousandth of its largest sensed boom force ({largest_force:.3e})"
                ),
            )
        };
        let target = self.target();
        if !(target.is_finite() && target > 0.0 && target <= 2.0 * largest_force) {
            return refuse(
                "target",
                target,
                format!("above 0 and at most {:.3e} on this machine: twice its largest sensed boom force", 2.0 * largest_force),
            );
        }
        match *self {
            AdmittanceLaw::OneSidedP { kp, .. } | AdmittanceLaw::TwoSidedP { kp, .. } => gain("kp", kp),
            AdmittanceLaw::Pi { kp, ki, .. } => {
                gain("kp", kp)?;
                gain("ki", ki)
            }
        }
    }

    /// Commanded bucket actuator velocity [m/s] for sensed boom force `fs`, `dt` after
    /// the previous call.
    pub fn velocity(&self, state: &mut AdmittanceState, fs: f64, dt: f64) -> f64 {
        let ef = self.target() - fs;
        let v = match *self {
            AdmittanceLaw::OneSidedP { kp, .. } => {
                if ef <= 0.0 {
                    -kp * ef
                } else {
                    0.0
                }
            }
            AdmittanceLaw::Pi { kp, ki, integral_max, .. } => {
                if let Some(prev) = state.previous_error {
                    state.integral = (state.integral + (ef + prev) * dt / 2.0).clamp(-integral_max, integral_max);
                }
                kp * ef + ki * state.integral
            }
            AdmittanceLaw::TwoSidedP { kp, .. } => kp * ef,
        };
        state.previous_error = Some(ef);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn case1_is_one_sided_and_curls_back_above_target() {
        let law = AdmittanceLaw::OneSidedP { target: 80e3, kp: 1e-6 };
        let mut s = AdmittanceState::default();
        // fS = 100 kN, ef = -20 kN: vA = -1e-6 * -20e3 = 0.02 m/s (curl back).
        assert!((law.velocity(&mut s, 100e3, 0.1) - 0.02).abs() < 1e-15);
        // Below target: never curls down.
        assert_eq!(law.velocity(&mut s, 50e3, 0.1), 0.0);
        assert_eq!(law.velocity(&mut s, 80e3, 0.1), 0.0);
    }

    #[test]
    fn case2_integrates_by_trapezoid_and_clamps() {
        let law = AdmittanceLaw::Pi { target: 178e3, kp: 1e-7, ki: 1.2e-7, integral_max: 1.25e4 * 0.099 };
        let mut s = AdmittanceState::default();
        // First call: no integral yet. ef = 8 kN -> vA = 1e-7 * 8e3 = 8e-4.
        assert!((law.velocity(&mut s, 170e3, 0.099) - 8e-4).abs() < 1e-15);
        // Second call: ef = 10 kN, Ef = (8e3 + 10e3) * 0.099 / 2 = 891 N s.
        let v = law.velocity(&mut s, 168e3, 0.099);
        assert!((s.integral - 891.0).abs() < 1e-9, "{}", s.integral);
        assert!((v - (1e-7 * 10e3 + 1.2e-7 * 891.0)).abs() < 1e-15);
        // Third: (10e3 + 10e3) * 0.099 / 2 = 990 more, clamped at 1237.5.
        law.velocity(&mut s, 168e3, 0.099);
        assert!((s.integral - 1237.5).abs() < 1e-9, "{}", s.integral);
        // Negative errors wind it down and clamp on the other side.
        for _ in 0..10 {
            law.velocity(&mut s, 300e3, 0.099);
        }
        assert!((s.integral + 1237.5).abs() < 1e-9);
        // Double-sided: above target it curls down.
        assert!(law.velocity(&mut s, 300e3, 0.099) < 0.0);
    }

    #[test]
    fn case3_is_two_sided_in_vehicle_units() {
        // ST14: fT = 10 MN, kA = 0.001 (m/s)/MN.
        let law = AdmittanceLaw::TwoSidedP { target: 10e6, kp: 1e-9 };
        let mut s = AdmittanceState::default();
        assert!((law.velocity(&mut s, 8e6, 0.05) - 0.002).abs() < 1e-15);
        assert!((law.velocity(&mut s, 11e6, 0.05) + 0.001).abs() < 1e-15);
    }
}
