//! An env configuration, validated once into typed values: machine, pile, task,
//! control period, time limit, reward weights, autoreset mode, observations, and
//! the revision's knobs with any overrides.

use std::sync::Arc;

use loader_gym_controllers::{AlcParams, alc_preset, policies_for};
use loader_gym_episode::{Randomisation, StudySetup};
use loader_gym_plant::{MACHINE_PRESETS, PHYSICS_STEP_RANGE_S, PILE_PRESETS, PileModel, PlantConfig, PlantParams, physics_step_allowed};

use crate::gym::action::ActionLayout;
use crate::gym::error::{GymError, echo};
use crate::gym::observation::{observation_index, observation_names};
use crate::gym::revision::{Knobs, Overrides, revision};
use crate::gym::task::Task;

/// Gymnasium 1.x autoreset modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AutoresetMode {
    /// The step after the end resets (its action is ignored).
    NextStep,
    /// The ending step resets and reports the final observation separately.
    SameStep,
    /// The caller resets.
    Disabled,
}

/// Reward weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// Per tonne of weighed payload.
    pub payload: f64,
    /// Per second.
    pub time: f64,
    /// Per unit of actuator work.
    pub work: f64,
    /// Per failed dig.
    pub failure: f64,
}

/// What a client asks for, before validation (plain values, no gRPC types).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GymConfigInput {
    /// Machine preset.
    pub machine: String,
    /// Pile preset ("" for the machine's study pile).
    pub pile: String,
    /// Pile model: "reduced", "rocks" or "multiscale" ("" for reduced).
    pub pile_model: String,
    /// "dig" or "full" ("" for dig).
    pub task: String,
    /// Control period (0 for the ALC's).
    pub control_period_s: f64,
    /// Time limit (0 for 120 s).
    pub episode_time_limit_s: f64,
    /// Reward weights (None for defaults).
    pub reward: Option<RewardWeights>,
    /// Autoreset mode.
    pub autoreset: Option<AutoresetMode>,
    /// Clip actions instead of rejecting them.
    pub clip_actions: bool,
    /// Dig task: the agent also commands the boom.
    pub agent_commands_boom: bool,
    /// Baseline policy preset ("" for the ALC's).
    pub baseline_policy: String,
    /// Start distance range [m].
    pub lip_to_toe_range_m: (f64, f64),
    /// Pile resistance scale range ((0, 0) for 1).
    pub resistance_scale_range: (f64, f64),
    /// Rock density scale range ((0, 0) for 1).
    pub density_scale_range: (f64, f64),
    /// Observation names ("" list for all).
    pub observations: Vec<String>,
    /// Multiplier ranges of the variability sources, in `Variation::SOURCES` order
    /// (None for the study's 1).
    pub variability: [Option<(f64, f64)>; 6],
    /// Every variability source off.
    pub nominal: bool,
    /// The revision (0 for the latest).
    pub revision: u32,
    /// Knobs set over the revision's.
    pub overrides: Overrides,
}

/// A validated env configuration.
#[derive(Debug, Clone)]
pub struct GymConfig {
    /// Machine and pile.
    pub plant: Arc<PlantParams>,
    /// Task.
    pub task: Task,
    /// The ALC that runs the phases the agent does not (and detects breakout).
    pub driver: AlcParams,
    /// The baseline whose command goes into the info.
    pub baseline: AlcParams,
    /// Control period [s].
    pub control_period_s: f64,
    /// Time limit [s].
    pub time_limit_s: f64,
    /// Rewards.
    pub reward: RewardWeights,
    /// Autoreset.
    pub autoreset: AutoresetMode,
    /// Clip actions.
    pub clip_actions: bool,
    /// Dig task: boom commanded by the agent.
    pub agent_commands_boom: bool,
    /// The per-episode randomisation of start and pile.
    pub randomisation: Randomisation,
    /// Indices into `OBSERVATIONS`.
    pub observations: Vec<usize>,
    /// Observations mapped onto [-1, 1] by their bounds.
    pub scaled_observations: bool,
    /// The payload reward paid as material is captured, settled at the end.
    pub payload_reward_as_captured: bool,
    /// The action layout.
    pub actions: ActionLayout,
    /// The revision the env follows (never 0).
    pub revision: u32,
    /// The knobs overridden over it (empty: the env is the published revision).
    pub overridden: Vec<&'static str>,
}

/// The config fields of the variability sources, in `Variation::SOURCES` order.
pub const VARIABILITY_FIELDS: [&str; 6] = [
    "entry_variability",
    "floor_variability",
    "face_variability",
    "spillage_variability",
    "heterogeneity_variability",
    "sensor_variability",
];

/// Sets the plant's physics step (None for the machine's default); the error names
/// `field` and the allowed range. Before the free-air steps, whose limit depends on
/// it. Only the reduced pile takes another step: the piles with bodies were checked
/// at each machine's own (their fragments' physics step is a whole number of plant
/// steps; one R520S dig on the rock pile at 4 ms weighed 347 kg against 537 kg at
/// 2 ms, and nothing says which is right).
pub fn set_physics_step(plant: &mut PlantParams, field: &str, requested: Option<f64>) -> Result<(), GymError> {
    let Some(requested) = requested else { return Ok(()) };
    if plant.pile_model != PileModel::Reduced {
        return Err(GymError::invalid(
            field,
            format!(
                "{field} = {requested}: allowed 0 (the machine's default, {} s) with pile_model {}; another step only with the reduced pile",
                plant.dt_s,
                plant.pile_model.name()
            ),
        ));
    }
    if !physics_step_allowed(requested) {
        let (lo, hi) = PHYSICS_STEP_RANGE_S;
        return Err(GymError::invalid(
            field,
            format!("{field} = {requested}: allowed 0 (the machine's default, {} s) or [{lo}, {hi}]", plant.dt_s),
        ));
    }
    plant.dt_s = requested;
    Ok(())
}

/// Sets the plant's free-air steps (1 for every step at the physics step); the error
/// names `field` and the machine's allowed range.
pub fn set_free_air_steps(plant: &mut PlantParams, field: &str, requested: u32) -> Result<(), GymError> {
    let most = plant.max_free_air_steps();
    if requested as usize > most {
        return Err(GymError::invalid(field, format!("{field} = {requested}: allowed [0, {most}] (0 for 1)")));
    }
    plant.free_air_steps = requested.max(1) as usize;
    Ok(())
}

/// The plant knobs of a revision (with overrides) set on `plant`; errors name
/// `prefix.field`.
pub fn apply_plant_knobs(plant: &mut PlantParams, prefix: &str, k: &Knobs) -> Result<(), GymError> {
    set_physics_step(plant, &format!("{prefix}.physics_step_s"), k.physics_step_s)?;
    set_free_air_steps(plant, &format!("{prefix}.free_air_steps"), k.free_air_steps)?;
    plant.pressure_solve = k.pressure_solve;
    Ok(())
}

fn invalid(field: &str, msg: String) -> GymError {
    GymError::invalid(field, msg)
}

fn in_range(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), GymError> {
    let f = format!("config.{field}");
    if v.is_finite() && v >= lo && v <= hi { Ok(()) } else { Err(invalid(&f, format!("{f} = {v}: allowed [{lo}, {hi}]"))) }
}

impl GymConfig {
    /// Validates an input, naming the field and the allowed values on error.
    pub fn from_input(i: GymConfigInput) -> Result<Self, GymError> {
        let Some(setup) = StudySetup::named(&i.machine) else {
            return Err(invalid(
                "config.machine",
                format!("config.machine = {}: allowed {}", echo(&i.machine), MACHINE_PRESETS.join(", ")),
            ));
        };
        let pile = if i.pile.is_empty() { setup.pile.to_string() } else { i.pile.clone() };
        if !PILE_PRESETS.contains(&pile.as_str()) {
            return Err(invalid("config.pile", format!("config.pile = {}: allowed {}", echo(&i.pile), PILE_PRESETS.join(", "))));
        }
        let task = match i.task.as_str() {
            "" | "dig" => Task::Dig,
            "full" => Task::Full,
            other => return Err(invalid("config.task", format!("config.task = {}: allowed dig, full", echo(other)))),
        };
        let pile_model = if i.pile_model.is_empty() { "reduced".to_string() } else { i.pile_model.clone() };
        if PileModel::from_name(&pile_model).is_none() {
            return Err(invalid(
                "config.pile_model",
                format!("config.pile_model = {}: allowed {}", echo(&i.pile_model), PileModel::NAMES.join(", ")),
            ));
        }
        let mut plant =
            PlantConfig { machine: Some(i.machine.clone()), pile: Some(pile), pile_model: Some(pile_model), ..Default::default() }
                .into_params()
                .map_err(|e| GymError::invalid_request(format!("config: {e}")))?;
        let revision = revision("config.revision", i.revision)?;
        let knobs = i.overrides.apply("config.overrides", revision.knobs_for(&i.machine, plant.pile_model))?;
        apply_plant_knobs(&mut plant, "config.overrides", &knobs)?;
        let m = plant.machine.clone();
        // The revision's timeouts for the env's ALC, driver and baseline alike.
        let timeouts = |p: &mut AlcParams| {
            p.pose_timeout_s = knobs.alc_pose_timeout_s;
            if let Some(t) = knobs.alc_dig_timeout_s {
                p.dig_timeout_s = t;
            }
        };
        let mut driver = alc_preset(&m, setup.alc).expect("the study's ALC preset exists for its machine");
        timeouts(&mut driver);
        let baseline_name = if i.baseline_policy.is_empty() { setup.alc.to_string() } else { i.baseline_policy.clone() };
        let mut baseline = alc_preset(&m, &baseline_name).ok_or_else(|| {
            invalid(
                "config.baseline_policy",
                format!("config.baseline_policy = {}: allowed {}", echo(&baseline_name), policies_for(&m).join(", ")),
            )
        })?;
        timeouts(&mut baseline);
        let control_period_s = if i.control_period_s == 0.0 { driver.control_period_s } else { i.control_period_s };
        in_range("control_period_s", control_period_s, plant.dt_s, 1.0)?;
        let time_limit_s = if i.episode_time_limit_s == 0.0 { setup.episode_time_limit_s } else { i.episode_time_limit_s };
        in_range("episode_time_limit_s", time_limit_s, control_period_s, 3600.0)?;
        let reward = i.reward.unwrap_or(RewardWeights { payload: 1.0, time: 0.01, work: 0.0, failure: 1.0 });
        for (n, v) in [
            ("payload_weight", reward.payload),
            ("time_weight", reward.time),
            ("work_weight", reward.work),
            ("failure_penalty", reward.failure),
        ] {
            in_range(&format!("reward.{n}"), v, -1e6, 1e6)?;
        }
        let range = if i.lip_to_toe_range_m == (0.0, 0.0) { (setup.lip_to_toe_m, setup.lip_to_toe_m) } else { i.lip_to_toe_range_m };
        in_range("lip_to_toe_min_m", range.0, 0.0, 20.0)?;
        in_range("lip_to_toe_max_m", range.1, range.0, 20.0)?;
        plant.initial.lip_to_toe_m = range.0;
        let scale_range = |name: &str, r: (f64, f64)| -> Result<(f64, f64), GymError> {
            let r = if r == (0.0, 0.0) { (1.0, 1.0) } else { r };
            in_range(&format!("{name}_min"), r.0, 0.5, 2.0)?;
            in_range(&format!("{name}_max"), r.1, r.0, 2.0)?;
            Ok(r)
        };
        let resistance_scale_range = scale_range("pile_resistance_scale", i.resistance_scale_range)?;
        let density_scale_range = scale_range("rock_density_scale", i.density_scale_range)?;
        let mut sources = [(1.0, 1.0); 6];
        for (k, (r, name)) in i.variability.iter().zip(VARIABILITY_FIELDS).enumerate() {
            match (r, i.nominal) {
                (Some(_), true) => {
                    return Err(invalid(
                        &format!("config.{name}"),
                        format!("config.{name}: set with config.nominal; allowed one or the other"),
                    ));
                }
                (Some((lo, hi)), false) => {
                    in_range(&format!("{name}.min"), *lo, 0.0, 5.0)?;
                    in_range(&format!("{name}.max"), *hi, *lo, 5.0)?;
                    sources[k] = (*lo, *hi);
                }
                (None, true) => sources[k] = (0.0, 0.0),
                (None, false) => {}
            }
        }
        if i.observations.len() > observation_names().len() {
            return Err(invalid(
                "config.observations",
                format!("config.observations: {} names: allowed at most {}, each once", i.observations.len(), observation_names().len()),
            ));
        }
        let mut observations = Vec::with_capacity(i.observations.len());
        for (k, name) in i.observations.iter().enumerate() {
            let index = observation_index(name).ok_or_else(|| {
                invalid(
                    &format!("config.observations[{k}]"),
                    format!("config.observations[{k}] = {}: allowed {}", echo(name), observation_names().join(", ")),
                )
            })?;
            if let Some(first) = observations.iter().position(|&j| j == index) {
                return Err(invalid(
                    &format!("config.observations[{k}]"),
                    format!("config.observations[{k}] = {}: repeats config.observations[{first}]; allowed each name once", echo(name)),
                ));
            }
            observations.push(index);
        }
        if observations.is_empty() {
            observations = (0..observation_names().len()).collect();
        }
        Ok(GymConfig {
            plant: Arc::new(plant),
            task,
            driver,
            baseline,
            control_period_s,
            time_limit_s,
            reward,
            autoreset: i.autoreset.unwrap_or(AutoresetMode::NextStep),
            clip_actions: i.clip_actions,
            agent_commands_boom: i.agent_commands_boom,
            randomisation: Randomisation { lip_to_toe_range_m: range, resistance_scale_range, density_scale_range, sources },
            observations,
            scaled_observations: knobs.scaled_observations,
            payload_reward_as_captured: knobs.payload_reward_as_captured,
            actions: ActionLayout::of(task, i.agent_commands_boom),
            revision: revision.number,
            overridden: i.overrides.names(),
        })
    }

    /// Number of action components.
    pub fn action_len(&self) -> usize {
        self.actions.size()
    }

    /// Physics steps one env integrates per control step (at most: free-air steps
    /// may take several as one).
    pub fn physics_steps_per_step(&self) -> f64 {
        (self.control_period_s / self.plant.dt_s).ceil()
    }

    /// The most physics steps one env's reset can integrate: a dig reset runs the
    /// ALC through its entry pose and approach, each bounded by its timeout, within
    /// the episode's time limit; a full-task reset none.
    pub fn reset_physics_steps_bound(&self) -> f64 {
        match self.task {
            Task::Dig => {
                let bound = (self.driver.pose_timeout_s + self.driver.approach_timeout_s).min(self.time_limit_s);
                (bound / self.plant.dt_s).ceil()
            }
            Task::Full => 0.0,
        }
    }

    /// True for envs on a pile with bodies (the rigid-fragment or the multiscale
    /// pile: a physics world each).
    pub fn rocks(&self) -> bool {
        matches!(self.plant.pile_model, PileModel::Rocks | PileModel::Multiscale)
    }

    /// The largest Reset or Step response of `n` envs [bytes], by the encoded sizes
    /// of its fields (SAME_STEP carries the final observations and infos twice over),
    /// with a margin for the protobuf framing.
    pub fn response_bytes(&self, n: usize) -> usize {
        // Per env: observations and baseline action (float32), reward (float32),
        // two flags, phase, episode, twelve doubles of info and a failure string.
        let per_env = 4 * (self.observations.len() + self.action_len() + 1) + 2 + 8 + 12 * 8 + 96;
        let factor = if self.autoreset == AutoresetMode::SameStep { 2 } else { 1 };
        factor * n * per_env + 1024
    }

    /// What one env of this config takes in memory, by estimate [bytes]: the
    /// rigid-fragment pile's world (13.6 MB measured with 1,034 fragments, up to 25 MB
    /// for the compact 2,500-fragment pile; the multiscale pile's is smaller), else the
    /// env itself (a few kB).
    pub fn env_bytes(&self) -> u64 {
        if self.rocks() { 25 << 20 } else { 16 << 10 }
    }
}
