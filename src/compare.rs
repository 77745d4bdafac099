//! `loader-gym compare`: two policies (built-in presets or policy TOML files) on one
//! machine and pile, dug on the same seeds (the evaluation protocol's by default),
//! compared with paired bootstrap intervals into a report folder; and
//! `compare-report`, the same report from a digs CSV another client wrote (the
//! Python client's `compare`), and `protocol`, the protocol as JSON.

use std::path::PathBuf;

use anyhow::{Context as _, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use loader_gym_controllers::{Alc, DigMetrics, work_unit};
use loader_gym_episode::{EpisodeOptions, StudySetup, default_threads, run_batch, run_episode};
use loader_gym_plant::read_text_file;
use loader_gym_report::compare::protocol::{
    EVALUATION_DIGS, FIRST_EVALUATION_SEED, PROTOCOL_VERSION, PROTOCOL_VERSIONS, Protocol, protocol_json, unknown_version,
};
use loader_gym_report::compare::{Context, Dig, Side, TracePoint, digs_format, markdown_table, read_sides, write_comparison};

use crate::run::{plant_params, policy_params};

/// The most a digs or traces CSV may hold [bytes]: 1 GiB, over 2,000 times the
/// protocol's 100 digs with every trace.
const CSV_FILE_LIMIT_BYTES: u64 = 1 << 30;

/// Arguments of `compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Machine preset (r520s, st14).
    #[arg(long, default_value = "st14")]
    machine: String,
    /// Pile preset (default: the machine's field-study pile).
    #[arg(long)]
    pile: Option<String>,
    /// Side a: a built-in policy (case1, case2, case3, saturated, operator, expert) or a policy TOML file.
    #[arg(long)]
    a: String,
    /// Side b: a built-in policy or a policy TOML file.
    #[arg(long)]
    b: String,
    /// The env revision whose plant knobs the digs use; 0 for the latest.
    #[arg(long, default_value_t = 0)]
    revision: u32,
    /// Digs (default: the protocol's 100).
    #[arg(long)]
    digs: Option<u64>,
    /// First seed (default: the protocol's first evaluation seed, 1000000).
    #[arg(long)]
    seed: Option<u64>,
    /// Report folder.
    #[arg(long, default_value = "reports/compare")]
    out: PathBuf,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1024))]
    threads: Option<usize>,
    /// The evaluation protocol's version: 2 scores productivity over the cycle, 1
    /// payload per second of dig (kept bit for bit).
    #[arg(long, default_value_t = PROTOCOL_VERSION)]
    protocol: u32,
    /// Protocol v2's cycle overhead per attempt for a site's own cycle [s] (default:
    /// the machine's, see `loader-gym protocol`).
    #[arg(long)]
    cycle_s: Option<f64>,
}

/// Arguments of `protocol`.
#[derive(Debug, Args)]
pub struct ProtocolArgs {
    /// The version to print.
    #[arg(long, default_value_t = PROTOCOL_VERSION)]
    protocol: u32,
}

/// Arguments of `compare-report`.
#[derive(Debug, Args)]
pub struct CompareReportArgs {
    /// The digs CSV (header: side,label,seed,success,...; sides a and b on the same seeds).
    #[arg(long)]
    digs: PathBuf,
    /// The traces CSV (side,seed,time_s,bucket_command,payload_true_kg).
    #[arg(long)]
    traces: Option<PathBuf>,
    /// What was compared (an env id), for the heading.
    #[arg(long)]
    subject: String,
    /// The machine (for Wd's unit and its cycle).
    #[arg(long)]
    machine: String,
    /// The pile (for the bucket's rated load; default: the machine's field-study pile).
    #[arg(long)]
    pile: Option<String>,
    /// Report folder.
    #[arg(long)]
    out: PathBuf,
    /// The evaluation protocol's version (1 or 2).
    #[arg(long, default_value_t = PROTOCOL_VERSION)]
    protocol: u32,
    /// Protocol v2's cycle overhead per attempt [s] (default: the machine's).
    #[arg(long)]
    cycle_s: Option<f64>,
}

/// A side from a preset name or a TOML file.
fn side_policy(machine: &str, spec: &str) -> Result<(String, loader_gym_controllers::AlcParams)> {
    let path = PathBuf::from(spec);
    if spec.ends_with(".toml") || path.is_file() {
        let label = path.file_stem().map_or(spec.to_string(), |s| s.to_string_lossy().into_owned());
        Ok((label, policy_params(Some(&path), machine, "", &[])?))
    } else {
        Ok((spec.to_string(), policy_params(None, machine, spec, &[])?))
    }
}

/// Runs both sides on the seeds, writing each chunk's digs to `digs.csv` as it
/// finishes (an interrupted comparison keeps them), then the report.
pub fn compare(c: CompareArgs) -> Result<()> {
    let setup = StudySetup::named(&c.machine).with_context(|| format!("--machine {}: allowed r520s, st14", c.machine))?;
    let pile = c.pile.clone().unwrap_or_else(|| setup.pile.to_string());
    let params = plant_params(None, &c.machine, &pile, c.revision)?;
    let (la, pa) = side_policy(&c.machine, &c.a)?;
    let (lb, pb) = side_policy(&c.machine, &c.b)?;
    for (name, p) in [("--a", &pa), ("--b", &pb)] {
        p.validate_for(name, &params.machine)?;
    }
    if la == lb {
        bail!("--a and --b are both labelled {la:?}: compare two different policies");
    }
    let digs = c.digs.unwrap_or(EVALUATION_DIGS);
    if !(1..=100_000).contains(&digs) {
        bail!("--digs {digs}: allowed 1 to 100000");
    }
    let first = c.seed.unwrap_or(FIRST_EVALUATION_SEED);
    let seeds: Vec<u64> = (0..digs).map(|i| first + i).collect();
    let threads = c.threads.unwrap_or_else(default_threads);
    let protocol = Protocol::of(c.protocol, &params.machine, &params.pile, c.cycle_s).map_err(anyhow::Error::msg)?;
    let v1 = protocol == Protocol::V1;
    let (header, line) = digs_format(v1);
    std::fs::create_dir_all(&c.out).with_context(|| format!("creating {}", c.out.display()))?;
    let partial = c.out.join("digs.csv");
    let mut csv = format!("{header}\n");
    let bar = ProgressBar::new(2 * digs);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} digs {msg}").expect("static template"));
    let mut sides = [Side { label: la.clone(), ..Default::default() }, Side { label: lb.clone(), ..Default::default() }];
    let policies = [Alc::new(pa), Alc::new(pb)];
    let opts = |p: &Alc| EpisodeOptions {
        control_period_s: p.params().control_period_s,
        time_limit_s: setup.episode_time_limit_s,
        record_trace: false,
        randomisation: None,
    };
    for chunk in seeds.chunks(25) {
        let mut done: Vec<Vec<DigMetrics>> = Vec::new();
        for (k, p) in policies.iter().enumerate() {
            bar.set_message(sides[k].label.clone());
            done.push(run_batch(&params, p, chunk, threads, &opts(p)).into_iter().map(|e| e.metrics).collect());
            bar.inc(chunk.len() as u64);
        }
        for (x, y) in done[0].iter().zip(&done[1]) {
            let (x, y) = (Dig::from(x), Dig::from(y));
            csv += &format!("{}\n{}\n", line("a", &la, &x), line("b", &lb, &y));
            sides[0].digs.push(x);
            sides[1].digs.push(y);
        }
        std::fs::write(&partial, &csv).with_context(|| format!("writing {}", partial.display()))?;
    }
    bar.finish_and_clear();
    // Each side's median dig again, traced, for the figure.
    for (k, p) in policies.iter().enumerate() {
        if let Some(seed) = sides[k].median_seed() {
            let trace = run_episode(&params, p, seed, &EpisodeOptions { record_trace: true, ..opts(p) }).trace;
            sides[k].traces.push((seed, trace.iter().map(TracePoint::from).collect()));
        }
    }
    let ctx = Context {
        subject: format!(
            "{} on {}, env revision {}",
            params.machine.name,
            params.pile.name,
            loader_gym_server::gym::revision("--revision", c.revision)?.number
        ),
        work_unit: work_unit(params.machine.sensors.force_scale),
        protocol,
    };
    let [a, b] = &sides;
    let (_, rows) = write_comparison(&c.out, &ctx, a, b).map_err(anyhow::Error::msg)?;
    println!("{} against {} on {}, {digs} digs, seeds {} to {}\n", la, lb, ctx.subject, seeds[0], seeds[seeds.len() - 1]);
    println!("{}", markdown_table(&rows, &la, &lb));
    println!("report: {}", c.out.join("report.md").display());
    Ok(())
}

/// The report from a digs CSV written elsewhere.
pub fn compare_report(c: CompareReportArgs) -> Result<()> {
    let machine = loader_gym_plant::machine_preset(&c.machine).with_context(|| format!("--machine {}: allowed r520s, st14", c.machine))?;
    let digs = read_text_file(&c.digs, CSV_FILE_LIMIT_BYTES).with_context(|| format!("reading {}", c.digs.display()))?;
    let traces = match &c.traces {
        Some(p) => Some(read_text_file(p, CSV_FILE_LIMIT_BYTES).with_context(|| format!("reading {}", p.display()))?),
        None => None,
    };
    let setup = StudySetup::named(&c.machine).with_context(|| format!("--machine {}: allowed r520s, st14", c.machine))?;
    let pile_name = c.pile.clone().unwrap_or_else(|| setup.pile.to_string());
    let pile = loader_gym_plant::pile_preset(&pile_name)
        .with_context(|| format!("--pile {pile_name}: allowed {}", loader_gym_plant::PILE_PRESETS.join(", ")))?;
    let protocol = Protocol::of(c.protocol, &machine, &pile, c.cycle_s).map_err(anyhow::Error::msg)?;
    let (a, b) = read_sides(&c.digs.display().to_string(), &digs, traces.as_deref())?;
    let ctx = Context { subject: c.subject, work_unit: work_unit(machine.sensors.force_scale), protocol };
    let (_, rows) = write_comparison(&c.out, &ctx, &a, &b).map_err(anyhow::Error::msg)?;
    println!("{}", markdown_table(&rows, &a.label, &b.label));
    Ok(())
}

/// Prints an evaluation protocol as JSON.
pub fn protocol(p: ProtocolArgs) -> Result<()> {
    if !PROTOCOL_VERSIONS.contains(&p.protocol) {
        bail!(unknown_version(p.protocol));
    }
    println!("{}", protocol_json(p.protocol));
    Ok(())
}
