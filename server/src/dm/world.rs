//! A joined world: the specs (uids for every action component; for every
//! observation component, `reward` and `baseline_action`, the ALC's command in the
//! same state), the episode's state (the next step starts an episode, as the
//! protocol's first step does), and the last value sent for each action.
//!
//! No `discount` observation: the upstream `DmEnvAdaptor` returns a served discount
//! even on a sequence's first step, which dm_env's own checks reject; without one it
//! derives the discount from the state (0 when TERMINATED, else 1), which is this
//! server's discount.

use std::collections::HashMap;

use super::pb::{ActionObservationSpecs, TensorSpec};
use super::tensor::spec;
use crate::pb::EnvSpec;

/// Names of the extra observations, after the env's own: the step's reward.
pub const REWARD: &str = "reward";
/// The ALC's command in the same state, one element per action component.
pub const BASELINE: &str = "baseline_action";

/// The world a connection has joined.
#[derive(Debug, Clone)]
pub struct Joined {
    /// The world (its env handle).
    pub world: String,
    /// The specs.
    pub specs: ActionObservationSpecs,
    /// Action bounds by component.
    pub action_bounds: Vec<(f32, f32)>,
    /// Number of the env's own observation components.
    pub env_observations: usize,
    /// The next step starts an episode (after join, reset, or an episode's end).
    pub starting: bool,
    /// The seed the next episode starts from (None: the env's stream continues).
    pub seed: Option<u64>,
    /// The last value sent for each action component (0 before any).
    pub actions: Vec<f32>,
}

/// The specs of an env's spec: action uids 1..=n, observation uids 1..=m, then
/// reward and baseline_action.
pub fn specs_of(s: &EnvSpec) -> (ActionObservationSpecs, Vec<(f32, f32)>) {
    let bounds: Vec<(f32, f32)> = s.actions.iter().map(|c| (c.low as f32, c.high as f32)).collect();
    let actions: HashMap<u64, TensorSpec> = s
        .actions
        .iter()
        .enumerate()
        .map(|(i, c)| (i as u64 + 1, spec(&c.name, vec![], Some((vec![c.low as f32], vec![c.high as f32])))))
        .collect();
    let mut observations: HashMap<u64, TensorSpec> = s
        .observations
        .iter()
        .enumerate()
        .map(|(i, c)| (i as u64 + 1, spec(&c.name, vec![], Some((vec![c.low as f32], vec![c.high as f32])))))
        .collect();
    let m = s.observations.len() as u64;
    observations.insert(m + 1, spec(REWARD, vec![], None));
    let (lo, hi): (Vec<f32>, Vec<f32>) = bounds.iter().copied().unzip();
    observations.insert(m + 2, spec(BASELINE, vec![bounds.len() as i32], Some((lo, hi))));
    (ActionObservationSpecs { actions, observations }, bounds)
}
