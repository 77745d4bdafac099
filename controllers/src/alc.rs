//! The autonomous loading controller (ALC) of the field study: a finite-state
//! machine of entry, digging (with stuck handling) and breakout/weighing, whose dig
//! phase runs a `DigLaw` (an admittance law, or a baseline).
//!
//! Entry: P-control of boom and bucket to the entry pose (bucket level, scraping the
//! floor) with the machine braked; then drive straight in until the sensed boom force
//! crosses the entry threshold. Digging: keep driving; the dig law sets the bucket;
//! the boom is held so its force measures the dig reaction. Stuck handling: when the
//! bucket extension rate over a window falls below a tolerance, shift to neutral,
//! wait, shift to forward, count; after `max_loops`, dig on regardless. Breakout: the
//! bucket extension reaches the breakout extension; P-control to the weighing pose,
//! wait for steady state, average the payload estimate.

use loader_gym_plant::{Command, Gear, Readings};

use crate::alc_params::{AlcParams, Pose};
use crate::dig_law::DigLawState;
use crate::policy::{Failure, Phase, Policy};

/// Everything about an ALC that evolves during a cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct AlcState {
    phase: Phase,
    phase_start: f64,
    last_time: Option<f64>,
    law: DigLawState,
    entry_time: Option<f64>,
    breakout_time: Option<f64>,
    rate_ref: (f64, f64),
    progress_ref: (f64, f64),
    stuck_loops: u32,
    weigh_sum: f64,
    weigh_n: u32,
    weighed: Option<f64>,
    failure: Option<Failure>,
    bucket_command: f64,
    at_pose_steps: u32,
}

impl AlcState {
    /// Time of entry (boom force crossed the threshold) [s].
    pub fn entry_time(&self) -> Option<f64> {
        self.entry_time
    }

    /// Time of breakout [s].
    pub fn breakout_time(&self) -> Option<f64> {
        self.breakout_time
    }

    /// Stuck-handling loops so far.
    pub fn stuck_loops(&self) -> u32 {
        self.stuck_loops
    }
}

/// The ALC policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Alc {
    params: AlcParams,
}

impl Alc {
    /// An ALC with these parameters.
    pub fn new(params: AlcParams) -> Self {
        Alc { params }
    }

    /// The parameters.
    pub fn params(&self) -> &AlcParams {
        &self.params
    }

    fn enter(&self, s: &mut AlcState, phase: Phase, t: f64) {
        s.phase = phase;
        s.phase_start = t;
        s.at_pose_steps = 0;
    }

    fn fail(&self, s: &mut AlcState, failure: Failure, t: f64) {
        s.failure = Some(failure);
        self.enter(s, Phase::Failed, t);
    }

    /// Pose control; the pose counts as reached after three control steps in a row
    /// within tolerance, so the spools have closed and the cylinders have stopped.
    fn to_pose(&self, s: &mut AlcState, pose: &Pose, r: &Readings) -> (f64, f64, bool) {
        let pc = &self.params.pose_control;
        let boom = pc.command(pose.boom_extension_m, r.boom_extension_m);
        let bucket = pc.command(pose.bucket_extension_m, r.bucket_extension_m);
        let at = pc.at(pose.boom_extension_m, r.boom_extension_m) && pc.at(pose.bucket_extension_m, r.bucket_extension_m);
        s.at_pose_steps = if at { s.at_pose_steps + 1 } else { 0 };
        (boom, bucket, s.at_pose_steps >= 3)
    }
}

impl Policy for Alc {
    type State = AlcState;

    fn initial_state(&self) -> AlcState {
        AlcState {
            phase: Phase::EntryPose,
            phase_start: 0.0,
            last_time: None,
            law: DigLawState::default(),
            entry_time: None,
            breakout_time: None,
            rate_ref: (0.0, 0.0),
            progress_ref: (0.0, 0.0),
            stuck_loops: 0,
            weigh_sum: 0.0,
            weigh_n: 0,
            weighed: None,
            failure: None,
            bucket_command: 0.0,
            at_pose_steps: 0,
        }
    }

    fn act(&self, s: &mut AlcState, r: &Readings) -> Command {
        let p = &self.params;
        let t = r.time_s;
        let dt = s.last_time.map_or(p.control_period_s, |t0| (t - t0).max(0.0));
        s.last_time = Some(t);
        let held = Command { throttle: p.throttle, brake: 1.0, gear: Gear::Neutral, ..Default::default() };
        let drive = Command { throttle: p.throttle, brake: p.brake, gear: Gear::Forward(p.gear), ..Default::default() };
        let elapsed = t - s.phase_start;
        s.bucket_command = 0.0;
        match s.phase {
            Phase::EntryPose => {
                let (boom, bucket, at) = self.to_pose(s, &p.entry_pose, r);
                if at || elapsed > p.pose_timeout_s {
                    self.enter(s, Phase::Approach, t);
                    return drive;
                }
                Command { boom, bucket, ..held }
            }
            Phase::Approach => {
                if r.boom_force > p.entry_force {
                    s.entry_time = Some(t);
                    s.rate_ref = (t, r.bucket_extension_m);
                    s.progress_ref = (t, r.bucket_extension_m);
                    self.enter(s, Phase::Dig, t);
                    return self.act(s, r);
                }
                if elapsed > p.approach_timeout_s {
                    self.fail(s, Failure::EntryForceNotReached, t);
                    return held;
                }
                drive
            }
            Phase::Dig | Phase::StuckWait => {
                let entry = s.entry_time.unwrap_or(t);
                if r.bucket_extension_m >= p.breakout_extension_m + s.law.breakout_offset_m() {
                    s.breakout_time = Some(t);
                    self.enter(s, Phase::WeighPose, t);
                    return self.act(s, r);
                }
                if t - entry > p.dig_timeout_s {
                    self.fail(s, Failure::DigTimeout, t);
                    return held;
                }
                s.bucket_command = p.law.command(&mut s.law, r, dt, t - entry);
                let cmd = Command { bucket: s.bucket_command, boom: s.law.boom, ..drive };
                // Progress: with the stuck loops used up, no progress at all is a stall.
                if r.bucket_extension_m > s.progress_ref.1 + 0.01 {
                    s.progress_ref = (t, r.bucket_extension_m);
                } else if s.stuck_loops >= p.stuck.max_loops && t - s.progress_ref.0 > p.stuck.stall_time_s {
                    self.fail(s, Failure::Stalled, t);
                    return held;
                }
                let neutral = Command { gear: Gear::Neutral, brake: p.stuck.neutral_brake, ..cmd };
                if s.phase == Phase::StuckWait {
                    if elapsed >= p.stuck.neutral_wait_s {
                        s.stuck_loops += 1;
                        s.rate_ref = (t, r.bucket_extension_m);
                        self.enter(s, Phase::Dig, t);
                        return cmd;
                    }
                    return neutral;
                }
                if t - s.rate_ref.0 >= p.stuck.window_s {
                    let rate = (r.bucket_extension_m - s.rate_ref.1) / (t - s.rate_ref.0);
                    s.rate_ref = (t, r.bucket_extension_m);
                    if rate < p.stuck.rate_tolerance_mps && s.stuck_loops < p.stuck.max_loops {
                        self.enter(s, Phase::StuckWait, t);
                        return neutral;
                    }
                }
                cmd
            }
            Phase::WeighPose => {
                let (boom, bucket, at) = self.to_pose(s, &p.weigh_pose, r);
                if at {
                    self.enter(s, Phase::Settle, t);
                    return held;
                }
                if elapsed > p.pose_timeout_s {
                    self.fail(s, Failure::LiftCapacityExceeded, t);
                    return held;
                }
                Command { boom, bucket, ..held }
            }
            Phase::Settle => {
                if elapsed >= p.settle_s {
                    self.enter(s, Phase::Weigh, t);
                }
                held
            }
            Phase::Weigh => {
                s.weigh_sum += r.payload_estimate_kg;
                s.weigh_n += 1;
                if elapsed >= p.weigh_s {
                    s.weighed = Some(s.weigh_sum / s.weigh_n as f64);
                    self.enter(s, Phase::Done, t);
                }
                held
            }
            Phase::Done | Phase::Failed => held,
        }
    }

    fn reset(&self, seed: u64) -> AlcState {
        AlcState { law: DigLawState::new(&self.params.law, seed), ..self.initial_state() }
    }

    fn phase(&self, s: &AlcState) -> Phase {
        s.phase
    }

    fn failure(&self, s: &AlcState) -> Option<Failure> {
        s.failure
    }

    fn weighed_payload(&self, s: &AlcState) -> Option<f64> {
        s.weighed
    }

    fn saturated(&self, s: &AlcState) -> bool {
        s.bucket_command.abs() >= 0.999
    }

    fn stuck_loops(&self, s: &AlcState) -> u32 {
        s.stuck_loops
    }

    fn dig_demand(&self, s: &AlcState) -> f64 {
        s.law.demand
    }
}
