//! `loader-gym run`: one policy on one machine and pile over seeded digs, summarised
//! in one table row (`loader_gym_report::summary_row`), optionally as per-dig CSV
//! and the first dig as an animated GIF.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use loader_gym_controllers::{Alc, AlcParams, DigMetrics, alc_preset, policies_for};
use loader_gym_episode::{EpisodeOptions, Simulator, StudySetup, default_threads, run_batch};
use loader_gym_plant::{
    CONFIG_FILE_LIMIT_BYTES, MACHINE_PRESETS, PlantConfig, PlantParams, load_plant_params, machine_preset, read_text_file,
};
use loader_gym_render::{Filming, Size, film_dig};
use loader_gym_report::{CSV_HEADER, SUMMARY_HEADER, csv_row, summary_row};
use loader_gym_server::gym::{apply_plant_knobs, revision as revision_of};

/// Arguments of `run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Machine preset (r520s, st14); ignored with --plant.
    #[arg(long, default_value = "st14")]
    machine: String,
    /// Pile preset (default: the machine's field-study pile); ignored with --plant.
    #[arg(long)]
    pile: Option<String>,
    /// A plant TOML file (see `loader-gym preset`) instead of --machine and --pile.
    #[arg(long)]
    plant: Option<PathBuf>,
    /// The env revision whose plant knobs (physics step, free-air steps, pressure
    /// search) the digs use; 0 for the latest. Ignored with --plant.
    #[arg(long, default_value_t = 0)]
    revision: u32,
    /// Built-in policy: case1, case2 (R520S), case3 (ST14), saturated, operator, expert
    /// (default: the machine's field-study ALC, case2 on the R520S, case3 on the ST14).
    #[arg(long)]
    policy: Option<String>,
    /// A policy TOML file (an AlcParams table, see `loader-gym policy-preset`) instead of --policy.
    #[arg(long)]
    policy_file: Option<PathBuf>,
    /// Set a policy parameter by name, as NAME=VALUE (repeatable): a dotted path such
    /// as law.law.kp or stuck.max_loops, or an unambiguous tail of one such as kp.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
    /// Digs, 1 to 1,000,000.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    episodes: u64,
    /// First seed; dig i uses seed + i.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1024))]
    threads: Option<usize>,
    /// Write per-dig metrics as CSV here.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write the first dig (seed --seed) as an animated GIF here.
    #[arg(long)]
    animation: Option<PathBuf>,
    /// The animation's frame size, WIDTHxHEIGHT [px].
    #[arg(long, default_value = "480x240")]
    animation_size: String,
    /// The animation's playback speed over real time.
    #[arg(long, default_value_t = 1.0)]
    animation_speed: f64,
}

/// Runs the digs and prints their summary.
pub fn run(a: RunArgs) -> Result<()> {
    let study = StudySetup::named(&a.machine);
    let pile = a.pile.clone().or(study.map(|s| s.pile.to_string())).unwrap_or_default();
    let params = plant_params(a.plant.as_ref(), &a.machine, &pile, a.revision)?;
    let overrides = a.params.iter().map(|kv| parse_param(kv)).collect::<Result<Vec<_>>>()?;
    let policy = match (&a.policy, StudySetup::of(&params.machine)) {
        (Some(p), _) => p.clone(),
        (None, Some(s)) => s.alc.to_string(),
        (None, None) => bail!("--policy: machine {} has no field-study ALC; give one", params.machine.name),
    };
    let alc = policy_params(a.policy_file.as_ref(), &params.machine.name, &policy, &overrides)?;
    alc.validate_for("policy", &params.machine)?;
    let setup = StudySetup::of(&params.machine);
    let time_limit_s = setup.map_or(120.0, |s| s.episode_time_limit_s);
    let opts = EpisodeOptions { control_period_s: alc.control_period_s, time_limit_s, record_trace: false, randomisation: None };
    let seeds: Vec<u64> = (0..a.episodes).map(|i| a.seed + i).collect();
    let threads = a.threads.unwrap_or_else(default_threads);
    let digs: Vec<DigMetrics> = run_batch(&params, &Alc::new(alc.clone()), &seeds, threads, &opts).into_iter().map(|e| e.metrics).collect();
    println!("{} on {}, {} digs\n", params.machine.name, params.pile.name, a.episodes);
    println!("{SUMMARY_HEADER}");
    println!("{}", summary_row(&policy, &digs, params.machine.sensors.force_scale));
    if let Some(path) = a.csv {
        let mut out = format!("{CSV_HEADER}\n");
        for d in &digs {
            out += &csv_row(&policy, d);
            out.push('\n');
        }
        std::fs::write(&path, out).with_context(|| format!("writing {}", path.display()))?;
        println!("\nper-dig metrics: {}", path.display());
    }
    if let Some(path) = &a.animation {
        let filming = Filming { size: parse_size(&a.animation_size)?, speed: a.animation_speed, ..Filming::default() };
        if !(filming.speed.is_finite() && (0.01..=100.0).contains(&filming.speed)) {
            bail!("--animation-speed {}: allowed 0.01 to 100", filming.speed);
        }
        let file = std::fs::File::create(path).with_context(|| format!("writing {}", path.display()))?;
        let mut sim = Simulator::new(params.clone(), Alc::new(alc), opts.control_period_s, a.seed)?;
        let (episode, frames) = film_dig(&mut sim, a.seed, &opts, filming, std::io::BufWriter::new(file))?;
        println!("\nanimation of seed {} ({}, {frames} frames): {}", a.seed, episode.metrics.outcome_label(), path.display());
    }
    Ok(())
}

fn parse_size(s: &str) -> Result<Size> {
    let (w, h) = s.split_once('x').ok_or_else(|| anyhow!("--animation-size {s:?}: allowed WIDTHxHEIGHT, such as 480x240"))?;
    let px = |v: &str| v.trim().parse::<usize>().map_err(|_| anyhow!("--animation-size {s:?}: {v:?} is not a whole number of pixels"));
    Size::new(px(w)?, px(h)?).map_err(|e| anyhow!("--animation-size {s:?}: {e}"))
}

fn parse_param(kv: &str) -> Result<(String, f64)> {
    let (k, v) = kv.split_once('=').ok_or_else(|| anyhow!("--param {kv:?}: allowed NAME=VALUE"))?;
    let v: f64 = v.trim().parse().map_err(|_| anyhow!("--param {kv:?}: the value {v:?} is not a number"))?;
    Ok((k.trim().to_string(), v))
}

/// The plant from a file, or from presets at the study's start distance with a
/// revision's plant knobs (0: the latest).
pub fn plant_params(file: Option<&PathBuf>, machine: &str, pile: &str, revision: u32) -> Result<Arc<PlantParams>> {
    let mut p = match file {
        Some(f) => load_plant_params(f).with_context(|| format!("loading {}", f.display()))?,
        None => {
            let mut p = PlantConfig { machine: Some(machine.into()), pile: Some(pile.into()), ..Default::default() }.into_params()?;
            let r = revision_of("--revision", revision)?;
            let knobs = r.knobs_for(machine, p.pile_model);
            apply_plant_knobs(&mut p, "--revision", &knobs)?;
            p
        }
    };
    if file.is_none()
        && let Some(setup) = StudySetup::of(&p.machine)
    {
        p.initial.lip_to_toe_m = setup.lip_to_toe_m;
    }
    Ok(Arc::new(p))
}

/// A policy from a file or a preset, with parameters set by name.
pub fn policy_params(file: Option<&PathBuf>, machine: &str, policy: &str, overrides: &[(String, f64)]) -> Result<AlcParams> {
    let mut p = if let Some(f) = file {
        let text = read_text_file(f, CONFIG_FILE_LIMIT_BYTES).with_context(|| format!("reading {}", f.display()))?;
        let p: AlcParams = toml::from_str(&text).with_context(|| format!("parsing {}", f.display()))?;
        p.validate("").with_context(|| format!("checking {}", f.display()))?;
        p
    } else {
        let m = machine_preset(machine).with_context(|| format!("unknown machine `{machine}`: allowed {}", MACHINE_PRESETS.join(", ")))?;
        alc_preset(&m, policy)
            .with_context(|| format!("unknown policy `{policy}` for {machine}: allowed {}", policies_for(&m).join(", ")))?
    };
    for (k, v) in overrides {
        p = p.with(k, *v).with_context(|| format!("--param {k}={v}"))?;
    }
    Ok(p)
}
