//! The `loader-gym` command line: parse arguments, call the domain crates, print.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use loader_gym_controllers::{
    Alc, AlcParams, DigMetrics, EpisodeOptions, Outcome, Stat, Summary, alc_preset, default_threads, policies_for, run_batch,
};
use loader_gym_plant::{MACHINE_PRESETS, PILE_PRESETS, PlantConfig, PlantParams, load_plant_params, machine_preset, pile_preset};
use loader_gym_report::{CSV_HEADER, Study, csv_row, study, write_report};

use crate::{Limits, shutdown_signal};

/// loader-gym: a simulated hydraulic wheel loader digging a rock pile.
#[derive(Debug, Parser)]
#[command(name = "loader-gym", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// The field study's experiments: tables, per-dig CSV and figures in a report folder.
    Reproduce {
        /// Report folder.
        #[arg(long, default_value = "reports/latest")]
        out: PathBuf,
        /// Digs per variant (overrides the config file's).
        #[arg(long)]
        episodes: Option<u64>,
        /// First seed (overrides the config file's).
        #[arg(long)]
        seed: Option<u64>,
        /// A study TOML file (see --print-config) instead of the built-in study.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Run only these experiment ids (comma-separated).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Print the study as TOML and exit.
        #[arg(long)]
        print_config: bool,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Serve environments over gRPC until SIGINT or SIGTERM.
    Serve {
        /// Listen address.
        #[arg(long, default_value = "127.0.0.1:50051")]
        listen: String,
        /// A server TOML file (fields: listen, max_envs, max_batch, max_message_bytes, idle_timeout_s); flags override it.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Envs alive at once, over all handles.
        #[arg(long)]
        max_envs: Option<usize>,
        /// Envs per handle.
        #[arg(long)]
        max_batch: Option<usize>,
        /// Largest gRPC message [bytes].
        #[arg(long)]
        max_message_bytes: Option<usize>,
        /// Free handles unused this long [s].
        #[arg(long)]
        idle_timeout_s: Option<f64>,
    },
    /// One configuration: a policy on a machine and pile, summarised, optionally as CSV.
    Run {
        /// Machine preset (r520s, st14); ignored with --plant.
        #[arg(long, default_value = "st14")]
        machine: String,
        /// Pile preset; ignored with --plant.
        #[arg(long, default_value = "drift165_granite")]
        pile: String,
        /// A plant TOML file (see `loader-gym preset`) instead of --machine and --pile.
        #[arg(long)]
        plant: Option<PathBuf>,
        /// Built-in policy: case1, case2, case3, saturated, operator.
        #[arg(long, default_value = "case3")]
        policy: String,
        /// A policy TOML file (an AlcParams table) instead of --policy.
        #[arg(long)]
        policy_file: Option<PathBuf>,
        /// Digs.
        #[arg(long, default_value_t = 20)]
        episodes: u64,
        /// First seed; dig i uses seed + i.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Write per-dig metrics as CSV here.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// Print a machine or pile preset as a full TOML table to edit and load with --plant.
    Preset {
        /// A machine (r520s, st14) or pile (queens_limestone, drift159_limestone, drift165_granite) preset.
        name: String,
    },
    /// Print a built-in policy's parameters for a machine as TOML, to edit and load with --policy-file.
    PolicyPreset {
        /// Machine preset.
        machine: String,
        /// Policy preset.
        policy: String,
    },
    /// Load and validate a plant TOML file; print the resolved machine and pile.
    CheckConfig {
        /// The TOML file.
        file: PathBuf,
    },
    /// Calibrate the reduced pile against the rock pile: the same digs on both, the
    /// reduced pile refitted, a Markdown report with a force-profile figure.
    Calibrate {
        /// Machine preset (its field-study pile unless --pile).
        #[arg(long, default_value = "st14")]
        machine: String,
        /// Pile preset.
        #[arg(long)]
        pile: Option<String>,
        /// Digs per policy (seeds 1..=N).
        #[arg(long, default_value_t = 6)]
        episodes: u64,
        /// Report folder.
        #[arg(long, default_value = "docs/calibration")]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
}

/// Runs the command line.
pub fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Cmd::Reproduce { out, episodes, seed, config, only, print_config, threads } => {
            let mut st = match &config {
                Some(f) => {
                    let text = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
                    toml::from_str::<Study>(&text).with_context(|| format!("parsing {}", f.display()))?
                }
                None => study(20),
            };
            if let Some(n) = episodes {
                st.episodes = n;
            }
            if let Some(s) = seed {
                st.seed = s;
            }
            if !only.is_empty() {
                let ids: Vec<String> = st.experiment.iter().map(|e| e.id.clone()).collect();
                for id in &only {
                    if !ids.contains(id) {
                        bail!("--only: unknown experiment `{id}`: allowed {}", ids.join(", "));
                    }
                }
                st.experiment.retain(|e| only.contains(&e.id));
            }
            if print_config {
                print!("{}", toml::to_string(&st)?);
                return Ok(());
            }
            write_report(&st, &out, threads.unwrap_or_else(default_threads))?;
            println!("\nreport: {}", out.join("report.md").display());
        }
        Cmd::Serve { listen, config, max_envs, max_batch, max_message_bytes, idle_timeout_s } => {
            serve(listen, config, max_envs, max_batch, max_message_bytes, idle_timeout_s)?;
        }
        Cmd::Run { machine, pile, plant, policy, policy_file, episodes, seed, threads, csv } => {
            let params = plant_params(plant.as_ref(), &machine, &pile)?;
            let alc = policy_params(policy_file.as_ref(), &params.machine.name, &policy)?;
            let digs = run(&params, alc, episodes, seed, threads);
            println!("{} on {}, {episodes} digs\n", params.machine.name, params.pile.name);
            print_header();
            print_row(&policy, &digs, params.machine.sensors.force_scale);
            if let Some(path) = csv {
                std::fs::write(&path, to_csv(&policy, &digs)).with_context(|| format!("writing {}", path.display()))?;
                println!("\nper-dig metrics: {}", path.display());
            }
        }
        Cmd::Preset { name } => print!("{}", preset_toml(&name)?),
        Cmd::PolicyPreset { machine, policy } => print!("{}", toml::to_string(&policy_params(None, &machine, &policy)?)?),
        Cmd::CheckConfig { file } => {
            let p = load_plant_params(&file).with_context(|| format!("loading {}", file.display()))?;
            println!(
                "ok: machine {} on pile {} ({} model), start {} m from the toe, dt {} s",
                p.machine.name,
                p.pile.name,
                p.pile_model.name(),
                p.initial.lip_to_toe_m,
                p.dt_s
            );
        }
        Cmd::Calibrate { machine, pile, episodes, out, threads } => {
            let m =
                machine_preset(&machine).with_context(|| format!("unknown machine `{machine}`: allowed {}", MACHINE_PRESETS.join(", ")))?;
            let pile = pile.unwrap_or_else(|| if machine == "r520s" { "queens_limestone".into() } else { "drift165_granite".into() });
            let pp = pile_preset(&pile).with_context(|| format!("unknown pile `{pile}`: allowed {}", PILE_PRESETS.join(", ")))?;
            let base = PlantParams::new(m, pp);
            let policies: &[&str] = if machine == "r520s" { &["case2", "saturated"] } else { &["case3", "saturated"] };
            let seeds: Vec<u64> = (1..=episodes.max(1)).collect();
            let c = loader_gym_report::calibrate(&base, policies, &seeds, threads.unwrap_or_else(default_threads));
            print!("{}", loader_gym_report::write_calibration(&c, &base, &out).map_err(anyhow::Error::msg)?);
        }
    }
    Ok(())
}

/// The server's TOML configuration.
#[derive(Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ServeFile {
    listen: Option<String>,
    max_envs: Option<usize>,
    max_batch: Option<usize>,
    max_message_bytes: Option<usize>,
    idle_timeout_s: Option<f64>,
}

fn serve(
    listen: String,
    config: Option<PathBuf>,
    max_envs: Option<usize>,
    max_batch: Option<usize>,
    max_message_bytes: Option<usize>,
    idle_timeout_s: Option<f64>,
) -> Result<()> {
    let file: ServeFile = match &config {
        Some(f) => toml::from_str(&std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?)
            .with_context(|| format!("parsing {}", f.display()))?,
        None => ServeFile::default(),
    };
    let d = Limits::default();
    let idle = idle_timeout_s.or(file.idle_timeout_s).unwrap_or(d.idle_timeout.as_secs_f64());
    if !(idle.is_finite() && idle > 0.0 && idle <= 86_400.0) {
        bail!("idle_timeout_s = {idle}: allowed (0, 86400]");
    }
    let limits = Limits {
        max_envs: max_envs.or(file.max_envs).unwrap_or(d.max_envs),
        max_batch: max_batch.or(file.max_batch).unwrap_or(d.max_batch),
        max_message_bytes: max_message_bytes.or(file.max_message_bytes).unwrap_or(d.max_message_bytes),
        idle_timeout: std::time::Duration::from_secs_f64(idle),
    };
    for (name, v, hi) in [
        ("max_envs", limits.max_envs, 1 << 20),
        ("max_batch", limits.max_batch, 1 << 16),
        ("max_message_bytes", limits.max_message_bytes, 1 << 30),
    ] {
        if v == 0 || v > hi {
            bail!("{name} = {v}: allowed 1 to {hi}");
        }
    }
    let addr = if config.is_some() && listen == "127.0.0.1:50051" { file.listen.unwrap_or(listen) } else { listen };
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()))
        .init();
    let rt = tokio::runtime::Builder::new_multi_thread().enable_all().build()?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(&addr).await.with_context(|| format!("listening on {addr}"))?;
        tracing::info!(address = %listener.local_addr()?, ?limits, "serving loader-gym");
        // The first line on stdout names the bound address (useful with port 0).
        println!("listening on {}", listener.local_addr()?);
        crate::run(listener, shutdown_signal(), limits).await?;
        anyhow::Ok(())
    })
}

fn plant_params(file: Option<&PathBuf>, machine: &str, pile: &str) -> Result<Arc<PlantParams>> {
    let mut p = match file {
        Some(f) => load_plant_params(f).with_context(|| format!("loading {}", f.display()))?,
        None => PlantConfig { machine: Some(machine.into()), pile: Some(pile.into()), ..Default::default() }.into_params()?,
    };
    if file.is_none() {
        p.initial.lip_to_toe_m = 1.5;
    }
    Ok(Arc::new(p))
}

fn policy_params(file: Option<&PathBuf>, machine: &str, policy: &str) -> Result<AlcParams> {
    if let Some(f) = file {
        let text = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
        return toml::from_str(&text).with_context(|| format!("parsing {}", f.display()));
    }
    let m = machine_preset(machine).with_context(|| format!("unknown machine `{machine}`: allowed {}", MACHINE_PRESETS.join(", ")))?;
    alc_preset(&m, policy).with_context(|| format!("unknown policy `{policy}` for {machine}: allowed {}", policies_for(&m).join(", ")))
}

fn run(params: &Arc<PlantParams>, alc: AlcParams, episodes: u64, seed: u64, threads: Option<usize>) -> Vec<DigMetrics> {
    let opts = EpisodeOptions { control_period_s: alc.control_period_s, time_limit_s: 120.0, record_trace: false };
    let seeds: Vec<u64> = (0..episodes).map(|i| seed + i).collect();
    run_batch(params, &Alc::new(alc), &seeds, threads.unwrap_or_else(default_threads), &opts).into_iter().map(|e| e.metrics).collect()
}

fn print_header() {
    println!("| policy | success | td s | Wd (sensed units m) | Md weighed kg | true kg | valve saturated | failures |");
    println!("|---|---|---|---|---|---|---|---|");
}

fn print_row(policy: &str, digs: &[DigMetrics], force_scale: f64) {
    let s = Summary::of(digs);
    let unit = if force_scale == 1.0 { 1e3 } else { 1e6 };
    let mut failures = std::collections::BTreeMap::<String, usize>::new();
    for d in digs.iter().filter(|d| d.outcome != Outcome::Success) {
        *failures.entry(d.outcome.to_string()).or_default() += 1;
    }
    let failures: Vec<String> = failures.into_iter().map(|(k, v)| format!("{v} {k}")).collect();
    let stat = |st: Stat, scale: f64, digits: usize| {
        if st.n == 0 { "-".to_string() } else { format!("{:.*} ± {:.*}", digits, st.mean / scale, digits, st.sd / scale) }
    };
    println!(
        "| {policy} | {:.0} % | {} | {} {} | {} | {} | {:.0} % | {} |",
        100.0 * s.success_rate,
        stat(s.dig_time_s, 1.0, 2),
        stat(s.dig_work, unit, 1),
        if unit == 1e3 { "kJ" } else { "MJ" },
        stat(s.payload_weighed_kg, 1.0, 0),
        stat(s.payload_true_kg, 1.0, 0),
        100.0 * s.saturation_fraction.mean,
        if failures.is_empty() { "-".to_string() } else { failures.join(", ") }
    );
}

fn to_csv(policy: &str, digs: &[DigMetrics]) -> String {
    let mut out = format!("{CSV_HEADER}\n");
    for d in digs {
        out += &csv_row(policy, d);
        out.push('\n');
    }
    out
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
