//! The `loader-gym` command line: parse arguments, call the domain crates, print.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use loader_gym_plant::{MACHINE_PRESETS, PILE_PRESETS, PlantConfig, load_plant_params, machine_preset, pile_preset};

/// loader-gym: a simulated hydraulic wheel loader digging a rock pile.
#[derive(Debug, Parser)]
#[command(name = "loader-gym", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Print a machine or pile preset as a full TOML table to edit and load.
    Preset {
        /// A machine (r520s, st14) or pile (queens_limestone, drift159_limestone, drift165_granite) preset.
        name: String,
    },
    /// Load and validate a plant TOML file; print the resolved machine and pile.
    CheckConfig {
        /// The TOML file.
        file: PathBuf,
    },
}

/// Runs the command line.
pub fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Cmd::Preset { name } => print!("{}", preset_toml(&name)?),
        Cmd::CheckConfig { file } => {
            let p = load_plant_params(&file).with_context(|| format!("loading {}", file.display()))?;
            println!(
                "ok: machine {} on pile {}, start {} m from the toe, dt {} s",
                p.machine.name, p.pile.name, p.initial.lip_to_toe_m, p.dt_s
            );
        }
    }
    Ok(())
}

/// A preset as a TOML document that `load_plant_params` accepts after the other half is named.
fn preset_toml(name: &str) -> Result<String> {
    let cfg = if let Some(m) = machine_preset(name) {
        PlantConfig { machine_params: Some(m), pile: Some(PILE_PRESETS[0].into()), ..Default::default() }
    } else if let Some(p) = pile_preset(name) {
        PlantConfig { machine: Some(MACHINE_PRESETS[0].into()), pile_params: Some(p), ..Default::default() }
    } else {
        bail!("unknown preset `{name}`: allowed machines {} and piles {}", MACHINE_PRESETS.join(", "), PILE_PRESETS.join(", "));
    };
    Ok(toml::to_string(&cfg)?)
}
