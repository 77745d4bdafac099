//! A batch of N envs under one handle: packed actions in, packed observations out,
//! seeds `seed + i`, and Gymnasium's three autoreset modes.

use std::sync::Arc;

use loader_gym_plant::View;

use crate::gym::batch_step::{BatchStep, SlotOut};
use crate::gym::config::{AutoresetMode, GymConfig};
use crate::gym::env::Env;
use crate::gym::error::GymError;
use crate::gym::info::{EnvPhase, StepInfo};
use crate::gym::pool;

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

/// Batches at least this large step their envs on the step pool's threads.
/// Measured in-process, batches stepped 0.3 ms apart, 7 alternating rounds: the
/// pool gives 0.57x serial stepping at 8 envs, 0.88x at 16, 1.19x at 32 (1.00-1.61)
/// and 1.63x at 64.
const PARALLEL_STEP_FROM: usize = 32;

/// Batches at least this large reset their envs on the step pool's threads.
const PARALLEL_RESET_FROM: usize = 8;

/// Physics steps a call may integrate on an answering thread, over all its envs:
/// about 4 ms of the reduced plant (0.2 us a step: the R520S's ALC at 19,000x real
/// time on 4 ms steps). The default configs' steps of up to 31 envs (50 physics
/// steps each) and dig resets of one R520S env (bounded by the ALC's 30 s pose and
/// 20 s approach timeouts, 12,500 steps) stay inline; a legal but expensive config
/// (a 1 s control period on 0.5 ms steps, a 600 s pose timeout) goes to the pool.
const INLINE_PHYSICS_STEPS: f64 = 20_000.0;

/// The envs `env_ids` names among `n` (all, in order, when empty), checked: each in
/// range and at most once.
pub fn select_envs(n: usize, env_ids: &[u32]) -> Result<Vec<usize>, GymError> {
    if env_ids.is_empty() {
        return Ok((0..n).collect());
    }
    let mut seen = vec![false; n];
    env_ids
        .iter()
        .enumerate()
        .map(|(k, &id)| {
            let i = id as usize;
            if i >= n {
                return Err(GymError::invalid(&format!("env_ids[{k}]"), format!("env_ids[{k}] = {id}: allowed 0 to {}", n - 1)));
            }
            if std::mem::replace(&mut seen[i], true) {
                return Err(GymError::invalid(
                    &format!("env_ids[{k}]"),
                    format!("env_ids[{k}] = {id}: repeats an earlier entry; each env at most once"),
                ));
            }
            Ok(i)
        })
        .collect()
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
            .ok_or_else(|| GymError::invalid("env_index", format!("env_index = {index}: allowed 0 to {}", self.slots.len() - 1)))?;
        Ok(slot.env.view())
    }

    /// Resets the envs in `mask` (all if empty); env i gets `seed + i`, or continues
    /// its own stream when `seed` is None.
    pub fn reset(&mut self, seed: Option<u64>, mask: &[bool]) -> Result<(Vec<f32>, Vec<StepInfo>), GymError> {
        if !mask.is_empty() && mask.len() != self.slots.len() {
            return Err(GymError::invalid(
                "mask",
                format!("mask: expected {} booleans (one per env) or none, got {}", self.slots.len(), mask.len()),
            ));
        }
        let obs_len = self.obs_len;
        let reset_one = |(i, slot): &mut (usize, &mut Slot)| {
            let selected = mask.is_empty() || mask[*i];
            let info = if selected {
                match seed {
                    Some(s) => {
                        slot.base_seed = s.wrapping_add(*i as u64);
                        slot.episode = 0;
                    }
                    None if slot.started => slot.episode += 1,
                    None => {}
                }
                slot.started = true;
                slot.pending_reset = false;
                slot.env.reset(episode_seed(slot.base_seed, slot.episode), slot.episode)
            } else {
                // Not reset: a placeholder, with a baseline action so that the batch's
                // flat column holds one per env.
                StepInfo { phase: EnvPhase::Entry, episode: slot.episode, baseline_action: slot.env.baseline_now(), ..Default::default() }
            };
            let mut obs = vec![0.0f32; obs_len];
            slot.env.observe(&mut obs);
            (obs, info)
        };
        let pooled = self.resets_on_pool();
        let mut work: Vec<(usize, &mut Slot)> = self.slots.iter_mut().enumerate().collect();
        // A dig reset runs the ALC to entry (about a millisecond): several share the cores.
        let done: Vec<(Vec<f32>, StepInfo)> =
            if pooled { pool::map_each(&mut work, reset_one) } else { work.iter_mut().map(reset_one).collect() };
        let mut obs = Vec::with_capacity(done.len() * obs_len);
        let mut infos = Vec::with_capacity(done.len());
        for (o, info) in done {
            obs.extend_from_slice(&o);
            infos.push(info);
        }
        Ok((obs, infos))
    }

    /// The fewest envs that go to the step pool: `reduced` for the reduced pile; 2
    /// for a pile of rigid bodies, whose every env steps for a millisecond or more.
    /// Measured on 4 ST14 envs against serial stepping, 3 alternating runs: the rock
    /// pile's step 1.22-1.64x and its reset 1.31-1.75x; the multiscale pile's step
    /// 0.86-1.80x (median 1.0, the pool's placement on these VMs) and reset
    /// 1.05-1.26x.
    fn parallel_from(&self, reduced: usize) -> usize {
        if self.cfg.rocks() { 2 } else { reduced }
    }

    /// Whether a step of `envs` of this batch's envs runs on the step pool.
    pub fn steps_on_pool(&self, envs: usize) -> bool {
        envs >= self.parallel_from(PARALLEL_STEP_FROM)
    }

    /// Whether a reset of this batch runs on the step pool.
    pub fn resets_on_pool(&self) -> bool {
        self.slots.len() >= self.parallel_from(PARALLEL_RESET_FROM)
    }

    /// Whether a step of `envs` envs is too costly for an answering thread: on the
    /// step pool, on a pile with bodies, or past `INLINE_PHYSICS_STEPS` by its config.
    pub fn step_is_heavy(&self, envs: usize) -> bool {
        self.cfg.rocks() || self.steps_on_pool(envs) || envs as f64 * self.cfg.physics_steps_per_step() > INLINE_PHYSICS_STEPS
    }

    /// Whether a reset of this batch is too costly for an answering thread, by the
    /// same rule with the most physics a reset can take.
    pub fn reset_is_heavy(&self) -> bool {
        self.cfg.rocks() || self.resets_on_pool() || self.slots.len() as f64 * self.cfg.reset_physics_steps_bound() > INLINE_PHYSICS_STEPS
    }

    /// Checks and, if the config says so, clips the packed actions of the envs `ids`.
    fn checked_actions(&self, ids: &[usize], actions: &[f32]) -> Result<Vec<f32>, GymError> {
        let want = ids.len() * self.act_len;
        if actions.len() != want {
            return Err(GymError::invalid(
                "actions",
                format!("actions: expected {} envs x {} components = {want} floats, got {}", ids.len(), self.act_len, actions.len()),
            ));
        }
        let names = self.cfg.actions.components();
        let mut out = actions.to_vec();
        for (k, a) in out.iter_mut().enumerate() {
            let (env, c) = (ids[k / self.act_len], &names[k % self.act_len]);
            if !a.is_finite() {
                return Err(GymError::invalid(
                    &format!("actions[{k}]"),
                    format!("actions[{k}] (env {env}, {}) = {a}: allowed a finite number in [-1, 1]", c.name),
                ));
            }
            if *a < -1.0 || *a > 1.0 {
                if self.cfg.clip_actions {
                    *a = a.clamp(-1.0, 1.0);
                } else {
                    return Err(GymError::invalid(
                        &format!("actions[{k}]"),
                        format!("actions[{k}] (env {env}, {}) = {a}: allowed [-1, 1] (or set clip_actions)", c.name),
                    ));
                }
            }
        }
        Ok(out)
    }

    /// Steps every env once with its slice of `actions`.
    pub fn step(&mut self, actions: &[f32]) -> Result<BatchStep, GymError> {
        self.step_envs(&[], actions)
    }

    /// Steps the envs `env_ids` (all, in order, when empty) once each, with their
    /// slices of `actions` in that order; the result's arrays are in that order too.
    pub fn step_envs(&mut self, env_ids: &[u32], actions: &[f32]) -> Result<BatchStep, GymError> {
        let ids = select_envs(self.slots.len(), env_ids)?;
        let actions = self.checked_actions(&ids, actions)?;
        for &i in &ids {
            let slot = &self.slots[i];
            if !slot.started {
                return Err(GymError::FailedPrecondition(format!("env {i} has not been reset: call Reset before Step")));
            }
            if self.cfg.autoreset == AutoresetMode::Disabled && slot.env.ended() {
                return Err(GymError::FailedPrecondition(format!(
                    "env {i} has ended and autoreset is disabled: reset it with Reset and a mask"
                )));
            }
        }
        let m = ids.len();
        let (obs_len, act_len, mode) = (self.obs_len, self.act_len, self.cfg.autoreset);
        let pooled = self.steps_on_pool(m);
        let run = |slot: &mut Slot, action: &[f32]| step_slot(slot, action, obs_len, mode);
        // The selected slots in the request's order, each with its action's index.
        let mut slots: Vec<Option<&mut Slot>> = self.slots.iter_mut().map(Some).collect();
        let mut work: Vec<(usize, &mut Slot)> =
            ids.iter().enumerate().map(|(k, &i)| (k, slots[i].take().expect("select_envs names each env once"))).collect();
        let step_one = |(k, slot): &mut (usize, &mut Slot)| run(slot, &actions[*k * act_len..(*k + 1) * act_len]);
        // Envs are independent: large batches step on every core, in env order.
        let results: Vec<SlotOut> = if pooled { pool::map_each(&mut work, step_one) } else { work.iter_mut().map(step_one).collect() };
        Ok(BatchStep::collect(results, env_ids.to_vec(), obs_len, mode == AutoresetMode::SameStep))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gym::GymConfigInput;

    #[test]
    fn calls_go_off_the_answering_threads_by_the_physics_they_integrate() {
        let batch = |input: GymConfigInput, n: usize| EnvBatch::new(Arc::new(GymConfig::from_input(input).unwrap()), n);
        let r520s = || GymConfigInput { machine: "r520s".into(), ..Default::default() };
        // The defaults: one env's dig reset and a 31-env step stay inline.
        assert!(!batch(r520s(), 1).reset_is_heavy());
        assert!(!batch(r520s(), 31).step_is_heavy(31));
        assert!(batch(r520s(), 32).step_is_heavy(32), "the step pool's size");
        // #51 item 1: a legal but expensive 7-env config froze the answering threads.
        let expensive = || GymConfigInput {
            control_period_s: 1.0,
            overrides: crate::gym::Overrides { alc_pose_timeout_s: Some(600.0), physics_step_s: Some(0.0005), ..Default::default() },
            ..r520s()
        };
        let b = batch(expensive(), 16);
        let steps = (b.config().reset_physics_steps_bound(), b.config().physics_steps_per_step());
        assert!(steps.0 > 100_000.0 && steps.1 == 2000.0, "{steps:?}");
        assert!(batch(expensive(), 7).reset_is_heavy());
        assert!(batch(expensive(), 1).reset_is_heavy(), "even one env: up to {} physics steps", steps.0);
        assert!(b.step_is_heavy(16), "16 envs x 2,000 physics steps");
        assert!(!b.step_is_heavy(7), "7 envs x 2,000 physics steps (about 3 ms) stay inline");
        // A full-task reset integrates nothing.
        assert!(!batch(GymConfigInput { task: "full".into(), ..r520s() }, 7).reset_is_heavy());
    }

    #[test]
    fn a_batch_stepped_on_threads_or_in_parts_gives_the_same_envs() {
        let cfg = Arc::new(
            GymConfig::from_input(GymConfigInput {
                machine: "st14".into(),
                autoreset: Some(AutoresetMode::SameStep),
                ..Default::default()
            })
            .unwrap(),
        );
        let n = PARALLEL_STEP_FROM + 6;
        let (mut whole, mut parts) = (EnvBatch::new(cfg.clone(), n), EnvBatch::new(cfg, n));
        whole.reset(Some(4), &[]).unwrap();
        parts.reset(Some(4), &[]).unwrap();
        // The parts go in reverse env order, each under the threaded size.
        let (back, front): (Vec<u32>, Vec<u32>) = ((n as u32 / 2..n as u32).rev().collect(), (0..n as u32 / 2).rev().collect());
        for t in 0..20 {
            let act = |e: u32| ((t as f32) * 0.3 + e as f32).sin();
            let all = whole.step(&(0..n as u32).map(act).collect::<Vec<_>>()).unwrap();
            for ids in [&back, &front] {
                let some = parts.step_envs(ids, &ids.iter().map(|&e| act(e)).collect::<Vec<_>>()).unwrap();
                assert_eq!(&some.env_ids, ids);
                let k = whole.observation_len();
                for (j, &e) in ids.iter().enumerate() {
                    let e = e as usize;
                    assert_eq!(some.observations[j * k..(j + 1) * k], all.observations[e * k..(e + 1) * k], "step {t} env {e}");
                    assert_eq!(
                        (some.rewards[j], some.terminated[j], some.infos[j].time_s),
                        (all.rewards[e], all.terminated[e], all.infos[e].time_s)
                    );
                }
            }
        }
        let e = parts.step_envs(&[3, 3], &[0.0, 0.0]).unwrap_err().to_string();
        assert!(e.contains("env_ids[1] = 3: repeats"), "{e}");
        let e = parts.step_envs(&[n as u32], &[0.0]).unwrap_err().to_string();
        assert!(e.contains(&format!("env_ids[0] = {n}: allowed 0 to {}", n - 1)), "{e}");
        let e = parts.step_envs(&[1, 2], &[0.0]).unwrap_err().to_string();
        assert!(e.contains("expected 2 envs x 1 components = 2 floats, got 1"), "{e}");
    }

    #[test]
    fn a_batch_reset_on_the_pool_gives_each_env_what_it_gets_alone() {
        let cfg = Arc::new(GymConfig::from_input(GymConfigInput { machine: "st14".into(), ..Default::default() }).unwrap());
        let n = PARALLEL_RESET_FROM + 4;
        let mut batch = EnvBatch::new(cfg.clone(), n);
        let (obs, infos) = batch.reset(Some(20), &[]).unwrap();
        let k = batch.observation_len();
        for i in 0..n {
            let (alone_obs, alone) = EnvBatch::new(cfg.clone(), 1).reset(Some(20 + i as u64), &[]).unwrap();
            assert_eq!(obs[i * k..(i + 1) * k], alone_obs[..], "env {i}");
            assert_eq!(infos[i], alone[0], "env {i}");
        }
        // A masked reset leaves the others' observations and counts as they were.
        let mask: Vec<bool> = (0..n).map(|i| i % 3 == 0).collect();
        let (again, infos) = batch.reset(None, &mask).unwrap();
        for i in 0..n {
            assert_eq!(infos[i].episode, u32::from(mask[i]), "env {i}");
            assert_eq!(infos[i].baseline_action.len(), batch.act_len, "env {i}: one baseline action per env, reset or not");
            if !mask[i] {
                assert_eq!(again[i * k..(i + 1) * k], obs[i * k..(i + 1) * k], "env {i} not reset");
            }
        }
    }
}
