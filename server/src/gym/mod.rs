//! Gymnasium semantics over the plant and the built-in ALC, free of gRPC: env
//! configs, spaces, the `dig` and `full` tasks, rewards, batches with autoreset.

mod batch;
mod config;
mod env;
mod error;
mod spec;

pub use batch::{BatchStep, EnvBatch, StepInfo};
pub use config::{AutoresetMode, GymConfig, GymConfigInput, RewardWeights, Task};
pub use env::{Env, EnvPhase};
pub use error::GymError;
pub use spec::{Component, OBSERVATIONS, action_components, observation_components};
