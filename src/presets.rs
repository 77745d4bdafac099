//! `loader-gym preset`, `policy-preset` and `check-config`: presets as TOML to start
//! a configuration from, and checking one.

use std::path::Path;

use anyhow::{Context, Result, bail};
use loader_gym_episode::StudySetup;
use loader_gym_plant::{MACHINE_PRESETS, PILE_PRESETS, PlantConfig, load_plant_params, machine_preset, pile_preset};

use crate::run::policy_params;

/// Prints a machine or pile preset as a TOML document that `load_plant_params`
/// accepts (the other half named by a preset).
pub fn preset(name: &str) -> Result<()> {
    let cfg = if let Some(m) = machine_preset(name) {
        PlantConfig { machine_params: Some(toml::Table::try_from(&m)?), pile: Some(PILE_PRESETS[0].into()), ..Default::default() }
    } else if let Some(p) = pile_preset(name) {
        // The machine the study dug this pile with.
        let machine = StudySetup::of_pile(name).map_or(MACHINE_PRESETS[0], |s| s.machine);
        PlantConfig { machine: Some(machine.into()), pile_params: Some(toml::Table::try_from(&p)?), ..Default::default() }
    } else {
        bail!("unknown preset `{name}`: allowed machines {} and piles {}", MACHINE_PRESETS.join(", "), PILE_PRESETS.join(", "));
    };
    print!("{}", toml::to_string(&cfg)?);
    Ok(())
}

/// Prints a built-in policy's parameters for a machine as TOML.
pub fn policy_preset(machine: &str, policy: &str) -> Result<()> {
    print!("{}", toml::to_string(&policy_params(None, machine, policy, &[])?)?);
    Ok(())
}

/// Loads and validates a plant TOML file and says what it resolved to.
pub fn check_config(file: &Path) -> Result<()> {
    let p = load_plant_params(file).with_context(|| format!("loading {}", file.display()))?;
    println!(
        "ok: machine {} on pile {} ({} model), start {} m from the toe, dt {} s",
        p.machine.name,
        p.pile.name,
        p.pile_model.name(),
        p.initial.lip_to_toe_m,
        p.dt_s
    );
    Ok(())
}
