//! What an env reports beside its observation after a reset or a step (no
//! timestamps: identical for identical seeds and actions).

/// Where an env's episode is, as clients see it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EnvPhase {
    /// Before the boom force crosses the entry threshold.
    #[default]
    Entry,
    /// Digging.
    Dig,
    /// After breakout, moving to the weighing pose and weighing.
    Breakout,
    /// A load was weighed.
    Done,
    /// The dig failed.
    Failed,
}

/// Info of one env after a reset or step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepInfo {
    /// Phase.
    pub phase: EnvPhase,
    /// Failure reason, when failed.
    pub failure: String,
    /// td at the end of an episode that reached breakout [s].
    pub dig_time_s: Option<f64>,
    /// Wd at the end of an episode that reached breakout.
    pub dig_work: Option<f64>,
    /// Weighed payload [kg].
    pub payload_weighed_kg: Option<f64>,
    /// True payload [kg].
    pub payload_true_kg: f64,
    /// The baseline's command in the action layout.
    pub baseline_action: Vec<f32>,
    /// Reward components.
    pub reward_time: f64,
    /// Reward components.
    pub reward_work: f64,
    /// Reward components.
    pub reward_payload: f64,
    /// Reward components.
    pub reward_failure: f64,
    /// Simulated time [s].
    pub time_s: f64,
    /// The physical actuator work over td at the end of an episode that reached
    /// breakout [J].
    pub dig_work_true_j: Option<f64>,
    /// Fraction of the dig the tyres slipped, at the end of an episode that entered
    /// the pile [-].
    pub wheel_slip_fraction: Option<f64>,
    /// Episode counter of this env.
    pub episode: u32,
}
