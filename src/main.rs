//! The `loader-gym` command line: parse the arguments, call the domain crates, print.
//! One file per command; this one holds the argument definitions and the dispatch.

mod calibrate;
mod compare;
mod lifeline;
mod presets;
mod reproduce;
mod run;
mod serve;

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};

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
        /// Worker threads, 1 to 1024 (default: all cores).
        #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1024))]
        threads: Option<usize>,
        /// The plant's physics step [s], 0.0005 to 0.005 (overrides the config file's;
        /// default each machine's own: R520S 0.002, ST14 0.005).
        #[arg(long)]
        physics_step_s: Option<f64>,
    },
    /// Serve environments over gRPC until SIGINT or SIGTERM.
    Serve(Box<serve::ServeArgs>),
    /// One configuration: a policy on a machine and pile, summarised, optionally as CSV.
    Run(run::RunArgs),
    /// Two policies on the same seeds (the evaluation protocol's by default), compared
    /// with paired 95 % bootstrap intervals, into a report folder.
    Compare(compare::CompareArgs),
    /// The comparison report from a digs CSV another client wrote (the Python client's compare).
    CompareReport(compare::CompareReportArgs),
    /// Print the evaluation protocol (seeds, digs, statistics) as JSON.
    Protocol(compare::ProtocolArgs),
    /// Print the env revisions (what each changed, every family's knobs) as Markdown.
    Revisions,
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
    /// Calibrate the reduced pile against the rock pile (or the multiscale pile): the
    /// same digs on both, the reduced pile refitted, a Markdown report with the field's
    /// figures beside them and a force-profile figure.
    Calibrate {
        /// Machine preset (its field-study pile unless --pile).
        #[arg(long, default_value = "st14")]
        machine: String,
        /// Pile preset.
        #[arg(long)]
        pile: Option<String>,
        /// The pile model to calibrate against: rocks, or multiscale (experimental).
        #[arg(long, default_value = "rocks")]
        against: String,
        /// The multiscale pile's coarse layer: rapier (the default) or spheres.
        #[arg(long)]
        coarse_solver: Option<String>,
        /// The multiscale pile's fragments as a factor on the field's sizes (default 1).
        #[arg(long)]
        body_size_scale: Option<f64>,
        /// Digs per policy (seeds 1..=N), 1 to 10,000.
        #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u64).range(1..=10_000))]
        episodes: u64,
        /// Report folder (the committed reports are in docs/calibration; writing there
        /// replaces them, so say so with --out docs/calibration).
        #[arg(long, default_value = "reports/calibration")]
        out: PathBuf,
        /// Worker threads, 1 to 1024 (default: all cores).
        #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1024))]
        threads: Option<usize>,
    },
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Cmd::Reproduce { out, episodes, seed, config, only, print_config, threads, physics_step_s } => {
            reproduce::reproduce(out, reproduce::Overrides { episodes, seed, physics_step_s }, config, only, print_config, threads)
        }
        Cmd::Serve(args) => serve::serve(*args),
        Cmd::Run(args) => run::run(args),
        Cmd::Compare(args) => compare::compare(args),
        Cmd::CompareReport(args) => compare::compare_report(args),
        Cmd::Protocol(args) => compare::protocol(args),
        Cmd::Revisions => {
            print!("{}", loader_gym_server::gym::revisions_markdown());
            Ok(())
        }
        Cmd::Preset { name } => presets::preset(&name),
        Cmd::PolicyPreset { machine, policy } => presets::policy_preset(&machine, &policy),
        Cmd::CheckConfig { file } => presets::check_config(&file),
        Cmd::Calibrate { machine, pile, against, coarse_solver, body_size_scale, episodes, out, threads } => {
            let layer = calibrate::Layer { coarse_solver, body_size_scale };
            calibrate::calibrate(&machine, pile, &against, layer, episodes, out, threads)
        }
    }
}
