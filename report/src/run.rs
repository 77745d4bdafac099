//! Runs a study's experiments through the controllers' harness, keeping every dig's
//! metrics and the trace of one nominal dig per variant.

use std::sync::Arc;

use indicatif::{ProgressBar, ProgressStyle};
use loader_gym_controllers::{Alc, DigLaw, DigMetrics};
use loader_gym_episode::{EpisodeOptions, TraceRow, run_batch, run_episode};
use loader_gym_plant::{PHYSICS_STEP_RANGE_S, PlantConfig, PlantParams, physics_step_allowed};

use crate::study::{Experiment, Study, Variant};

/// Errors in a study definition.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A field out of range or a name that does not exist.
    #[error("{field}: {message}")]
    Invalid {
        /// Dotted path of the field.
        field: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A plant that does not resolve.
    #[error("{field}: {source}")]
    Plant {
        /// Dotted path of the variant.
        field: String,
        /// The plant's error.
        source: loader_gym_plant::ConfigError,
    },
}

/// A variant's digs.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantResult {
    /// The variant.
    pub variant: Variant,
    /// One dig per seed, in seed order.
    pub digs: Vec<DigMetrics>,
    /// Seed of the nominal dig (median payload among successes, else the first seed).
    pub nominal_seed: u64,
    /// Trace of the nominal dig.
    pub nominal: Vec<TraceRow>,
}

impl VariantResult {
    /// The admittance target fT, for drawing it on force plots.
    pub fn target(&self) -> Option<f64> {
        match &self.variant.policy.law {
            DigLaw::Admittance { law, .. } => Some(law.target()),
            _ => None,
        }
    }
}

/// An experiment's results.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentResult {
    /// The experiment.
    pub experiment: Experiment,
    /// The machine's sensed-force scale (1 on the R520S, 5 on the ST14).
    pub force_scale: f64,
    /// Bucket and boom cylinder strokes [m], for normalising extensions.
    pub strokes: (f64, f64),
    /// One result per variant.
    pub variants: Vec<VariantResult>,
}

fn invalid(field: String, message: String) -> StudyError {
    StudyError::Invalid { field, message }
}

/// The plant for a variant.
pub fn plant_params(study: &Study, e: &Experiment, v: &Variant, field: &str) -> Result<Arc<PlantParams>, StudyError> {
    let cfg = PlantConfig { machine: Some(e.machine.clone()), pile: Some(v.pile.clone()), ..Default::default() };
    let mut p = cfg.into_params().map_err(|source| StudyError::Plant { field: field.to_string(), source })?;
    p.initial.lip_to_toe_m = study.lip_to_toe_m;
    if let Some(dt) = study.physics_step_s {
        p.dt_s = dt;
    }
    p.validate().map_err(|e| StudyError::Plant { field: field.to_string(), source: e.into() })?;
    Ok(Arc::new(p))
}

/// Checks a study before anything runs.
pub fn validate(study: &Study) -> Result<(), StudyError> {
    if !(1..=100_000).contains(&study.episodes) {
        return Err(invalid("episodes".into(), format!("{} is out of range: allowed 1 to 100000", study.episodes)));
    }
    if let Some(dt) = study.physics_step_s
        && !physics_step_allowed(dt)
    {
        let (lo, hi) = PHYSICS_STEP_RANGE_S;
        return Err(invalid("physics_step_s".into(), format!("{dt} is out of range: allowed {lo} to {hi}")));
    }
    if study.experiment.is_empty() {
        return Err(invalid("experiment".into(), "no experiments: allowed one or more".into()));
    }
    for (i, e) in study.experiment.iter().enumerate() {
        if e.variants.is_empty() || e.baseline >= e.variants.len() {
            return Err(invalid(
                format!("experiment[{i}].baseline"),
                format!("{} with {} variants: allowed 0 to {}", e.baseline, e.variants.len(), e.variants.len().saturating_sub(1)),
            ));
        }
        for (j, v) in e.variants.iter().enumerate() {
            let field = format!("experiment[{i}].variants[{j}]");
            let params = plant_params(study, e, v, &field)?;
            v.policy
                .validate_for(&format!("{field}.policy"), &params.machine)
                .map_err(|e| invalid(e.field.clone(), format!("{} is invalid: allowed {}", e.value, e.allowed)))?;
        }
    }
    Ok(())
}

/// Runs every experiment; `on_done` is called after each experiment (to write its
/// files at once, so an interrupted run keeps what it finished).
pub fn run_study(study: &Study, threads: usize, mut on_done: impl FnMut(&ExperimentResult)) -> Result<Vec<ExperimentResult>, StudyError> {
    validate(study)?;
    let total: u64 = study.experiment.iter().map(|e| e.variants.len() as u64 * study.episodes).sum();
    let bar = ProgressBar::new(total);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} digs {msg}").expect("static template"));
    let seeds: Vec<u64> = (0..study.episodes).map(|i| study.seed + i).collect();
    let mut out = Vec::new();
    for (i, e) in study.experiment.iter().enumerate() {
        bar.set_message(e.id.clone());
        let mut variants = Vec::new();
        let mut meta = (1.0, (1.0, 1.0));
        for (j, v) in e.variants.iter().enumerate() {
            let params = plant_params(study, e, v, &format!("experiment[{i}].variants[{j}]"))?;
            meta = (params.machine.sensors.force_scale, (params.machine.bucket_cylinder.stroke_m, params.machine.boom_cylinder.stroke_m));
            let alc = Alc::new(v.policy.clone());
            let opts = EpisodeOptions {
                control_period_s: v.policy.control_period_s,
                time_limit_s: 120.0,
                record_trace: false,
                randomisation: None,
            };
            let digs: Vec<DigMetrics> = run_batch(&params, &alc, &seeds, threads, &opts).into_iter().map(|ep| ep.metrics).collect();
            bar.inc(study.episodes);
            let nominal_seed = nominal_seed(&digs).unwrap_or(study.seed);
            let nominal = run_episode(&params, &alc, nominal_seed, &EpisodeOptions { record_trace: true, ..opts }).trace;
            variants.push(VariantResult { variant: v.clone(), digs, nominal_seed, nominal });
        }
        let result = ExperimentResult { experiment: e.clone(), force_scale: meta.0, strokes: meta.1, variants };
        on_done(&result);
        out.push(result);
    }
    bar.finish_and_clear();
    Ok(out)
}

/// The seed of the successful dig with the median weighed payload.
fn nominal_seed(digs: &[DigMetrics]) -> Option<u64> {
    let mut ok: Vec<&DigMetrics> = digs.iter().filter(|d| d.success()).collect();
    ok.sort_by(|a, b| a.payload_true_kg.total_cmp(&b.payload_true_kg));
    ok.get(ok.len() / 2).map(|d| d.seed)
}
