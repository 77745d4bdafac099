//! `loader-gym serve`: the gRPC server's limits from flags and a TOML file, logging
//! to stderr, and `loader_gym_server::run` on a tokio runtime until SIGINT or SIGTERM.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use loader_gym_server::{Limits, shutdown_signal};

/// Arguments of `serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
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

/// Serves until a shutdown signal.
pub fn serve(a: ServeArgs) -> Result<()> {
    let file: ServeFile = match &a.config {
        Some(f) => toml::from_str(&std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?)
            .with_context(|| format!("parsing {}", f.display()))?,
        None => ServeFile::default(),
    };
    let d = Limits::default();
    let idle = a.idle_timeout_s.or(file.idle_timeout_s).unwrap_or(d.idle_timeout.as_secs_f64());
    if !(idle.is_finite() && idle > 0.0 && idle <= 86_400.0) {
        bail!("idle_timeout_s = {idle}: allowed (0, 86400]");
    }
    let limits = Limits {
        max_envs: a.max_envs.or(file.max_envs).unwrap_or(d.max_envs),
        max_batch: a.max_batch.or(file.max_batch).unwrap_or(d.max_batch),
        max_message_bytes: a.max_message_bytes.or(file.max_message_bytes).unwrap_or(d.max_message_bytes),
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
    let addr = if a.config.is_some() && a.listen == "127.0.0.1:50051" { file.listen.unwrap_or(a.listen) } else { a.listen };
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
        loader_gym_server::run(listener, shutdown_signal(), limits).await?;
        anyhow::Ok(())
    })
}
