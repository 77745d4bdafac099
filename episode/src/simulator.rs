//! A plant and a policy stepped together at the control period (Drake's Simulator
//! is the model): the policy acts on the readings, the plant holds its command for
//! one period, and a `DigRecorder` keeps the dig's metrics from the policy's phase.
//!
//! Acting is explicit and happens at most once per reading: `act` gives the policy's
//! command for the current readings (acting on them the first time it is asked), and
//! `step` holds a command for one period. A caller that drives the machine itself for
//! a while (an agent digging) still lets the policy act every step, so its phase,
//! timers and stuck handling follow the machine.

use std::sync::Arc;

use loader_gym_controllers::{Cause, DigMetrics, Failure, Outcome, Phase, Policy};
use loader_gym_plant::{Command, InitialParams, ParamError, Plant, PlantParams, Readings, StepError, Truth, Variation};

use crate::diagnosis::Diagnosis;
use crate::recorder::DigRecorder;

/// A plant, a policy and the dig so far.
pub struct Simulator<P: Policy> {
    plant: Plant,
    policy: P,
    state: P::State,
    control_period_s: f64,
    seed: u64,
    /// The policy's command for the current readings, once it has acted on them.
    acted: Option<Command>,
    /// The work increment the last `act` recorded.
    work_increment: Option<f64>,
    recorder: DigRecorder,
    diagnosis: Diagnosis,
}

impl<P: Policy> Simulator<P> {
    /// A simulator for these plant parameters and policy, acting every
    /// `control_period_s`; its plant is built for `seed` (a rock pile pours the
    /// snapshot that seed picks), and each episode starts with `reset`.
    pub fn new(params: Arc<PlantParams>, policy: P, control_period_s: f64, seed: u64) -> Result<Self, ParamError> {
        let plant = Plant::from_shared(params, seed)?;
        Ok(Self::on(plant, policy, control_period_s))
    }

    /// A simulator on an existing plant.
    pub fn on(plant: Plant, policy: P, control_period_s: f64) -> Self {
        let state = policy.initial_state();
        let diagnosis = Diagnosis::new(plant.params().machine.supply.max_pressure());
        Simulator {
            plant,
            policy,
            state,
            control_period_s,
            seed: 0,
            acted: None,
            work_increment: None,
            recorder: DigRecorder::default(),
            diagnosis,
        }
    }

    /// Starts an episode from `seed` at the plant's own start.
    pub fn reset(&mut self, seed: u64) {
        let initial = self.plant.params().initial.clone();
        self.reset_varied(seed, &initial, &Variation::default());
    }

    /// Starts an episode from `seed` at `initial`, with the pile varied for it.
    pub fn reset_varied(&mut self, seed: u64, initial: &InitialParams, variation: &Variation) {
        self.plant.reset_varied(seed, initial, variation);
        // The policy's own draws (the operator's) under the plant's math.
        let _math = self.plant.params().math.select();
        self.state = self.policy.reset(seed);
        self.seed = seed;
        self.acted = None;
        self.work_increment = None;
        self.recorder = DigRecorder::default();
        self.diagnosis = Diagnosis::new(self.plant.params().machine.supply.max_pressure());
    }

    /// The policy's command for the current readings; the first call on a reading
    /// advances the policy and records the step.
    pub fn act(&mut self) -> Command {
        if let Some(cmd) = self.acted {
            return cmd;
        }
        let r = *self.plant.readings();
        let _math = self.plant.params().math.select();
        let cmd = self.policy.act(&mut self.state, &r);
        let phase = self.policy.phase(&self.state);
        self.work_increment = self.recorder.record(phase, &r, self.plant.truth(), self.policy.saturated(&self.state));
        self.diagnosis.record(phase, self.plant.truth(), self.policy.dig_demand(&self.state), r.time_s);
        self.acted = Some(cmd);
        cmd
    }

    /// Holds `cmd` for one control period. The policy acts on the new readings at the
    /// next `act`.
    pub fn step(&mut self, cmd: &Command) -> Result<(), StepError> {
        self.acted = None;
        self.work_increment = None;
        self.plant.step(cmd, self.control_period_s).map(|_| ())
    }

    /// Holds `cmd` for `duration_s` (not a control period: the policy is not asked).
    pub fn hold(&mut self, cmd: &Command, duration_s: f64) -> Result<(), StepError> {
        self.acted = None;
        self.work_increment = None;
        self.plant.step(cmd, duration_s).map(|_| ())
    }

    /// Work the last `act` added to Wd, when it took a sample after another.
    pub fn work_increment(&self) -> Option<f64> {
        self.work_increment
    }

    /// The policy's phase.
    pub fn phase(&self) -> Phase {
        self.policy.phase(&self.state)
    }

    /// The policy's failure, once failed.
    pub fn failure(&self) -> Option<Failure> {
        self.policy.failure(&self.state)
    }

    /// The payload the policy weighed, once done [kg].
    pub fn weighed_payload(&self) -> Option<f64> {
        self.policy.weighed_payload(&self.state)
    }

    /// The policy.
    pub fn policy(&self) -> &P {
        &self.policy
    }

    /// The dig so far.
    pub fn recorder(&self) -> &DigRecorder {
        &self.recorder
    }

    /// What the sensors read now.
    pub fn readings(&self) -> &Readings {
        self.plant.readings()
    }

    /// Ground truth now.
    pub fn truth(&self) -> &Truth {
        self.plant.truth()
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Simulated time since reset [s].
    pub fn time(&self) -> f64 {
        self.plant.time()
    }

    /// True once the plant has ended the episode (non-finite or diverged state).
    pub fn plant_ended(&self) -> bool {
        self.plant.ended().is_some()
    }

    /// The control period [s].
    pub fn control_period_s(&self) -> f64 {
        self.control_period_s
    }

    /// The physical mechanism of `failure`, now.
    pub fn cause(&self, failure: Failure) -> Cause {
        self.diagnosis.cause(failure, self.plant.time())
    }

    /// The dig's metrics with `outcome`, the policy's weighed payload and the true
    /// one, and a failure's mechanism.
    pub fn metrics(&self, outcome: Outcome) -> DigMetrics {
        let mut m = self.recorder.metrics(
            self.seed,
            outcome,
            self.policy.weighed_payload(&self.state),
            self.plant.truth(),
            self.policy.stuck_loops(&self.state),
        );
        m.cause = match outcome {
            Outcome::Failed(f) => Some(self.cause(f)),
            Outcome::TimeLimit => Some(Cause::Timeout),
            Outcome::Success => None,
        };
        m
    }
}
