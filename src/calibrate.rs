//! `loader-gym calibrate`: the reduced pile refitted against the rock pile or the
//! multiscale pile.

use std::path::PathBuf;

use anyhow::{Context, Result};
use loader_gym_episode::{StudySetup, default_threads};
use loader_gym_plant::pile::CoarseSolver;
use loader_gym_plant::{MACHINE_PRESETS, PILE_PRESETS, PileModel, PlantParams, machine_preset, pile_preset};

/// What the multiscale pile is made of for a calibration against it.
#[derive(Debug, Clone, Default)]
pub struct Layer {
    /// `--coarse-solver`: rapier or spheres.
    pub coarse_solver: Option<String>,
    /// `--body-size-scale`: factor on the field's fragment sizes.
    pub body_size_scale: Option<f64>,
}

/// Calibrates a machine on its study pile (or `pile`) against the pile model
/// `against` (rocks or multiscale, its coarse layer as `layer` says) and writes the
/// report to `out`.
pub fn calibrate(
    machine: &str,
    pile: Option<String>,
    against: &str,
    layer: Layer,
    episodes: u64,
    out: PathBuf,
    threads: Option<usize>,
) -> Result<()> {
    let target = match PileModel::from_name(against) {
        Some(m @ (PileModel::Rocks | PileModel::Multiscale)) => m,
        _ => anyhow::bail!("--against {against}: allowed rocks, multiscale"),
    };
    if target != PileModel::Multiscale && (layer.coarse_solver.is_some() || layer.body_size_scale.is_some()) {
        anyhow::bail!("--coarse-solver and --body-size-scale: allowed only with --against multiscale");
    }
    let m = machine_preset(machine).with_context(|| format!("unknown machine `{machine}`: allowed {}", MACHINE_PRESETS.join(", ")))?;
    let setup = StudySetup::of(&m).expect("every machine preset has a study setup");
    let pile = pile.unwrap_or_else(|| setup.pile.to_string());
    let pp = pile_preset(&pile).with_context(|| format!("unknown pile `{pile}`: allowed {}", PILE_PRESETS.join(", ")))?;
    let mut base = PlantParams::new(m, pp);
    if let Some(name) = &layer.coarse_solver {
        base.multiscale.coarse_solver =
            CoarseSolver::from_name(name).with_context(|| format!("--coarse-solver {name}: allowed {}", CoarseSolver::NAMES.join(", ")))?;
    }
    if let Some(scale) = layer.body_size_scale {
        base.multiscale.body_size_scale = scale;
    }
    base.validate().map_err(|e| anyhow::anyhow!("--body-size-scale: {e}"))?;
    let seeds: Vec<u64> = (1..=episodes.max(1)).collect();
    let c = loader_gym_report::calibrate(&base, target, setup.calibration_policies, &seeds, threads.unwrap_or_else(default_threads));
    print!("{}", loader_gym_report::write_calibration(&c, &base, &out).map_err(anyhow::Error::msg)?);
    Ok(())
}
