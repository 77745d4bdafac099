//! What sets the bucket during the dig phase: an admittance law, the saturated
//! baseline, or a model of a skilled human operator.

use loader_gym_plant::{ParamError, check};
use serde::{Deserialize, Serialize};

use crate::admittance::{AdmittanceLaw, AdmittanceState};
use crate::valve_map::ValveMap;

/// The bucket's command law while digging.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum DigLaw {
    /// The ALC: an admittance law and its velocity-to-valve map.
    Admittance {
        /// The law and gains.
        law: AdmittanceLaw,
        /// Velocity command to valve command.
        valve: ValveMap,
    },
    /// "Saturated" digging (as in a Caterpillar patent): once the entry force is
    /// reached, curl at maximum velocity.
    Saturated,
    /// A skilled operator on the ST14 oscillating the bucket valve rhythmically
    /// between closed and open; never curls down.
    Operator {
        /// Period of one close-open cycle [s].
        period_s: f64,
        /// Fraction of the period the valve is open [-].
        open_fraction: f64,
        /// Valve command while open [-].
        open_command: f64,
    },
}

impl DigLaw {
    /// Checks the law's parameters; `prefix` is the dotted path.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        match self {
            DigLaw::Admittance { law, valve } => {
                law.validate(&check::path(prefix, "law"))?;
                valve.validate(&check::path(prefix, "valve"))
            }
            DigLaw::Saturated => Ok(()),
            DigLaw::Operator { period_s, open_fraction, open_command } => {
                check::positive(&check::path(prefix, "period_s"), *period_s, 60.0)?;
                check::range(&check::path(prefix, "open_fraction"), *open_fraction, 0.0, 1.0)?;
                check::range(&check::path(prefix, "open_command"), *open_command, -1.0, 1.0)
            }
        }
    }

    /// Bucket valve command for sensed boom force `fs`, `dt` after the previous
    /// call and `since_entry` seconds into the dig.
    pub fn command(&self, state: &mut AdmittanceState, fs: f64, dt: f64, since_entry: f64) -> f64 {
        match self {
            DigLaw::Admittance { law, valve } => valve.command(law.velocity(state, fs, dt)),
            DigLaw::Saturated => 1.0,
            DigLaw::Operator { period_s, open_fraction, open_command } => {
                let phase = (since_entry / period_s).fract();
                if phase < *open_fraction { *open_command } else { 0.0 }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operator_oscillates_between_closed_and_open() {
        let law = DigLaw::Operator { period_s: 1.0, open_fraction: 0.5, open_command: 1.0 };
        let mut s = AdmittanceState::default();
        let cmds: Vec<f64> = (0..8).map(|i| law.command(&mut s, 0.0, 0.25, i as f64 * 0.25)).collect();
        assert_eq!(cmds, vec![1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0]);
    }
}
