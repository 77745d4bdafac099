//! Gymnasium semantics over the plant and the built-in ALC, free of gRPC: env
//! configs, spaces, the `dig` and `full` tasks, rewards, batches with autoreset.
//!
//! # Description
//! A hydraulic wheel loader (R520S or ST14) digs a fragmented rock pile. In the
//! `dig` task the built-in ALC (`case2` on the R520S, `case3` on the ST14) runs
//! entry, breakout and weighing and the agent sets the bucket (optionally the boom)
//! while digging; in the `full` task the agent does everything.
//!
//! # Action Space
//! `dig`: `[bucket]` or `[boom, bucket]` in [-1, 1]. `full`: `[boom, bucket,
//! throttle, brake, gear]` in [-1, 1] (throttle and brake mapped to [0, 1]; gear
//! below -1/3 reverse, above 1/3 first, else neutral). See `ActionLayout`.
//!
//! # Observation Space
//! The machine's sensor readings, time and time since entry (the `OBSERVATIONS`
//! table), float32, clipped into the stated bounds.
//!
//! # Reward
//! `-time_weight * dt - work_weight * dWd / unit` per step (unit: kJ on the R520S,
//! MJ of vehicle units on the ST14), `+payload_weight * Md [t]` on a weighed load,
//! `-failure_penalty` on a failed dig; components in `StepInfo`. With
//! `payload_reward_as_captured` the payload reward is paid as the true mass in the
//! bucket grows (`payload_weight` x its change [t] per step) and settled at the end,
//! so that every episode's return is unchanged (potential-based shaping).
//!
//! # Starting State
//! The machine at a distance from the toe drawn from the configured range; pile,
//! floor, spill, sensor offsets and the rest of the plant's variability (each source
//! a configurable range, `nominal` for none) from the episode seed; `dig` starts at
//! entry.
//!
//! # Episode End
//! Terminated when a load is weighed or the dig fails (its mechanism in the info's
//! `failure`); truncated at the time limit.
//!
//! # Arguments
//! `GymConfigInput` (the proto's `EnvConfig`).
//!
//! # Version History
//! v6 (the Python R520S reduced-pile ids' settings): v5's, and a physics step of 4 ms
//! for the R520S's 2 ms (`physics_step_s = 0.004`) with free-air steps of 2 (8 ms, as
//! v5's); R520S episodes under the ALC step 1.76x as fast, and over 1,000 seeds per
//! policy are as close to the plant at 1 ms as v5's (`episode/examples/dt_check.rs`).
//! The ST14's ids and the rock-pile ids stay at v5.
//! v5 (the Python ids' settings): v4's, and the supply's pressure found by Newton's
//! method from the last step's pressure (`pressure_solve = "newton"`) where v4's
//! bracketed search took about ten evaluations from scratch; both find it to under
//! 1 Pa, so trajectories agree to that tolerance, not to the bit (the ALC's mean
//! td, Wd and Md over seeds 1-64 equal to six digits). R520S episodes under the ALC
//! step 1.3x as fast (`episode/benches/alc_realtime.rs`); the ST14's pump seldom saturates, so its steps hardly change.
//! v4 (the Python ids' settings): v3's, and free-air steps of 4 (`free_air_steps`):
//! while nothing touches the bucket (the approach, the lift, the weighing) the plant
//! integrates four physics steps as one, so the dig task steps 1.2-1.5x as fast;
//! the ALC's mean td, Wd and Md over seeds 1-64 move by up to 1.2 %, within the
//! plant's own step error; every step the agent digs in is a physics step as before.
//! v3 (the Python ids' settings): v2's, and the ALC's pose timeout at the presets' 30
//! s (`alc_pose_timeout_s`): v2's 15 s timed out a loaded ST14's approach to the
//! weighing pose (14.8-15.0 s), failing digs the field would have weighed.
//! v2 (the Python ids' settings over this server's defaults): observations scaled
//! onto [-1, 1] (`observation_scaling = "scaled"`) and the payload reward paid as
//! captured (`payload_reward_as_captured`); the plant as v1. v1: digs vary and fail
//! by physical causes (see `Variation`), the R520S refitted to the field, an
//! operator who is a person, textbook drift densities, a failed dig ending on the
//! step its failure is detected. v0, the first plant. A config with none of the v2, v3,
//! v4, v5 or v6 settings behaves as v1.

mod action;
mod batch;
mod batch_step;
mod config;
mod env;
mod error;
mod info;
mod observation;
pub mod pool;
mod space;
mod task;

pub use action::ActionLayout;
pub use batch::{EnvBatch, select_envs};
pub use batch_step::BatchStep;
pub use config::{
    AutoresetMode, GymConfig, GymConfigInput, RewardWeights, VARIABILITY_FIELDS, set_free_air_steps, set_physics_step, set_pressure_solve,
};
pub use env::Env;
pub use error::{ECHO_CHARS, GymError, cut, echo, field_of};
pub use info::{EnvPhase, StepInfo};
pub use observation::{OBSERVATIONS, Observation, Scales, observation_index, observation_names};
pub use space::Component;
pub use task::Task;
