//! One environment: a plant, the ALC that drives the phases the agent does not, the
//! baseline whose command goes into the info, and the episode's bookkeeping.

use std::sync::Arc;

use loader_gym_controllers::{Alc, AlcState, Phase, Policy, WorkSample, dig_work, work_unit};
use loader_gym_plant::{Command, Gear, InitialParams, PileVariation, Plant, Readings, Rng};

use crate::gym::batch::StepInfo;
use crate::gym::config::{GymConfig, Task};
use crate::gym::spec::{observation_components, observation_value};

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

/// One env.
pub struct Env {
    cfg: Arc<GymConfig>,
    plant: Plant,
    driver: Alc,
    driver_state: AlcState,
    baseline: Alc,
    baseline_state: AlcState,
    low: Vec<f64>,
    high: Vec<f64>,
    entry_time: Option<f64>,
    breakout_time: Option<f64>,
    last_sample: Option<WorkSample>,
    work: f64,
    weighed: Option<f64>,
    failure: Option<String>,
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

fn sample(r: &Readings) -> WorkSample {
    WorkSample {
        hoist_force: r.boom_force,
        curl_force: r.bucket_force,
        hoist_extension: r.boom_extension_m,
        curl_extension: r.bucket_extension_m,
    }
}

impl Env {
    /// A new env (reset it before use).
    pub fn new(cfg: Arc<GymConfig>) -> Self {
        let plant = Plant::from_shared(cfg.plant.clone(), 0).expect("validated parameters");
        let comps = observation_components(&cfg.plant.machine, cfg.time_limit_s);
        let (low, high) = cfg.observations.iter().map(|&i| (comps[i].low, comps[i].high)).unzip();
        let driver = Alc::new(cfg.driver.clone());
        let baseline = Alc::new(cfg.baseline.clone());
        Env {
            driver_state: driver.initial_state(),
            baseline_state: baseline.initial_state(),
            driver,
            baseline,
            plant,
            low,
            high,
            entry_time: None,
            breakout_time: None,
            last_sample: None,
            work: 0.0,
            weighed: None,
            failure: None,
            ended: false,
            episode: 0,
            cfg,
        }
    }

    /// Starts an episode from `seed`; returns its info. The dig task runs the ALC to
    /// entry first.
    pub fn reset(&mut self, seed: u64, episode: u32) -> StepInfo {
        let cfg = self.cfg.clone();
        // Domain randomisation, each from its own stream of the episode seed.
        let draw = |(lo, hi): (f64, f64), label: u64| if hi > lo { Rng::stream(seed, label).range(lo, hi) } else { lo };
        let initial = InitialParams { lip_to_toe_m: draw(cfg.lip_to_toe_range_m, 0x5717), ..cfg.plant.initial.clone() };
        let variation = PileVariation {
            resistance_scale: draw(cfg.resistance_scale_range, 0x5718),
            density_scale: draw(cfg.density_scale_range, 0x5719),
        };
        self.plant.reset_varied(seed, &initial, &variation);
        self.driver_state = self.driver.initial_state();
        self.baseline_state = self.baseline.initial_state();
        self.entry_time = None;
        self.breakout_time = None;
        self.last_sample = None;
        self.work = 0.0;
        self.weighed = None;
        self.failure = None;
        self.ended = false;
        self.episode = episode;
        if cfg.task == Task::Dig {
            // The ALC's entry pose and approach, until it starts digging.
            while self.plant.time() < cfg.time_limit_s {
                let r = *self.plant.readings();
                let cmd = self.driver.act(&mut self.driver_state, &r);
                self.baseline.act(&mut self.baseline_state, &r);
                if self.driver.phase(&self.driver_state).is_digging() {
                    self.entry_time = Some(r.time_s);
                    self.last_sample = Some(sample(&r));
                    break;
                }
                if let Some(f) = self.driver.failure(&self.driver_state) {
                    self.failure = Some(f.to_string());
                    break;
                }
                if self.plant.step(&cmd, cfg.control_period_s).is_err() {
                    self.failure = Some("plant ended the episode".into());
                    break;
                }
            }
        }
        // What the baseline would command now, without advancing its state.
        let r = *self.plant.readings();
        let cmd = self.baseline.act(&mut self.baseline_state.clone(), &r);
        let mut info = self.info(0.0, 0.0, 0.0, 0.0);
        info.baseline_action = self.baseline_action(&cmd);
        info
    }

    /// The current observation, clipped into the space's bounds, into `out`.
    pub fn observe(&self, out: &mut [f32]) {
        let r = self.plant.readings();
        let since = self.entry_time.map_or(0.0, |t| (r.time_s - t).max(0.0));
        for (k, &i) in self.cfg.observations.iter().enumerate() {
            out[k] = observation_value(i, r, since).clamp(self.low[k], self.high[k]) as f32;
        }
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
        if self.failure.is_some() {
            EnvPhase::Failed
        } else if self.weighed.is_some() {
            EnvPhase::Done
        } else if self.breakout_time.is_some() {
            EnvPhase::Breakout
        } else if self.entry_time.is_some() {
            EnvPhase::Dig
        } else {
            EnvPhase::Entry
        }
    }

    fn info(&self, r_time: f64, r_work: f64, r_payload: f64, r_failure: f64) -> StepInfo {
        let ended = self.ended || self.failure.is_some() || self.weighed.is_some();
        let reached = self.breakout_time.is_some();
        StepInfo {
            phase: self.phase(),
            failure: self.failure.clone().unwrap_or_default(),
            dig_time_s: if ended { self.entry_time.zip(self.breakout_time).map(|(a, b)| b - a) } else { None },
            dig_work: if ended && reached { Some(self.work) } else { None },
            payload_weighed_kg: self.weighed,
            payload_true_kg: self.plant.truth().payload_kg,
            baseline_action: Vec::new(),
            reward_time: r_time,
            reward_work: r_work,
            reward_payload: r_payload,
            reward_failure: r_failure,
            time_s: self.plant.time(),
            episode: self.episode,
        }
    }

    fn baseline_action(&self, cmd: &Command) -> Vec<f32> {
        match self.cfg.task {
            Task::Dig if self.cfg.agent_commands_boom => vec![cmd.boom as f32, cmd.bucket as f32],
            Task::Dig => vec![cmd.bucket as f32],
            Task::Full => {
                let gear = match cmd.gear {
                    Gear::Reverse => -1.0,
                    Gear::Neutral => 0.0,
                    Gear::Forward(_) => 1.0,
                };
                vec![cmd.boom as f32, cmd.bucket as f32, (2.0 * cmd.throttle - 1.0) as f32, (2.0 * cmd.brake - 1.0) as f32, gear]
            }
        }
    }

    fn agent_command(&self, driver: Command, a: &[f32]) -> Command {
        let a: Vec<f64> = a.iter().map(|&x| x as f64).collect();
        match self.cfg.task {
            Task::Dig if self.cfg.agent_commands_boom => Command { boom: a[0], bucket: a[1], ..driver },
            Task::Dig => Command { bucket: a[0], ..driver },
            Task::Full => Command {
                boom: a[0],
                bucket: a[1],
                throttle: 0.5 * (a[2] + 1.0),
                brake: 0.5 * (a[3] + 1.0),
                gear: if a[4] < -1.0 / 3.0 {
                    Gear::Reverse
                } else if a[4] > 1.0 / 3.0 {
                    Gear::Forward(1)
                } else {
                    Gear::Neutral
                },
            },
        }
    }

    /// One control period with `action` (already validated and clipped).
    pub fn step(&mut self, action: &[f32]) -> EnvStep {
        let cfg = self.cfg.clone();
        let w = cfg.reward;
        let dt = cfg.control_period_s;
        if self.failure.is_some() {
            // The dig failed before the agent could act (e.g. at entry).
            self.ended = true;
            return EnvStep { reward: -w.failure, terminated: true, truncated: false, info: self.info(0.0, 0.0, 0.0, -w.failure) };
        }
        let r = *self.plant.readings();
        let driver_cmd = self.driver.act(&mut self.driver_state, &r);
        let baseline_cmd = self.baseline.act(&mut self.baseline_state, &r);
        let digging = match cfg.task {
            Task::Dig => self.driver.phase(&self.driver_state).is_digging(),
            Task::Full => true,
        };
        let cmd = if digging { self.agent_command(driver_cmd, action) } else { driver_cmd };
        let mut stepped = self.plant.step(&cmd, dt).is_ok();
        let r = *self.plant.readings();
        // Work and entry/breakout bookkeeping.
        match cfg.task {
            Task::Dig => {
                if self.breakout_time.is_none() && r.bucket_extension_m >= cfg.driver.breakout_extension_m {
                    self.breakout_time = Some(r.time_s);
                }
            }
            Task::Full => {
                if self.entry_time.is_none() && r.boom_force > cfg.driver.entry_force {
                    self.entry_time = Some(r.time_s);
                    self.last_sample = Some(sample(&r));
                }
                if self.entry_time.is_some() && self.breakout_time.is_none() && r.bucket_extension_m >= cfg.driver.breakout_extension_m {
                    self.breakout_time = Some(r.time_s);
                }
            }
        }
        let mut r_work = 0.0;
        if self.entry_time.is_some() && (self.breakout_time.is_none() || self.breakout_time == Some(r.time_s)) {
            if let Some(prev) = self.last_sample {
                let dw = dig_work(&[prev, sample(&r)]);
                self.work += dw;
                r_work = -w.work * dw / work_unit(cfg.plant.machine.sensors.force_scale).0;
            }
            self.last_sample = Some(sample(&r));
        }
        let r_time = -w.time * dt;
        // After breakout the ALC finishes the cycle: weighing pose, settle, weigh.
        let finished = match cfg.task {
            Task::Dig => self.breakout_time.is_some() || self.driver.phase(&self.driver_state).is_terminal(),
            Task::Full => {
                self.breakout_time.is_some()
                    && r.boom_extension_m >= cfg.driver.weigh_pose.boom_extension_m - cfg.driver.pose_control.tolerance_m
            }
        };
        if finished && stepped {
            stepped = self.finish_cycle();
        }
        if !stepped && self.failure.is_none() {
            self.failure = Some("plant ended the episode".into());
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
        let truncated = !terminated && self.plant.time() >= cfg.time_limit_s;
        self.ended = terminated || truncated;
        let mut info = self.info(r_time, r_work, r_payload, r_failure);
        info.baseline_action = self.baseline_action(&baseline_cmd);
        EnvStep { reward: r_time + r_work + r_payload + r_failure, terminated, truncated, info }
    }

    /// Runs the weighing to the end inside one step; false if the plant ended.
    fn finish_cycle(&mut self) -> bool {
        let cfg = self.cfg.clone();
        match cfg.task {
            Task::Dig => {
                while self.plant.time() < cfg.time_limit_s + 60.0 {
                    let r = *self.plant.readings();
                    let cmd = self.driver.act(&mut self.driver_state, &r);
                    match self.driver.phase(&self.driver_state) {
                        Phase::Done => {
                            self.weighed = self.driver.weighed_payload(&self.driver_state);
                            return true;
                        }
                        Phase::Failed => {
                            self.failure = self.driver.failure(&self.driver_state).map(|f| f.to_string());
                            return true;
                        }
                        _ => {}
                    }
                    if self.plant.step(&cmd, cfg.control_period_s).is_err() {
                        return false;
                    }
                }
                self.failure = Some("weighing did not finish".into());
                true
            }
            Task::Full => {
                // Hold still, settle, then average the payload estimate.
                let hold = Command { throttle: 1.0, brake: 1.0, ..Default::default() };
                if self.plant.step(&hold, cfg.driver.settle_s).is_err() {
                    return false;
                }
                let (mut sum, mut n) = (0.0, 0);
                let t_end = self.plant.time() + cfg.driver.weigh_s;
                while self.plant.time() < t_end {
                    if self.plant.step(&hold, cfg.control_period_s).is_err() {
                        return false;
                    }
                    sum += self.plant.readings().payload_estimate_kg;
                    n += 1;
                }
                self.weighed = Some(sum / n.max(1) as f64);
                true
            }
        }
    }
}
