//! `loader-gym reproduce`: the field study's experiments as a report folder.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use loader_gym_episode::default_threads;
use loader_gym_report::{Study, study, write_report};

/// Runs the study (built in, or from `config`) and writes its report to `out`.
pub fn reproduce(
    out: PathBuf,
    episodes: Option<u64>,
    seed: Option<u64>,
    config: Option<PathBuf>,
    only: Vec<String>,
    print_config: bool,
    threads: Option<usize>,
) -> Result<()> {
    let mut st = match &config {
        Some(f) => {
            let text = std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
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
