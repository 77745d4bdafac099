//! Conversions between the protobuf types and the domain, in one place; and the
//! mapping of domain errors to gRPC status codes.

use loader_gym_controllers::{AlcParams, DigMetrics};
use loader_gym_episode::TraceRow;
use loader_gym_render::Size;
use tonic::Status;
use tonic_types::StatusExt;

use crate::gym::{
    AutoresetMode, BatchStep, Component, EnvPhase, GymConfig, GymError, OBSERVATIONS, Overrides, RewardWeights, Scales, StepInfo, echo,
};
use crate::pb;

impl From<GymError> for Status {
    fn from(e: GymError) -> Status {
        match e {
            // The field violation also as google.rpc.BadRequest, for clients that read details.
            GymError::InvalidArgument { field: Some(field), message } => Status::with_error_details(
                tonic::Code::InvalidArgument,
                message.clone(),
                tonic_types::ErrorDetails::with_bad_request_violation(field, message),
            ),
            GymError::InvalidArgument { field: None, message } => Status::invalid_argument(message),
            GymError::NotFound(m) => Status::not_found(m),
            GymError::FailedPrecondition(m) => Status::failed_precondition(m),
            GymError::ResourceExhausted(m) => Status::resource_exhausted(m),
            GymError::Unavailable(m) => Status::unavailable(m),
            GymError::Internal(m) => Status::internal(m),
        }
    }
}

fn autoreset(mode: i32) -> Result<AutoresetMode, GymError> {
    match pb::AutoresetMode::try_from(mode) {
        Ok(pb::AutoresetMode::NextStep) => Ok(AutoresetMode::NextStep),
        Ok(pb::AutoresetMode::SameStep) => Ok(AutoresetMode::SameStep),
        Ok(pb::AutoresetMode::Disabled) => Ok(AutoresetMode::Disabled),
        Err(_) => Err(GymError::invalid(
            "config.autoreset_mode",
            format!("config.autoreset_mode = {mode}: allowed 0 (next step), 1 (same step), 2 (disabled)"),
        )),
    }
}

fn autoreset_pb(mode: AutoresetMode) -> pb::AutoresetMode {
    match mode {
        AutoresetMode::NextStep => pb::AutoresetMode::NextStep,
        AutoresetMode::SameStep => pb::AutoresetMode::SameStep,
        AutoresetMode::Disabled => pb::AutoresetMode::Disabled,
    }
}

impl TryFrom<pb::EnvConfig> for GymConfig {
    type Error = GymError;

    fn try_from(c: pb::EnvConfig) -> Result<Self, GymError> {
        GymConfig::from_input(crate::gym::GymConfigInput {
            machine: c.machine,
            pile: c.pile,
            pile_model: c.pile_model,
            task: c.task,
            control_period_s: c.control_period_s,
            episode_time_limit_s: c.episode_time_limit_s,
            reward: c.reward.map(|r| RewardWeights {
                payload: r.payload_weight,
                time: r.time_weight,
                work: r.work_weight,
                failure: r.failure_penalty,
            }),
            autoreset: Some(autoreset(c.autoreset_mode)?),
            clip_actions: c.clip_actions,
            agent_commands_boom: c.agent_commands_boom,
            baseline_policy: c.baseline_policy,
            lip_to_toe_range_m: (c.lip_to_toe_min_m, c.lip_to_toe_max_m),
            resistance_scale_range: (c.pile_resistance_scale_min, c.pile_resistance_scale_max),
            density_scale_range: (c.rock_density_scale_min, c.rock_density_scale_max),
            observations: c.observations,
            variability: [
                c.entry_variability,
                c.floor_variability,
                c.face_variability,
                c.spillage_variability,
                c.heterogeneity_variability,
                c.sensor_variability,
            ]
            .map(|r| r.map(|r| (r.min, r.max))),
            nominal: c.nominal,
            revision: c.revision,
            overrides: c.overrides.map(Overrides::from).unwrap_or_default(),
        })
    }
}

impl From<pb::RevisionOverrides> for Overrides {
    fn from(o: pb::RevisionOverrides) -> Overrides {
        Overrides {
            observation_scaling: o.observation_scaling,
            payload_reward_as_captured: o.payload_reward_as_captured,
            alc_pose_timeout_s: o.alc_pose_timeout_s,
            alc_dig_timeout_s: o.alc_dig_timeout_s,
            free_air_steps: o.free_air_steps,
            pressure_solve: o.pressure_solve,
            physics_step_s: o.physics_step_s,
        }
    }
}

fn component(c: &Component) -> pb::SpaceComponent {
    pb::SpaceComponent { name: c.name.into(), unit: c.unit.into(), low: c.low, high: c.high, raw_low: c.low, raw_high: c.high }
}

fn observation_component(c: &Component, scaled: bool) -> pb::SpaceComponent {
    let (low, high) = if scaled { (-1.0, 1.0) } else { (c.low, c.high) };
    pb::SpaceComponent { low, high, ..component(c) }
}

/// A render request's frame size: 0 x 0 for the default, each side in
/// 32 to 2048 pixels, and the frame within the message limit.
pub fn render_size(width: u32, height: u32, max_message_bytes: usize) -> Result<Size, GymError> {
    let size = if (width, height) == (0, 0) {
        Size::DEFAULT
    } else {
        Size::new(width as usize, height as usize).map_err(|e| GymError::invalid("width", e.to_string()))?
    };
    let bytes = size.width * size.height * 3 + 64;
    if bytes > max_message_bytes {
        return Err(GymError::ResourceExhausted(format!(
            "width x height = {} x {}: {bytes} bytes of RGB, over the server's message limit of {max_message_bytes} bytes",
            size.width, size.height
        )));
    }
    Ok(size)
}

/// The spec of a validated config.
pub fn spec(cfg: &GymConfig) -> pb::EnvSpec {
    let scales = Scales::of(&cfg.plant.machine, cfg.time_limit_s);
    pb::EnvSpec {
        dtype: "float32".into(),
        observations: cfg
            .observations
            .iter()
            .map(|&i| observation_component(&OBSERVATIONS[i].component(&scales), cfg.scaled_observations))
            .collect(),
        actions: cfg.actions.components().iter().map(component).collect(),
        control_period_s: cfg.control_period_s,
        autoreset_mode: autoreset_pb(cfg.autoreset) as i32,
        revision: cfg.revision,
        overrides: cfg.overridden.iter().map(|s| s.to_string()).collect(),
    }
}

fn phase(p: EnvPhase) -> pb::Phase {
    match p {
        EnvPhase::Entry => pb::Phase::Entry,
        EnvPhase::Dig => pb::Phase::Dig,
        EnvPhase::Breakout => pb::Phase::Breakout,
        EnvPhase::Done => pb::Phase::Done,
        EnvPhase::Failed => pb::Phase::Failed,
    }
}

/// Infos of a batch as columns.
pub fn batch_info(infos: &[StepInfo]) -> pb::BatchInfo {
    let col = |f: &dyn Fn(&StepInfo) -> f64| infos.iter().map(f).collect::<Vec<f64>>();
    let nan = f64::NAN;
    pb::BatchInfo {
        phase: infos.iter().map(|i| phase(i.phase) as i32).collect(),
        failure: infos.iter().map(|i| i.failure.clone()).collect(),
        dig_time_s: col(&|i| i.dig_time_s.unwrap_or(nan)),
        dig_work: col(&|i| i.dig_work.unwrap_or(nan)),
        payload_weighed_kg: col(&|i| i.payload_weighed_kg.unwrap_or(nan)),
        payload_true_kg: col(&|i| i.payload_true_kg),
        baseline_action: baseline_actions(infos),
        reward_time: col(&|i| i.reward_time),
        reward_work: col(&|i| i.reward_work),
        reward_payload: col(&|i| i.reward_payload),
        reward_failure: col(&|i| i.reward_failure),
        time_s: col(&|i| i.time_s),
        episode: infos.iter().map(|i| i.episode).collect(),
        dig_work_true_j: col(&|i| i.dig_work_true_j.unwrap_or(nan)),
        wheel_slip_fraction: col(&|i| i.wheel_slip_fraction.unwrap_or(nan)),
    }
}

/// The baseline actions, env i's at [i*A, (i+1)*A): an info without one (the
/// placeholder of an env that did not end, in `final_info`) gets A NaNs, so every
/// env's stays in its place.
fn baseline_actions(infos: &[StepInfo]) -> Vec<f32> {
    let a = infos.iter().map(|i| i.baseline_action.len()).max().unwrap_or(0);
    let mut out = Vec::with_capacity(infos.len() * a);
    for i in infos {
        out.extend_from_slice(&i.baseline_action);
        out.resize(out.len() + a - i.baseline_action.len(), f32::NAN);
    }
    out
}

impl From<BatchStep> for pb::StepResponse {
    fn from(s: BatchStep) -> pb::StepResponse {
        let final_info = if s.final_infos.is_empty() { None } else { Some(batch_info(&s.final_infos)) };
        pb::StepResponse {
            info: Some(batch_info(&s.infos)),
            observations: s.observations,
            rewards: s.rewards,
            terminated: s.terminated,
            truncated: s.truncated,
            has_final: s.has_final,
            final_observations: s.final_observations,
            final_info,
            packed: None,
            env_ids: s.env_ids,
        }
    }
}

/// A built-in policy's parameters with the request's overrides applied, in name
/// order; each is any of the policy's parameters by name (`AlcParams::with`).
pub fn policy_with_overrides(mut p: AlcParams, params: &std::collections::HashMap<String, f64>) -> Result<AlcParams, GymError> {
    let mut keys: Vec<&String> = params.keys().collect();
    keys.sort();
    for k in keys {
        p = p.with(k, params[k]).map_err(|e| {
            let e = loader_gym_plant::ParamError { field: crate::gym::echo(&e.field), allowed: crate::gym::cut(&e.allowed, 600), ..e };
            let field = format!("params[{}]", echo(k));
            GymError::invalid(&field, format!("{field}: {e}"))
        })?;
    }
    Ok(p)
}

/// One evaluated dig.
pub fn episode(m: &DigMetrics, trace: &[TraceRow]) -> pb::EvaluateEpisode {
    pb::EvaluateEpisode {
        seed: m.seed,
        success: m.success(),
        outcome: m.outcome.to_string(),
        dig_time_s: m.dig_time_s,
        dig_work: m.dig_work,
        payload_weighed_kg: m.payload_weighed_kg,
        payload_true_kg: m.payload_true_kg,
        saturation_fraction: m.saturation_fraction,
        digging_s: m.digging_s,
        dig_work_true_j: m.dig_work_true_j,
        wheel_slip_fraction: m.wheel_slip_fraction,
        trace: trace
            .iter()
            .flat_map(|r| {
                [
                    r.time_s,
                    r.readings.boom_force,
                    r.readings.bucket_force,
                    r.readings.boom_extension_m,
                    r.readings.bucket_extension_m,
                    r.command.bucket,
                ]
                .map(|x| x as f32)
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;
    use crate::gym::{Env, EnvBatch, GymConfig};

    fn config() -> pb::EnvConfig {
        pb::EnvConfig { machine: "st14".into(), ..Default::default() }
    }

    #[test]
    fn the_response_size_estimate_bounds_real_responses() {
        use prost::Message;
        for (task, mode) in
            [("dig", pb::AutoresetMode::SameStep), ("full", pb::AutoresetMode::SameStep), ("dig", pb::AutoresetMode::NextStep)]
        {
            let input = pb::EnvConfig { task: task.into(), autoreset_mode: mode as i32, episode_time_limit_s: 9.0, ..config() };
            let cfg = Arc::new(GymConfig::try_from(input).unwrap());
            let n = 16;
            let mut b = EnvBatch::new(cfg.clone(), n);
            let (observations, infos) = b.reset(Some(1), &[]).unwrap();
            let mut worst = pb::ResetResponse { observations, info: Some(batch_info(&infos)), ..Default::default() }.encoded_len();
            let actions = vec![0.0; n * cfg.action_len()];
            let mut ended = false;
            for _ in 0..400 {
                let r: pb::StepResponse = b.step(&actions).unwrap().into();
                worst = worst.max(r.encoded_len());
                ended |= r.truncated.iter().chain(&r.terminated).any(|&x| x);
                if ended && mode == pb::AutoresetMode::SameStep {
                    break;
                }
            }
            assert!(ended, "{task}: an episode ended");
            let estimate = cfg.response_bytes(n);
            assert!(worst <= estimate && 3 * worst >= estimate, "{task} {mode:?}: {worst} B measured, {estimate} B estimated");
        }
    }

    #[test]
    fn each_envs_baseline_action_stays_in_its_place_beside_placeholders() {
        let ended = |a: Vec<f32>| StepInfo { baseline_action: a, ..Default::default() };
        // Envs 0 and 2 did not end (placeholders), 1 and 3 did.
        let infos = [StepInfo::default(), ended(vec![0.5, -0.25]), StepInfo::default(), ended(vec![1.0, 0.0])];
        let b = batch_info(&infos).baseline_action;
        assert_eq!(b.len(), 8);
        assert_eq!((&b[2..4], &b[6..8]), (&[0.5, -0.25][..], &[1.0, 0.0][..]));
        assert!(b[0..2].iter().chain(&b[4..6]).all(|x| x.is_nan()), "{b:?}");
        // No env with one: an empty column, as before.
        assert!(batch_info(&[StepInfo::default(), StepInfo::default()]).baseline_action.is_empty());
    }

    /// Every column of a BatchInfo holds one entry per env (`a` per env for the
    /// baseline action, 0 where no env has one), as the proto says clients may
    /// index them.
    fn assert_columns(info: &pb::BatchInfo, n: usize, a: usize, what: &str) {
        let lens = [
            ("phase", info.phase.len()),
            ("failure", info.failure.len()),
            ("dig_time_s", info.dig_time_s.len()),
            ("dig_work", info.dig_work.len()),
            ("payload_weighed_kg", info.payload_weighed_kg.len()),
            ("payload_true_kg", info.payload_true_kg.len()),
            ("reward_time", info.reward_time.len()),
            ("reward_work", info.reward_work.len()),
            ("reward_payload", info.reward_payload.len()),
            ("reward_failure", info.reward_failure.len()),
            ("time_s", info.time_s.len()),
            ("episode", info.episode.len()),
            ("dig_work_true_j", info.dig_work_true_j.len()),
            ("wheel_slip_fraction", info.wheel_slip_fraction.len()),
        ];
        for (name, len) in lens {
            assert_eq!(len, n, "{what}.{name}");
        }
        assert_eq!(info.baseline_action.len(), n * a, "{what}.baseline_action");
    }

    #[test]
    fn every_info_column_has_an_entry_per_env_in_info_and_final_info() {
        let input = pb::EnvConfig { autoreset_mode: pb::AutoresetMode::SameStep as i32, episode_time_limit_s: 14.0, ..config() };
        let cfg = Arc::new(GymConfig::try_from(input).unwrap());
        let (n, a) = (5, cfg.action_len());
        let mut b = EnvBatch::new(cfg.clone(), n);
        let (_, infos) = b.reset(Some(3), &[]).unwrap();
        assert_columns(&batch_info(&infos), n, a, "reset info");
        let (mut partly, mut all) = (0, 0);
        for t in 0..2000 {
            // Envs end at different steps: some of each step's envs have a final info.
            let actions: Vec<f32> = (0..n * a).map(|i| (0.7 * i as f32 + 0.13 * t as f32).sin()).collect();
            let r: pb::StepResponse = b.step(&actions).unwrap().into();
            assert_columns(r.info.as_ref().unwrap(), n, a, "info");
            let ended = r.has_final.iter().filter(|&&f| f).count();
            if let Some(f) = &r.final_info {
                assert_columns(f, n, if ended > 0 { a } else { 0 }, "final_info");
                for (i, &has) in r.has_final.iter().enumerate().filter(|_| ended > 0) {
                    let row = &f.baseline_action[i * a..(i + 1) * a];
                    assert_eq!(row.iter().all(|x| x.is_nan()), !has, "env {i}'s final baseline action: {row:?}");
                }
            }
            partly += usize::from(ended > 0 && ended < n);
            all += ended;
            if partly >= 3 {
                break;
            }
        }
        assert!(partly >= 3, "steps where some envs but not all ended: {partly} ({all} ends)");
    }

    #[test]
    fn the_reduced_envs_memory_estimate_bounds_its_size() {
        let cfg = GymConfig::try_from(config()).unwrap();
        assert!((std::mem::size_of::<Env>() as u64) < cfg.env_bytes(), "{} B", std::mem::size_of::<Env>());
    }
}
