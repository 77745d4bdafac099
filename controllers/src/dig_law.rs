//! What sets the bucket during the dig phase: an admittance law, the saturated
//! baseline, or a model of a skilled human operator (the scripted rhythm, or the
//! expert who feels the force and lifts the boom).

use loader_gym_plant::{ParamError, Readings, check};
use serde::{Deserialize, Serialize};

use crate::admittance::{AdmittanceLaw, AdmittanceState};
use crate::expert::{ExpertParams, ExpertState};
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
    /// A skilled operator from the literature (`expert.rs`): pumps by feel, lifts
    /// the boom for traction, breaks out by judgement of the fill.
    Expert(ExpertParams),
}

/// What a dig law keeps between calls.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DigLawState {
    /// The admittance law's integral and previous error.
    pub admittance: AdmittanceState,
    /// The operator on this dig (operator law only).
    pub operator: Option<OperatorState>,
    /// The expert on this dig (expert law only).
    pub expert: Option<ExpertState>,
    /// The law's boom valve command (only the expert's lifts; 0 otherwise) [-].
    pub boom: f64,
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
        let expert = match law {
            DigLaw::Expert(p) => Some(ExpertState::new(p, seed)),
            _ => None,
        };
        DigLawState { admittance: AdmittanceState::default(), operator, expert, boom: 0.0, demand: 0.0 }
    }

    /// Where this dig's breakout is, from the ALC's breakout extension [m]: the
    /// operator's own judgement, or none.
    pub fn breakout_offset_m(&self) -> f64 {
        match (&self.operator, &self.expert) {
            (Some(o), _) => o.breakout_offset_m,
            (_, Some(e)) => e.breakout_offset_m,
            _ => 0.0,
        }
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
            DigLaw::Expert(p) => p.validate(prefix),
        }
    }

    /// Bucket valve command for readings `r` (the sensed boom force `r.boom_force`),
    /// `dt` after the previous call and `since_entry` seconds into the dig. Records
    /// the law's demand in `state.demand` and its boom command in `state.boom`.
    pub fn command(&self, state: &mut DigLawState, r: &Readings, dt: f64, since_entry: f64) -> f64 {
        state.boom = 0.0;
        let (command, demand) = match self {
            DigLaw::Admittance { law, valve } => {
                let v = law.velocity(&mut state.admittance, r.boom_force, dt);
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
            DigLaw::Expert(p) => {
                let (u, boom) = match &mut state.expert {
                    Some(e) => e.command(p, r, dt, since_entry),
                    None => ExpertState::new(p, 0).command(p, r, dt, since_entry),
                };
                state.boom = boom;
                (u, u)
            }
        };
        state.demand = demand;
        command
    }
}
