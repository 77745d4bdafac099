//! A batch of N envs under one handle: packed actions in, packed observations out,
//! seeds `seed + i`, and Gymnasium's three autoreset modes.

use std::sync::Arc;

use loader_gym_plant::View;

use crate::gym::config::{AutoresetMode, GymConfig};
use crate::gym::env::Env;
use crate::gym::error::GymError;
use crate::gym::info::{EnvPhase, StepInfo};

/// The result of stepping a batch.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BatchStep {
    /// num_envs * observation size.
    pub observations: Vec<f32>,
    /// Rewards.
    pub rewards: Vec<f32>,
    /// Terminated flags.
    pub terminated: Vec<bool>,
    /// Truncated flags.
    pub truncated: Vec<bool>,
    /// Infos.
    pub infos: Vec<StepInfo>,
    /// SAME_STEP: which envs ended this step.
    pub has_final: Vec<bool>,
    /// SAME_STEP: their last observations (zeros elsewhere).
    pub final_observations: Vec<f32>,
    /// SAME_STEP: their last infos (defaults elsewhere).
    pub final_infos: Vec<StepInfo>,
}

struct Slot {
    env: Env,
    base_seed: u64,
    episode: u32,
    started: bool,
    pending_reset: bool,
}

/// N envs.
pub struct EnvBatch {
    cfg: Arc<GymConfig>,
    slots: Vec<Slot>,
    obs_len: usize,
    act_len: usize,
}

/// Batches at least this large step their envs on several threads.
const PARALLEL_FROM: usize = 64;

/// One env's part of a batch step.
struct SlotOut {
    obs: Vec<f32>,
    reward: f32,
    terminated: bool,
    truncated: bool,
    info: StepInfo,
    /// SAME_STEP: the ended episode's last observation and info.
    last: Option<(Vec<f32>, StepInfo)>,
}

/// Steps (or autoresets) one env.
fn step_slot(slot: &mut Slot, action: &[f32], obs_len: usize, mode: AutoresetMode) -> SlotOut {
    let mut obs = vec![0.0; obs_len];
    if slot.pending_reset {
        // NEXT_STEP: this step resets the env; its action is ignored.
        slot.episode += 1;
        slot.pending_reset = false;
        let info = slot.env.reset(episode_seed(slot.base_seed, slot.episode), slot.episode);
        slot.env.observe(&mut obs);
        return SlotOut { obs, reward: 0.0, terminated: false, truncated: false, info, last: None };
    }
    let s = slot.env.step(action);
    slot.env.observe(&mut obs);
    let ended = s.terminated || s.truncated;
    let mut out = SlotOut { obs, reward: s.reward as f32, terminated: s.terminated, truncated: s.truncated, info: s.info, last: None };
    match mode {
        AutoresetMode::NextStep => slot.pending_reset = ended,
        AutoresetMode::SameStep if ended => {
            slot.episode += 1;
            let info = slot.env.reset(episode_seed(slot.base_seed, slot.episode), slot.episode);
            let mut reset_obs = vec![0.0; obs_len];
            slot.env.observe(&mut reset_obs);
            let last_obs = std::mem::replace(&mut out.obs, reset_obs);
            let last_info = std::mem::replace(&mut out.info, info);
            out.last = Some((last_obs, last_info));
        }
        _ => {}
    }
    out
}

/// The seed of an env's `episode`-th episode in its stream from `base`.
fn episode_seed(base: u64, episode: u32) -> u64 {
    if episode == 0 { base } else { loader_gym_plant::Rng::stream(base, episode as u64).next_u64() }
}

impl EnvBatch {
    /// `n` envs of a configuration.
    pub fn new(cfg: Arc<GymConfig>, n: usize) -> Self {
        let slots = (0..n)
            .map(|i| Slot { env: Env::new(cfg.clone()), base_seed: i as u64, episode: 0, started: false, pending_reset: false })
            .collect();
        EnvBatch { obs_len: cfg.observations.len(), act_len: cfg.actions.size(), cfg, slots }
    }

    /// Number of envs.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// True for an empty batch (never: batches have at least one env).
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Observation size.
    pub fn observation_len(&self) -> usize {
        self.obs_len
    }

    /// The configuration.
    pub fn config(&self) -> &Arc<GymConfig> {
        &self.cfg
    }

    /// Env `index` as a picture needs it.
    pub fn view(&self, index: usize) -> Result<View, GymError> {
        let slot = self
            .slots
            .get(index)
            .ok_or_else(|| GymError::InvalidArgument(format!("env_index = {index}: allowed 0 to {}", self.slots.len() - 1)))?;
        Ok(slot.env.view())
    }

    /// Resets the envs in `mask` (all if empty); env i gets `seed + i`, or continues
    /// its own stream when `seed` is None.
    pub fn reset(&mut self, seed: Option<u64>, mask: &[bool]) -> Result<(Vec<f32>, Vec<StepInfo>), GymError> {
        if !mask.is_empty() && mask.len() != self.slots.len() {
            return Err(GymError::InvalidArgument(format!(
                "mask: expected {} booleans (one per env) or none, got {}",
                self.slots.len(),
                mask.len()
            )));
        }
        let mut obs = vec![0.0f32; self.slots.len() * self.obs_len];
        let mut infos = Vec::with_capacity(self.slots.len());
        for (i, slot) in self.slots.iter_mut().enumerate() {
            let selected = mask.is_empty() || mask[i];
            let info = if selected {
                match seed {
                    Some(s) => {
                        slot.base_seed = s.wrapping_add(i as u64);
                        slot.episode = 0;
                    }
                    None if slot.started => slot.episode += 1,
                    None => {}
                }
                slot.started = true;
                slot.pending_reset = false;
                slot.env.reset(episode_seed(slot.base_seed, slot.episode), slot.episode)
            } else {
                StepInfo { phase: EnvPhase::Entry, episode: slot.episode, ..Default::default() }
            };
            slot.env.observe(&mut obs[i * self.obs_len..(i + 1) * self.obs_len]);
            infos.push(info);
        }
        Ok((obs, infos))
    }

    /// Checks and, if the config says so, clips the packed actions.
    fn checked_actions(&self, actions: &[f32]) -> Result<Vec<f32>, GymError> {
        let want = self.slots.len() * self.act_len;
        if actions.len() != want {
            return Err(GymError::InvalidArgument(format!(
                "actions: expected {} envs x {} components = {want} floats, got {}",
                self.slots.len(),
                self.act_len,
                actions.len()
            )));
        }
        let names = self.cfg.actions.components();
        let mut out = actions.to_vec();
        for (k, a) in out.iter_mut().enumerate() {
            let (env, c) = (k / self.act_len, &names[k % self.act_len]);
            if !a.is_finite() {
                return Err(GymError::InvalidArgument(format!(
                    "actions[{k}] (env {env}, {}) = {a}: allowed a finite number in [-1, 1]",
                    c.name
                )));
            }
            if *a < -1.0 || *a > 1.0 {
                if self.cfg.clip_actions {
                    *a = a.clamp(-1.0, 1.0);
                } else {
                    return Err(GymError::InvalidArgument(format!(
                        "actions[{k}] (env {env}, {}) = {a}: allowed [-1, 1] (or set clip_actions)",
                        c.name
                    )));
                }
            }
        }
        Ok(out)
    }

    /// Steps every env once with its slice of `actions`.
    pub fn step(&mut self, actions: &[f32]) -> Result<BatchStep, GymError> {
        let actions = self.checked_actions(actions)?;
        for (i, slot) in self.slots.iter().enumerate() {
            if !slot.started {
                return Err(GymError::FailedPrecondition(format!("env {i} has not been reset: call Reset before Step")));
            }
            if self.cfg.autoreset == AutoresetMode::Disabled && slot.env.ended() {
                return Err(GymError::FailedPrecondition(format!(
                    "env {i} has ended and autoreset is disabled: reset it with Reset and a mask"
                )));
            }
        }
        let n = self.slots.len();
        let (obs_len, act_len, mode) = (self.obs_len, self.act_len, self.cfg.autoreset);
        let run = |slot: &mut Slot, action: &[f32]| step_slot(slot, action, obs_len, mode);
        // Envs are independent: large batches step on every core, in env order.
        let threads = if n >= PARALLEL_FROM { std::thread::available_parallelism().map_or(1, |t| t.get()).min(n) } else { 1 };
        let results: Vec<SlotOut> = if threads > 1 {
            let chunk = n.div_ceil(threads);
            std::thread::scope(|scope| {
                let mut parts = self.slots.chunks_mut(chunk).zip(actions.chunks(chunk * act_len));
                let first = parts.next().expect("a non-empty batch");
                let others: Vec<_> = parts
                    .map(|(slots, acts)| {
                        scope.spawn(move || slots.iter_mut().zip(acts.chunks(act_len)).map(|(s, a)| run(s, a)).collect::<Vec<_>>())
                    })
                    .collect();
                // The calling thread steps the first chunk itself.
                let mut all: Vec<SlotOut> = first.0.iter_mut().zip(first.1.chunks(act_len)).map(|(s, a)| run(s, a)).collect();
                for h in others {
                    all.extend(h.join().expect("env step thread"));
                }
                all
            })
        } else {
            self.slots.iter_mut().zip(actions.chunks(act_len)).map(|(s, a)| run(s, a)).collect()
        };
        let same_step = mode == AutoresetMode::SameStep;
        let mut out = BatchStep {
            observations: Vec::with_capacity(n * obs_len),
            rewards: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            infos: Vec::with_capacity(n),
            has_final: vec![false; n],
            final_observations: if same_step { vec![0.0; n * obs_len] } else { Vec::new() },
            final_infos: Vec::new(),
        };
        for (i, r) in results.into_iter().enumerate() {
            out.observations.extend_from_slice(&r.obs);
            out.rewards.push(r.reward);
            out.terminated.push(r.terminated);
            out.truncated.push(r.truncated);
            out.infos.push(r.info);
            if same_step {
                match r.last {
                    Some((obs, info)) => {
                        out.has_final[i] = true;
                        out.final_observations[i * obs_len..(i + 1) * obs_len].copy_from_slice(&obs);
                        out.final_infos.push(info);
                    }
                    None => out.final_infos.push(StepInfo::default()),
                }
            }
        }
        Ok(out)
    }
}
