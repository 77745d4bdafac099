//! One environment: a `Simulator` of the plant and the ALC that drives the phases
//! the agent does not, the baseline whose command goes into the info, and the
//! reward. In the `dig` task the ALC's own phases and dig recorder are the episode's;
//! in the `full` task the agent drives everything and a `DigDetector` judges entry
//! and breakout from the readings as the ALC would, into a recorder of its own.

use std::sync::Arc;

use loader_gym_controllers::{Alc, AlcState, Cause, Failure, Outcome, Phase, Policy, work_unit};
use loader_gym_episode::{DigDetector, DigRecorder, Simulator};
use loader_gym_plant::{Command, View};

use crate::gym::config::GymConfig;
use crate::gym::info::{EnvPhase, StepInfo};
use crate::gym::observation::OBSERVATIONS;
use crate::gym::observation::Scales;
use crate::gym::task::Task;

/// One env.
///
/// # Description
/// A hydraulic wheel loader (R520S or ST14) digs a fragmented rock pile. In the
/// `dig` task the built-in ALC (`case2` on the R520S, `case3` on the ST14) runs
/// entry, breakout and weighing and the agent sets the bucket (optionally the boom)
/// while digging; in the `full` task the agent does everything.
///
/// # Action Space
/// `dig`: `[bucket]` or `[boom, bucket]` in [-1, 1]. `full`: `[boom, bucket,
/// throttle, brake, gear]` in [-1, 1] (throttle and brake mapped to [0, 1]; gear
/// below -1/3 reverse, above 1/3 first, else neutral). See `ActionLayout`.
///
/// # Observation Space
/// The machine's sensor readings, time and time since entry (the `OBSERVATIONS`
/// table), float32, clipped into the stated bounds.
///
/// # Reward
/// `-time_weight * dt - work_weight * dWd / unit` per step (unit: kJ on the R520S,
/// MJ of vehicle units on the ST14), `+payload_weight * Md [t]` on a weighed load,
/// `-failure_penalty` on a failed dig; components in `StepInfo`. With
/// `payload_reward_as_captured` the payload reward is paid as the true mass in the
/// bucket grows (`payload_weight` x its change [t] per step) and settled at the end,
/// so that every episode's return is unchanged (potential-based shaping).
///
/// # Starting State
/// The machine at a distance from the toe drawn from the configured range; pile,
/// floor, spill, sensor offsets and the rest of the plant's variability (each source
/// a configurable range, `nominal` for none) from the episode seed; `dig` starts at
/// entry.
///
/// # Episode End
/// Terminated when a load is weighed or the dig fails (its mechanism in the info's
/// `failure`); truncated at the time limit.
///
/// # Arguments
/// `GymConfigInput` (the proto's `EnvConfig`).
///
/// # Version History
/// An env follows one revision of the revision table (`revision`, the one home for
/// what each revision means; 0 asks for the latest); `docs/revisions.md` renders it.
pub struct Env {
    cfg: Arc<GymConfig>,
    sim: Simulator<Alc>,
    baseline: Alc,
    baseline_state: AlcState,
    /// Full task: entry and breakout judged from the readings, and the agent's dig.
    watch: Option<(DigDetector, DigRecorder)>,
    low: Vec<f64>,
    high: Vec<f64>,
    weighed: Option<f64>,
    /// Payload reward paid so far as material was captured, and the true mass in the
    /// bucket it was paid up to [kg] (`payload_reward_as_captured`).
    paid: f64,
    paid_up_to_kg: f64,
    /// How the episode ended early, when it did (a failure and its mechanism, or
    /// weighing out of time).
    failure: Option<(Outcome, Option<Cause>)>,
    ended: bool,
    episode: u32,
}

/// What one step of one env produced.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvStep {
    /// Reward.
    pub reward: f64,
    /// The episode ended by the task's rules.
    pub terminated: bool,
    /// The episode hit its time limit.
    pub truncated: bool,
    /// Info.
    pub info: StepInfo,
}

impl Env {
    /// A new env (reset it before use).
    pub fn new(cfg: Arc<GymConfig>) -> Self {
        let sim = Simulator::new(cfg.plant.clone(), Alc::new(cfg.driver.clone()), cfg.control_period_s, 0).expect("validated parameters");
        let scales = Scales::of(&cfg.plant.machine, cfg.time_limit_s);
        let (low, high) = cfg
            .observations
            .iter()
            .map(|&i| {
                let c = OBSERVATIONS[i].component(&scales);
                (c.low, c.high)
            })
            .unzip();
        let baseline = Alc::new(cfg.baseline.clone());
        Env {
            baseline_state: baseline.initial_state(),
            baseline,
            sim,
            watch: None,
            low,
            high,
            weighed: None,
            paid: 0.0,
            paid_up_to_kg: 0.0,
            failure: None,
            ended: false,
            episode: 0,
            cfg,
        }
    }

    fn dig(&self) -> &DigRecorder {
        match &self.watch {
            Some((_, recorder)) => recorder,
            None => self.sim.recorder(),
        }
    }

    /// Starts an episode from `seed`; returns its info. The dig task runs the ALC to
    /// entry first.
    pub fn reset(&mut self, seed: u64, episode: u32) -> StepInfo {
        let cfg = self.cfg.clone();
        // Domain randomisation, each from its own stream of the episode seed.
        let (initial, variation) = cfg.randomisation.draw(seed, &cfg.plant.initial);
        self.sim.reset_varied(seed, &initial, &variation);
        // A baseline's own draws (the operator's) under the plant's math.
        let _math = cfg.plant.math.select();
        self.baseline_state = self.baseline.reset(seed);
        self.watch = match cfg.task {
            Task::Dig => None,
            Task::Full => Some((DigDetector::new(cfg.driver.entry_force, cfg.driver.breakout_extension_m), DigRecorder::default())),
        };
        self.weighed = None;
        self.failure = None;
        self.ended = false;
        self.episode = episode;
        self.paid = 0.0;
        self.paid_up_to_kg = 0.0;
        if cfg.task == Task::Dig {
            // The ALC's entry pose and approach, until it starts digging.
            while self.sim.time() < cfg.time_limit_s {
                let cmd = self.sim.act();
                let r = *self.sim.readings();
                self.baseline.act(&mut self.baseline_state, &r);
                if self.sim.phase().is_digging() {
                    break;
                }
                if let Some(f) = self.sim.failure() {
                    self.failure = Some((Outcome::Failed(f), Some(self.sim.cause(f))));
                    break;
                }
                if self.sim.step(&cmd).is_err() {
                    self.failure = Some((Outcome::Failed(Failure::PlantEnded), Some(Cause::PlantEnded)));
                    break;
                }
            }
        }
        // Captured material is paid for from the agent's first step on.
        self.paid_up_to_kg = self.sim.truth().payload_kg;
        let mut info = self.info(0.0, 0.0, 0.0, 0.0);
        info.baseline_action = self.baseline_now();
        info
    }

    /// What the baseline would command now, as an action, without advancing its state.
    pub(crate) fn baseline_now(&self) -> Vec<f32> {
        let r = *self.sim.readings();
        self.cfg.actions.encode(&self.baseline.act(&mut self.baseline_state.clone(), &r))
    }

    /// The current observation, clipped into the space's bounds (and mapped onto
    /// [-1, 1] when scaled), into `out`.
    pub fn observe(&self, out: &mut [f32]) {
        let r = self.sim.readings();
        let since = self.dig().entry_time().map_or(0.0, |t| (r.time_s - t).max(0.0));
        for (k, &i) in self.cfg.observations.iter().enumerate() {
            let x = (OBSERVATIONS[i].read)(r, since).clamp(self.low[k], self.high[k]);
            out[k] = if self.cfg.scaled_observations {
                (2.0 * (x - self.low[k]) / (self.high[k] - self.low[k]) - 1.0).clamp(-1.0, 1.0) as f32
            } else {
                x as f32
            };
        }
    }

    /// The plant as a picture needs it.
    pub fn view(&self) -> View {
        self.sim.plant().view()
    }

    /// The payload reward as captured: the weighted change of the true mass in the
    /// bucket since the last step, and at the episode's end the return of what was
    /// paid (the end's own payload reward, if any, is added by the caller), so the
    /// episode's payload reward in all is the same as without it.
    fn payload_progress(&mut self, weight: f64, ended: bool) -> f64 {
        if ended {
            return -std::mem::take(&mut self.paid);
        }
        let now = self.sim.truth().payload_kg;
        let r = weight * (now - self.paid_up_to_kg) / 1000.0;
        self.paid_up_to_kg = now;
        self.paid += r;
        r
    }

    /// True once the episode has ended.
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// The episode counter.
    pub fn episode(&self) -> u32 {
        self.episode
    }

    fn phase(&self) -> EnvPhase {
        let dig = self.dig();
        if self.failure.is_some() {
            EnvPhase::Failed
        } else if self.weighed.is_some() {
            EnvPhase::Done
        } else if dig.breakout_time().is_some() {
            EnvPhase::Breakout
        } else if dig.entry_time().is_some() {
            EnvPhase::Dig
        } else {
            EnvPhase::Entry
        }
    }

    fn info(&self, r_time: f64, r_work: f64, r_payload: f64, r_failure: f64) -> StepInfo {
        let ended = self.ended || self.failure.is_some() || self.weighed.is_some();
        let dig = self.dig();
        let reached = dig.breakout_time().is_some();
        StepInfo {
            phase: self.phase(),
            failure: self.failure.map(|(o, c)| c.map_or(o.to_string(), |c| format!("{o} ({c})"))).unwrap_or_default(),
            dig_time_s: if ended { dig.entry_time().zip(dig.breakout_time()).map(|(a, b)| b - a) } else { None },
            dig_work: if ended && reached { Some(dig.work()) } else { None },
            payload_weighed_kg: self.weighed,
            payload_true_kg: self.sim.truth().payload_kg,
            baseline_action: Vec::new(),
            reward_time: r_time,
            reward_work: r_work,
            reward_payload: r_payload,
            reward_failure: r_failure,
            time_s: self.sim.time(),
            episode: self.episode,
            dig_work_true_j: if ended { dig.true_work() } else { None },
            wheel_slip_fraction: if ended { dig.wheel_slip_fraction() } else { None },
        }
    }

    /// One control period with `action` (already validated and clipped).
    pub fn step(&mut self, action: &[f32]) -> EnvStep {
        let cfg = self.cfg.clone();
        let w = cfg.reward;
        if self.failure.is_some() {
            // The dig failed before the agent could act (e.g. at entry). The info still
            // carries a baseline action: a batch's column holds one per env.
            self.ended = true;
            let mut info = self.info(0.0, 0.0, 0.0, -w.failure);
            info.baseline_action = self.baseline_now();
            return EnvStep { reward: -w.failure, terminated: true, truncated: false, info };
        }
        let driver_cmd = self.sim.act();
        let r = *self.sim.readings();
        let baseline_cmd = self.baseline.act(&mut self.baseline_state, &r);
        let driver_phase = self.sim.phase();
        let digging = match cfg.task {
            Task::Dig => driver_phase.is_digging(),
            Task::Full => true,
        };
        let cmd = if digging { cfg.actions.decode(action, driver_cmd) } else { driver_cmd };
        let mut stepped = self.sim.step(&cmd).is_ok();
        // The dig's bookkeeping on the new readings: the ALC's own (dig task) or the
        // detector's (full task).
        let increment = if !stepped {
            None
        } else if let Some((detector, recorder)) = &mut self.watch {
            let r = *self.sim.readings();
            recorder.record(detector.observe(&r), &r, self.sim.truth(), false)
        } else {
            self.sim.act();
            self.sim.work_increment()
        };
        let r_work = increment.map_or(0.0, |dw| -w.work * dw / work_unit(cfg.plant.machine.sensors.force_scale).0);
        let r_time = -w.time * cfg.control_period_s;
        // After breakout the ALC finishes the cycle: weighing pose, settle, weigh; a
        // failure the ALC saw on the new readings ends the episode now.
        let broke_out = self.dig().breakout_time().is_some();
        let finished = match cfg.task {
            Task::Dig => broke_out || self.sim.phase().is_terminal(),
            Task::Full => {
                let boom = self.sim.readings().boom_extension_m;
                broke_out && boom >= cfg.driver.weigh_pose.boom_extension_m - cfg.driver.pose_control.tolerance_m
            }
        };
        if finished && stepped {
            stepped = self.finish_cycle();
        }
        if !stepped && self.failure.is_none() {
            self.failure = Some((Outcome::Failed(Failure::PlantEnded), Some(Cause::PlantEnded)));
        }
        let mut r_payload = 0.0;
        let mut r_failure = 0.0;
        let terminated = self.weighed.is_some() || self.failure.is_some();
        if let Some(m) = self.weighed {
            r_payload = w.payload * m / 1000.0;
        }
        if self.failure.is_some() {
            r_failure = -w.failure;
        }
        let truncated = !terminated && self.sim.time() >= cfg.time_limit_s;
        if cfg.payload_reward_as_captured {
            r_payload += self.payload_progress(w.payload, terminated || truncated);
        }
        self.ended = terminated || truncated;
        let mut info = self.info(r_time, r_work, r_payload, r_failure);
        info.baseline_action = cfg.actions.encode(&baseline_cmd);
        EnvStep { reward: r_time + r_work + r_payload + r_failure, terminated, truncated, info }
    }

    /// Runs the weighing to the end inside one step; false if the plant ended.
    fn finish_cycle(&mut self) -> bool {
        let cfg = self.cfg.clone();
        match cfg.task {
            Task::Dig => {
                while self.sim.time() < cfg.time_limit_s + 60.0 {
                    let cmd = self.sim.act();
                    match self.sim.phase() {
                        Phase::Done => {
                            self.weighed = self.sim.weighed_payload();
                            return true;
                        }
                        Phase::Failed => {
                            self.failure = self.sim.failure().map(|f| (Outcome::Failed(f), Some(self.sim.cause(f))));
                            return true;
                        }
                        _ => {}
                    }
                    if self.sim.step(&cmd).is_err() {
                        return false;
                    }
                }
                self.failure = Some((Outcome::TimeLimit, Some(Cause::Timeout)));
                true
            }
            Task::Full => {
                // The agent holds the machine at the weighing height: settle, then
                // average the payload estimate.
                let hold = Command { throttle: 1.0, brake: 1.0, ..Default::default() };
                if self.sim.hold(&hold, cfg.driver.settle_s).is_err() {
                    return false;
                }
                let (mut sum, mut n) = (0.0, 0);
                let t_end = self.sim.time() + cfg.driver.weigh_s;
                while self.sim.time() < t_end {
                    if self.sim.hold(&hold, cfg.control_period_s).is_err() {
                        return false;
                    }
                    sum += self.sim.readings().payload_estimate_kg;
                    n += 1;
                }
                self.weighed = Some(sum / n.max(1) as f64);
                true
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gym::{EnvPhase, GymConfigInput};

    #[test]
    fn a_dig_failed_before_the_agent_acts_still_reports_a_baseline_action() {
        // ST14 seed 27 at revision 1: the ALC spills before entry, so the episode
        // has failed when the agent's first step comes.
        let cfg = Arc::new(GymConfig::from_input(GymConfigInput { machine: "st14".into(), revision: 1, ..Default::default() }).unwrap());
        let act_len = cfg.actions.size();
        let mut env = Env::new(cfg);
        let info = env.reset(27, 0);
        assert_eq!(info.phase, EnvPhase::Failed, "seed 27 should fail at entry: {}", info.failure);
        assert_eq!(info.baseline_action.len(), act_len);
        let s = env.step(&vec![0.5; act_len]);
        assert!(s.terminated);
        assert_eq!(s.info.baseline_action.len(), act_len, "one baseline action per env, failed or not");
    }
}
