//! dm_env_rpc settings: `CreateWorld`'s choose the world's `EnvConfig` (all optional:
//! none gives the ST14 dig world at the latest revision; `revision` picks another,
//! and the revision's knobs are settings of their own, set over it); `JoinWorld`,
//! `Reset` and `ResetWorld` take an optional `seed`. An unknown setting or a value of
//! the wrong type is an error naming it and what is allowed; values are then checked
//! as `EnvConfig` fields.

use std::collections::HashMap;

use super::pb::Tensor;
use super::tensor::{bool_setting, count_setting, number_setting, seed_setting, string_setting};
use crate::pb::{AutoresetMode, EnvConfig, RevisionOverrides};

/// String settings, as the `EnvConfig` field of the same name.
const STRINGS: [&str; 7] = ["machine", "pile", "task", "pile_model", "observation_scaling", "baseline_policy", "pressure_solve"];
/// Number settings [SI units, as the field].
const NUMBERS: [&str; 5] = ["control_period_s", "episode_time_limit_s", "alc_pose_timeout_s", "alc_dig_timeout_s", "physics_step_s"];
/// Whole-number settings.
const COUNTS: [&str; 2] = ["revision", "free_air_steps"];
/// Bool settings.
const BOOLS: [&str; 4] = ["clip_actions", "agent_commands_boom", "nominal", "payload_reward_as_captured"];

fn allowed() -> String {
    STRINGS.iter().chain(&NUMBERS).chain(&COUNTS).chain(&BOOLS).copied().collect::<Vec<_>>().join(", ")
}

/// A world's config from `CreateWorld` settings; in sorted order of names, so the
/// first bad one named is the same every time.
pub fn world_config(settings: &HashMap<String, Tensor>) -> Result<EnvConfig, String> {
    let mut c = EnvConfig { machine: "st14".into(), autoreset_mode: AutoresetMode::Disabled as i32, ..Default::default() };
    let mut o = RevisionOverrides::default();
    let mut names: Vec<&String> = settings.keys().collect();
    names.sort();
    for name in names {
        let t = &settings[name];
        let what = format!("settings[{}]", crate::gym::echo(name));
        match name.as_str() {
            "machine" => c.machine = string_setting(&what, t)?,
            "pile" => c.pile = string_setting(&what, t)?,
            "task" => c.task = string_setting(&what, t)?,
            "pile_model" => c.pile_model = string_setting(&what, t)?,
            "observation_scaling" => o.observation_scaling = Some(string_setting(&what, t)?),
            "baseline_policy" => c.baseline_policy = string_setting(&what, t)?,
            "pressure_solve" => o.pressure_solve = Some(string_setting(&what, t)?),
            "control_period_s" => c.control_period_s = number_setting(&what, t)?,
            "episode_time_limit_s" => c.episode_time_limit_s = number_setting(&what, t)?,
            "alc_pose_timeout_s" => o.alc_pose_timeout_s = Some(number_setting(&what, t)?),
            "alc_dig_timeout_s" => o.alc_dig_timeout_s = Some(number_setting(&what, t)?),
            "physics_step_s" => o.physics_step_s = Some(number_setting(&what, t)?),
            "revision" => c.revision = count_setting(&what, t)?,
            "free_air_steps" => o.free_air_steps = Some(count_setting(&what, t)?),
            "clip_actions" => c.clip_actions = bool_setting(&what, t)?,
            "agent_commands_boom" => c.agent_commands_boom = bool_setting(&what, t)?,
            "nominal" => c.nominal = bool_setting(&what, t)?,
            "payload_reward_as_captured" => o.payload_reward_as_captured = Some(bool_setting(&what, t)?),
            _ => return Err(format!("{what}: not a world setting; allowed {}", allowed())),
        }
    }
    if o != RevisionOverrides::default() {
        c.overrides = Some(o);
    }
    Ok(c)
}

/// The optional `seed` of `JoinWorld`, `Reset` and `ResetWorld` settings.
pub fn seed(settings: &HashMap<String, Tensor>) -> Result<Option<u64>, String> {
    let mut seed = None;
    for (name, t) in settings {
        match name.as_str() {
            "seed" => seed = Some(seed_setting("settings[\"seed\"]", t)?),
            _ => return Err(format!("settings[{}]: allowed only \"seed\"", crate::gym::echo(name))),
        }
    }
    Ok(seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dm::pb::tensor::Payload;

    fn tensor(p: Payload) -> Tensor {
        Tensor { payload: Some(p), shape: vec![] }
    }

    #[test]
    fn no_settings_give_the_latest_revision_and_a_revision_setting_picks_another() {
        use crate::dm::pb::tensor::Int64Array;
        let latest = crate::gym::GymConfig::try_from(world_config(&HashMap::new()).unwrap()).unwrap();
        assert_eq!((latest.revision, latest.overridden.len()), (crate::gym::LATEST_REVISION, 0));
        let two = [("revision".to_string(), tensor(Payload::Int64s(Int64Array { array: vec![2] })))].into();
        assert_eq!(crate::gym::GymConfig::try_from(world_config(&two).unwrap()).unwrap().revision, 2);
    }

    #[test]
    fn free_air_steps_take_one_whole_number_of_any_numeric_dtype() {
        use crate::dm::pb::tensor::{DoubleArray, Int64Array};
        let four = [("free_air_steps".to_string(), tensor(Payload::Int64s(Int64Array { array: vec![4] })))].into();
        assert_eq!(world_config(&four).unwrap().overrides.unwrap().free_air_steps, Some(4));
        for bad in [2.5, -1.0, f64::NAN, 5e9] {
            let s = [("free_air_steps".to_string(), tensor(Payload::Doubles(DoubleArray { array: vec![bad] })))].into();
            let e = world_config(&s).unwrap_err();
            assert!(e.starts_with("settings[\"free_air_steps\"] = ") && e.contains("allowed a whole number in [0, 4294967295]"), "{e}");
        }
        let e = world_config(&[("colour".to_string(), tensor(Payload::Int64s(Int64Array { array: vec![1] })))].into()).unwrap_err();
        assert!(e.contains("free_air_steps"), "the allowed settings name it: {e}");
    }

    #[test]
    fn the_pressure_solve_is_a_string_setting_checked_as_its_envconfig_field() {
        use crate::dm::pb::tensor::{Int64Array, StringArray};
        let newton = [("pressure_solve".to_string(), tensor(Payload::Strings(StringArray { array: vec!["newton".into()] })))].into();
        let c = world_config(&newton).unwrap();
        assert_eq!(c.overrides.as_ref().unwrap().pressure_solve.as_deref(), Some("newton"));
        let secant = Some(RevisionOverrides { pressure_solve: Some("secant".into()), ..Default::default() });
        let e = crate::gym::GymConfig::try_from(EnvConfig { overrides: secant, ..c }).unwrap_err().to_string();
        assert!(e.contains("config.overrides.pressure_solve = \"secant\"") && e.contains("allowed bracketed, newton"), "{e}");
        let e = world_config(&[("pressure_solve".to_string(), tensor(Payload::Int64s(Int64Array { array: vec![1] })))].into()).unwrap_err();
        assert!(e.starts_with("settings[\"pressure_solve\"]"), "{e}");
    }

    #[test]
    fn the_physics_step_is_a_number_setting_checked_as_its_envconfig_field() {
        use crate::dm::pb::tensor::{DoubleArray, StringArray};
        let step = |v: f64| [("physics_step_s".to_string(), tensor(Payload::Doubles(DoubleArray { array: vec![v] })))].into();
        let c = world_config(&step(0.004)).unwrap();
        assert_eq!(c.overrides.as_ref().unwrap().physics_step_s, Some(0.004));
        let r520s = |dt: f64| EnvConfig {
            machine: "r520s".into(),
            revision: 5,
            overrides: Some(RevisionOverrides { physics_step_s: Some(dt), free_air_steps: Some(2), ..Default::default() }),
            ..c.clone()
        };
        let cfg = crate::gym::GymConfig::try_from(r520s(0.004)).unwrap();
        assert_eq!(cfg.plant.dt_s, 0.004);
        assert_eq!(crate::gym::GymConfig::try_from(r520s(0.0)).unwrap().plant.dt_s, 0.002);
        let e = crate::gym::GymConfig::try_from(r520s(0.02)).unwrap_err().to_string();
        assert!(e.contains("config.overrides.physics_step_s = 0.02: allowed 0 (the machine's default, 0.002 s) or [0.0005, 0.005]"), "{e}");
        let e = world_config(&[("physics_step_s".to_string(), tensor(Payload::Strings(StringArray { array: vec!["4ms".into()] })))].into())
            .unwrap_err();
        assert!(e.starts_with("settings[\"physics_step_s\"]"), "{e}");
    }
}
