//! Gymnasium semantics over the plant and the built-in ALC, free of gRPC: env
//! configs, spaces, the `dig` and `full` tasks, rewards, batches with autoreset.
//!
//! The env itself, under Gymnasium's headings (Description, Action Space,
//! Observation Space, Reward, Starting State, Episode End, Arguments, Version
//! History), is documented on `Env`; what each revision means, in `revision`.

mod action;
mod batch;
mod batch_step;
mod config;
mod env;
mod error;
mod info;
mod observation;
pub mod pool;
mod revision;
mod revision_doc;
mod space;
mod task;

pub use action::ActionLayout;
pub use batch::{EnvBatch, select_envs};
pub use batch_step::BatchStep;
pub use config::{AutoresetMode, GymConfig, GymConfigInput, RewardWeights, VARIABILITY_FIELDS, apply_plant_knobs};
pub use env::Env;
pub use error::{ECHO_CHARS, GymError, cut, echo};
pub use info::{EnvPhase, StepInfo};
pub use observation::{OBSERVATIONS, Observation, Scales, observation_index, observation_names};
pub use revision::{Exception, Knobs, LATEST_REVISION, Overrides, REVISIONS, Revision, revision};
pub use revision_doc::revisions_markdown;
pub use space::Component;
pub use task::Task;
