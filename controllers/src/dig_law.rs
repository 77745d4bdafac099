//! What sets the bucket during the dig phase: an admittance law, the saturated
//! baseline, or a model of a skilled human operator.

use loader_gym_plant::{ParamError, check};
use serde::{Deserialize, Serialize};

use crate::admittance::{AdmittanceLaw, AdmittanceState};
use crate::operator::{OperatorParams, OperatorState};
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
    /// A skilled operator on the ST14 pumping the bucket valve rhythmically
    /// between closed and open, with a person's timing; never curls down.
    Operator(OperatorParams),
}

/// What a dig law keeps between calls.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DigLawState {
    /// The admittance law's integral and previous error.
    pub admittance: AdmittanceState,
    /// The operator on this dig (operator law only).
    pub operator: Option<OperatorState>,
    /// What the law last asked of the bucket, as a share of full valve [-]: the
    /// admittance law's velocity over its valve's full scale (zero when its error is
    /// driven to zero), 1 for saturated digging, the operator's valve command.
    pub demand: f64,
}

impl DigLawState {
    /// The state of `law` at the start of the dig from `seed`.
    pub fn new(law: &DigLaw, seed: u64) -> Self {
        let operator = match law {
            DigLaw::Operator(p) => Some(OperatorState::new(p, seed)),
            _ => None,
        };
        DigLawState { admittance: AdmittanceState::default(), operator, demand: 0.0 }
    }

    /// Where this dig's breakout is, from the ALC's breakout extension [m]: the
    /// operator's own judgement, or none.
    pub fn breakout_offset_m(&self) -> f64 {
        self.operator.as_ref().map_or(0.0, |o| o.breakout_offset_m)
    }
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
            DigLaw::Operator(p) => p.validate(prefix),
        }
    }

    /// Bucket valve command for sensed boom force `fs`, `dt` after the previous
    /// call and `since_entry` seconds into the dig.
    /// Records the law's demand in `state.demand`.
    pub fn command(&self, state: &mut DigLawState, fs: f64, dt: f64, since_entry: f64) -> f64 {
        let (command, demand) = match self {
            DigLaw::Admittance { law, valve } => {
                let v = law.velocity(&mut state.admittance, fs, dt);
                (valve.command(v), v / valve.full_scale_velocity_mps)
            }
            DigLaw::Saturated => (1.0, 1.0),
            DigLaw::Operator(p) => {
                let u = match &mut state.operator {
                    Some(o) => o.command(p, since_entry),
                    None => OperatorState::new(p, 0).command(p, since_entry),
                };
                (u, u)
            }
        };
        state.demand = demand;
        command
    }
}
