//! dm_env_rpc v1 (google-deepmind/dm_env_rpc), the established open protocol for
//! environments over gRPC, served beside loader-gym's own protocol by the same
//! server: `dm_env_rpc.v1.Environment.Process`.
//!
//! - Worlds: `CreateWorld` settings choose the env (`settings`: machine, pile, task,
//!   pile_model, observation_scaling, baseline_policy as strings; control_period_s,
//!   episode_time_limit_s as numbers; clip_actions, agent_commands_boom, nominal,
//!   payload_reward_as_captured as bools), all optional: none gives the default
//!   ST14 dig world. A world is a one-env handle of the loader-gym service, bound to
//!   the stream that created it. One world joined per stream; many worlds per stream.
//! - Specs: every action component a float32 scalar with its bounds (uids 1..n);
//!   every observation component a float32 scalar with its bounds (uids 1..m), then
//!   `reward` and `baseline_action` (the ALC's command in the same state, shape [n]).
//!   The discount is the state's (see `world`): 0 when TERMINATED, else 1.
//! - Steps: the first step after joining, resetting or an episode's end starts an
//!   episode and ignores its actions; later steps set the actions sent (an action not
//!   sent keeps its last value, 0 before any) and step the env. The state is
//!   TERMINATED when the dig is done or failed, INTERRUPTED at the time
//!   limit, else RUNNING. Only requested observations are returned.
//! - Seeds: `JoinWorld`, `Reset` and `ResetWorld` take an optional `seed` setting
//!   for the next episode; without one the env's seed stream continues.

pub mod pb;
mod service;
mod settings;
mod tensor;
mod world;

pub use service::DmEnvRpc;
