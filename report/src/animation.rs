//! The report's animation: an experiment's ALC variant (the machine's study preset,
//! when the experiment has it, else its baseline) digging its nominal dig (the
//! successful dig of median payload), as an animated GIF beside the figures.

use std::path::Path;

use loader_gym_controllers::Alc;
use loader_gym_episode::{EpisodeOptions, Simulator, StudySetup};
use loader_gym_render::{Filming, Size, film_dig};

use crate::run::{ExperimentResult, VariantResult, plant_params};
use crate::study::Study;

/// How the report films a dig: a small frame every 0.2 s, played at twice real time.
const FILMING: Filming = Filming { size: Size { width: 400, height: 200 }, frame_period_s: 0.2, speed: 2.0 };

/// The variant the report films.
pub fn filmed_variant(r: &ExperimentResult) -> &VariantResult {
    let alc = StudySetup::named(&r.experiment.machine).map(|s| s.alc);
    r.variants.iter().find(|v| Some(v.variant.label.as_str()) == alc).unwrap_or(&r.variants[r.experiment.baseline])
}

/// Films `r`'s `filmed_variant` into `path`; returns the number of frames.
pub fn film_dig_of(study: &Study, r: &ExperimentResult, path: &Path) -> Result<usize, String> {
    let e = &r.experiment;
    let v = filmed_variant(r);
    let params = plant_params(study, e, &v.variant, &e.id).map_err(|e| e.to_string())?;
    let policy = &v.variant.policy;
    let opts = EpisodeOptions { control_period_s: policy.control_period_s, time_limit_s: 120.0, record_trace: false, randomisation: None };
    let mut sim = Simulator::new(params, Alc::new(policy.clone()), policy.control_period_s, v.nominal_seed).map_err(|e| e.to_string())?;
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (_, frames) = film_dig(&mut sim, v.nominal_seed, &opts, FILMING, std::io::BufWriter::new(file)).map_err(|e| e.to_string())?;
    Ok(frames)
}
