//! The policy interface: a pure function of immutable gains, the machine's sensor
//! readings and the policy's own small state, returning a machine command.

use loader_gym_plant::{Command, Readings};
use serde::Serialize;

/// Where a loading cycle is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Phase {
    /// Moving boom and bucket to the entry pose, machine braked.
    EntryPose,
    /// Driving straight at the pile until the boom force crosses the entry threshold.
    Approach,
    /// In the pile: the dig law sets the bucket, the boom is held.
    Dig,
    /// Stuck handling inside the dig: transmission in neutral, waiting.
    StuckWait,
    /// Moving to the weighing pose after breakout.
    WeighPose,
    /// Holding the weighing pose until the readings settle.
    Settle,
    /// Averaging the payload estimate.
    Weigh,
    /// Finished with a weighed payload.
    Done,
    /// Finished without a load.
    Failed,
}

impl Phase {
    /// True for the phases between entry and breakout, where td and Wd accrue.
    pub fn is_digging(self) -> bool {
        matches!(self, Phase::Dig | Phase::StuckWait)
    }

    /// True once the cycle has ended.
    pub fn is_terminal(self) -> bool {
        matches!(self, Phase::Done | Phase::Failed)
    }
}

/// Why a loading cycle failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Failure {
    /// The boom force never crossed the entry threshold (entered too low, struck the
    /// floor, or missed the pile), so the dig law never took over.
    EntryForceNotReached,
    /// The bucket stopped curling and stuck handling did not free it.
    Stalled,
    /// The dig took longer than its time limit.
    DigTimeout,
    /// The boom could not lift the load to the weighing pose.
    LiftCapacityExceeded,
    /// The plant ended the episode (non-finite or diverged state).
    PlantEnded,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = match self {
            Failure::EntryForceNotReached => "entry force never reached",
            Failure::Stalled => "dig stalled",
            Failure::DigTimeout => "dig timed out",
            Failure::LiftCapacityExceeded => "lift capacity exceeded",
            Failure::PlantEnded => "plant ended the episode",
        };
        f.write_str(s)
    }
}

/// A policy: gains in `self`, everything that evolves in `Self::State`.
pub trait Policy: Send + Sync {
    /// The policy's own state (phase, integrators, timers).
    type State: Clone + Send;
    /// State at the start of an episode.
    fn initial_state(&self) -> Self::State;
    /// State at the start of the episode from `seed`, for a policy with variation
    /// of its own (a human operator); by default the same for every seed.
    fn reset(&self, seed: u64) -> Self::State {
        let _ = seed;
        self.initial_state()
    }
    /// The command for the current readings; advances the policy's state.
    fn act(&self, state: &mut Self::State, readings: &Readings) -> Command;
    /// Phase of the cycle.
    fn phase(&self, state: &Self::State) -> Phase;
    /// The failure, once the phase is `Failed`.
    fn failure(&self, state: &Self::State) -> Option<Failure>;
    /// The weighed payload [kg], once the phase is `Done`.
    fn weighed_payload(&self, state: &Self::State) -> Option<f64>;
    /// Bucket valve command's magnitude is at saturation (for saturation statistics).
    fn saturated(&self, state: &Self::State) -> bool;
    /// Stuck-handling loops used so far.
    fn stuck_loops(&self, _state: &Self::State) -> u32 {
        0
    }
    /// What the dig law last asked of the bucket, as a share of full valve [-]
    /// (`DigLawState::demand`); 1 for a policy without a dig law.
    fn dig_demand(&self, _state: &Self::State) -> f64 {
        1.0
    }
}
