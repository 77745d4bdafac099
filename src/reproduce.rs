//! `loader-gym reproduce`: the field study's experiments as a report folder.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use loader_gym_episode::default_threads;
use loader_gym_plant::{CONFIG_FILE_LIMIT_BYTES, read_text_file};
use loader_gym_report::{Study, study, write_report};

/// What the command line sets over the study's own.
pub struct Overrides {
    /// Digs per variant.
    pub episodes: Option<u64>,
    /// First seed.
    pub seed: Option<u64>,
    /// The plant's physics step [s].
    pub physics_step_s: Option<f64>,
}

/// Runs the study (built in, or from `config`) and writes its report to `out`.
pub fn reproduce(
    out: PathBuf,
    Overrides { episodes, seed, physics_step_s }: Overrides,
    config: Option<PathBuf>,
    only: Vec<String>,
    print_config: bool,
    threads: Option<usize>,
) -> Result<()> {
    let mut st = match &config {
        Some(f) => {
            let text = read_text_file(f, CONFIG_FILE_LIMIT_BYTES).with_context(|| format!("reading {}", f.display()))?;
            toml::from_str::<Study>(&text).with_context(|| format!("parsing {}", f.display()))?
        }
        None => study(40),
    };
    if let Some(n) = episodes {
        st.episodes = n;
    }
    if let Some(s) = seed {
        st.seed = s;
    }
    if physics_step_s.is_some() {
        st.physics_step_s = physics_step_s;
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
    Ok(())
}
