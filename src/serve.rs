//! `loader-gym serve`: the server's limits, TLS and tokens from flags and a TOML
//! file (flags win), checked with errors that name the field and its range; logging
//! to stderr; `loader_gym_server::run` on a tokio runtime until SIGINT or SIGTERM,
//! or until a lifeline (`--parent-pid`, `--exit-with-stdin`) ends.
//!
//! A non-loopback address needs TLS and a token file unless `--insecure` says the
//! network is trusted: without them anyone who can reach the port can run and read
//! anyone's envs, and every byte crosses the network in clear.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Args;
use loader_gym_server::{Limits, ServeConfig, TlsFiles, Tokens, shutdown_signal};

/// Settings given by flag or by the TOML file; every one is optional in both.
#[derive(Debug, Default, Args, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// Listen address [default 127.0.0.1:50051].
    #[arg(long)]
    listen: Option<String>,
    /// Envs alive at once, over all handles [default 4096].
    #[arg(long)]
    max_envs: Option<usize>,
    /// Envs per handle [default 1024].
    #[arg(long)]
    max_batch: Option<usize>,
    /// Largest gRPC message [bytes, default 64 MiB].
    #[arg(long)]
    max_message_bytes: Option<usize>,
    /// Free handles unused this long [s, default 600].
    #[arg(long)]
    idle_timeout_s: Option<f64>,
    /// Envs one principal (token) may hold at once [default 2048].
    #[arg(long)]
    max_envs_per_client: Option<usize>,
    /// Memory the envs may take, by the server's estimates [MiB, default 8192].
    #[arg(long)]
    memory_budget_mb: Option<u64>,
    /// Evaluate calls running at once [default 4].
    #[arg(long)]
    max_evaluates: Option<usize>,
    /// Episodes of running Evaluate calls, in all [default 1000000].
    #[arg(long)]
    max_evaluate_episodes: Option<u64>,
    /// Open client connections [default 256].
    #[arg(long)]
    max_connections: Option<usize>,
    /// Open client connections from one IP address, at most max_connections [default 128].
    #[arg(long)]
    max_connections_per_peer: Option<usize>,
    /// Concurrent calls per connection [default 64].
    #[arg(long)]
    max_streams_per_connection: Option<u32>,
    /// A new connection must complete its handshake within this [s, default 10].
    #[arg(long)]
    handshake_timeout_s: Option<f64>,
    /// HTTP/2 ping interval [s, default 10].
    #[arg(long)]
    keepalive_interval_s: Option<f64>,
    /// A ping unanswered this long closes the connection [s, default 20].
    #[arg(long)]
    keepalive_timeout_s: Option<f64>,
    /// Longest unary call [s, default 600].
    #[arg(long)]
    request_timeout_s: Option<f64>,
    /// Handles of a closed connection are freed after this [s, default 30].
    #[arg(long)]
    orphan_grace_s: Option<f64>,
    /// On shutdown, open streams get this long before UNAVAILABLE [s, default 5].
    #[arg(long)]
    shutdown_grace_s: Option<f64>,
    /// Heavy env jobs at once [default: one per core].
    #[arg(long)]
    compute_threads: Option<usize>,
    /// Threads that answer calls (the async runtime's workers), 1 to 1024 [default:
    /// one per core]. Light calls (a single env's step) run on them; heavy env work
    /// runs on the compute threads.
    #[arg(long)]
    io_threads: Option<usize>,
    /// Niceness of the threads that run env work, 0 to 19 [default 19]: below the
    /// priority of the threads that answer calls, so light calls are answered at once
    /// while every core computes. On a machine whose other processes are busy too,
    /// 19 gives env work a small share of the CPU against them; lower it there.
    #[arg(long)]
    compute_nice: Option<i32>,
    /// Bearer tokens, one `NAME TOKEN` per line; calls without one are UNAUTHENTICATED.
    #[arg(long)]
    token_file: Option<PathBuf>,
    /// The server's TLS certificate chain (PEM).
    #[arg(long)]
    tls_cert: Option<PathBuf>,
    /// The TLS certificate's private key (PEM).
    #[arg(long)]
    tls_key: Option<PathBuf>,
    /// Require client certificates signed by this CA (PEM).
    #[arg(long)]
    tls_client_ca: Option<PathBuf>,
    /// Serve a non-loopback address without TLS or tokens (a trusted network only).
    #[arg(long)]
    #[serde(default)]
    insecure: bool,
}

/// Arguments of `serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// A server TOML file with any of the settings below (snake_case keys); flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
    #[command(flatten)]
    flags: Settings,
    /// Exit when this process is no longer the parent (for a server started by a
    /// program for its own use: it ends when that program does, however it ends).
    #[arg(long)]
    parent_pid: Option<u32>,
    /// Exit when standard input reaches end of file (the starting program's pipe closed).
    #[arg(long)]
    exit_with_stdin: bool,
}

macro_rules! merge {
    ($a:expr, $b:expr; $($f:ident),*) => {
        Settings { $($f: $a.$f.or($b.$f),)* insecure: $a.insecure || $b.insecure }
    };
}

/// A duration setting in [lo, hi] seconds. The lower bounds are what the server can
/// honour: a timer shorter than a scheduler tick, or keepalive pings more often than
/// a second (which peers answer with GOAWAY), would be accepted and not kept.
fn secs(name: &str, v: Option<f64>, default: Duration, (lo, hi): (f64, f64)) -> Result<Duration> {
    let Some(s) = v else { return Ok(default) };
    if !(s.is_finite() && s >= lo && s <= hi) {
        // Scientific notation where plain would be hundreds of digits (1e-300).
        let shown = if s != 0.0 && s.is_finite() && !(1e-3..1e9).contains(&s.abs()) { format!("{s:e}") } else { s.to_string() };
        bail!("{name} = {shown}: allowed [{lo}, {hi}] seconds");
    }
    Ok(Duration::from_secs_f64(s))
}

/// A count setting in [1, hi].
fn count<T: Copy + Into<u64> + std::fmt::Display>(name: &str, v: Option<T>, default: T, hi: u64) -> Result<T> {
    let Some(n) = v else { return Ok(default) };
    if n.into() == 0 || n.into() > hi {
        bail!("{name} = {n}: allowed 1 to {hi}");
    }
    Ok(n)
}

fn usize_count(name: &str, v: Option<usize>, default: usize, hi: u64) -> Result<usize> {
    count(name, v.map(|n| n as u64), default as u64, hi).map(|n| n as usize)
}

/// The largest message [bytes]: at least 64 KiB, so that a spec, an error or a
/// one-env step always fits; at most 1 GiB.
fn message_bytes(v: Option<usize>, default: usize) -> Result<usize> {
    let n = v.unwrap_or(default);
    if !(64 << 10..=1 << 30).contains(&n) {
        bail!("max_message_bytes = {n}: allowed {} to {}", 64 << 10, 1u64 << 30);
    }
    Ok(n)
}

fn read(name: &str, p: &Path) -> Result<Vec<u8>> {
    std::fs::read(p).with_context(|| format!("{name} = {}: cannot read it", p.display()))
}

/// The listen address, limits, TLS and tokens the settings ask for.
fn config_of(s: &Settings) -> Result<(String, ServeConfig)> {
    let d = Limits::default();
    let memory_mb = count("memory_budget_mb", s.memory_budget_mb, d.memory_budget_bytes >> 20, 1 << 24)?;
    let limits = Limits {
        max_envs: usize_count("max_envs", s.max_envs, d.max_envs, 1 << 20)?,
        max_batch: usize_count("max_batch", s.max_batch, d.max_batch, 1 << 16)?,
        max_message_bytes: message_bytes(s.max_message_bytes, d.max_message_bytes)?,
        idle_timeout: secs("idle_timeout_s", s.idle_timeout_s, d.idle_timeout, (1.0, 86_400.0))?,
        max_envs_per_client: usize_count("max_envs_per_client", s.max_envs_per_client, d.max_envs_per_client, 1 << 20)?,
        memory_budget_bytes: memory_mb << 20,
        max_evaluates: usize_count("max_evaluates", s.max_evaluates, d.max_evaluates, 1024)?,
        max_evaluate_episodes: count("max_evaluate_episodes", s.max_evaluate_episodes, d.max_evaluate_episodes, 1 << 32)?,
        max_connections: usize_count("max_connections", s.max_connections, d.max_connections, 1 << 16)?,
        max_connections_per_peer: usize_count(
            "max_connections_per_peer",
            s.max_connections_per_peer,
            d.max_connections_per_peer.min(s.max_connections.unwrap_or(d.max_connections)),
            1 << 16,
        )?,
        max_streams_per_connection: count(
            "max_streams_per_connection",
            s.max_streams_per_connection,
            d.max_streams_per_connection,
            1 << 16,
        )?,
        handshake_timeout: secs("handshake_timeout_s", s.handshake_timeout_s, d.handshake_timeout, (0.1, 600.0))?,
        keepalive_interval: secs("keepalive_interval_s", s.keepalive_interval_s, d.keepalive_interval, (1.0, 3600.0))?,
        keepalive_timeout: secs("keepalive_timeout_s", s.keepalive_timeout_s, d.keepalive_timeout, (1.0, 3600.0))?,
        request_timeout: secs("request_timeout_s", s.request_timeout_s, d.request_timeout, (0.1, 86_400.0))?,
        orphan_grace: secs("orphan_grace_s", s.orphan_grace_s, d.orphan_grace, (0.1, 86_400.0))?,
        shutdown_grace: secs("shutdown_grace_s", s.shutdown_grace_s, d.shutdown_grace, (0.1, 3600.0))?,
    };
    if limits.max_connections_per_peer > limits.max_connections {
        bail!("max_connections_per_peer = {}: allowed 1 to max_connections ({})", limits.max_connections_per_peer, limits.max_connections);
    }
    if limits.max_batch > limits.max_envs {
        bail!("max_batch = {}: allowed 1 to max_envs ({})", limits.max_batch, limits.max_envs);
    }
    // 0 asks the server for one per core.
    let compute_slots = usize_count("compute_threads", s.compute_threads, 0, 1024)?;
    let tokens = match &s.token_file {
        Some(p) => {
            let text =
                String::from_utf8(read("token_file", p)?).map_err(|_| anyhow::anyhow!("token_file = {}: not UTF-8 text", p.display()))?;
            Some(Tokens::parse(&text).map_err(|e| anyhow::anyhow!("token_file = {}: {e}", p.display()))?)
        }
        None => None,
    };
    let tls = match (&s.tls_cert, &s.tls_key) {
        (Some(c), Some(k)) => Some(TlsFiles {
            cert_pem: read("tls_cert", c)?,
            key_pem: read("tls_key", k)?,
            client_ca_pem: s.tls_client_ca.as_deref().map(|p| read("tls_client_ca", p)).transpose()?,
        }),
        (None, None) if s.tls_client_ca.is_some() => bail!("tls_client_ca: needs tls_cert and tls_key"),
        (None, None) => None,
        _ => bail!("tls_cert and tls_key: give both or neither"),
    };
    let compute_nice = s.compute_nice.unwrap_or(loader_gym_server::DEFAULT_COMPUTE_NICE);
    if !(0..=19).contains(&compute_nice) {
        bail!("compute_nice = {compute_nice}: allowed 0 to 19");
    }
    let listen = s.listen.clone().unwrap_or_else(|| "127.0.0.1:50051".into());
    Ok((listen, ServeConfig { limits, tls, tokens, compute_slots, compute_nice }))
}

/// The async runtime's worker threads the settings ask for (default one per core).
fn io_threads_of(s: &Settings) -> Result<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    usize_count("io_threads", s.io_threads, cores, 1024)
}

/// Why a bound address may not serve as configured, if it may not.
fn exposure(addr: SocketAddr, c: &ServeConfig, insecure: bool) -> Option<String> {
    if addr.ip().is_loopback() || insecure {
        return None;
    }
    let missing: Vec<&str> = [("TLS (--tls-cert, --tls-key)", c.tls.is_none()), ("a token file (--token-file)", c.tokens.is_none())]
        .iter()
        .filter(|(_, m)| *m)
        .map(|(w, _)| *w)
        .collect();
    (!missing.is_empty()).then(|| {
        format!(
            "listen = {addr}: a non-loopback address needs {}; without them anyone who reaches the port can run and read every client's envs in clear. \
             Give them, listen on 127.0.0.1, or pass --insecure on a trusted network",
            missing.join(" and ")
        )
    })
}

/// Serves until a shutdown signal.
pub fn serve(a: ServeArgs) -> Result<()> {
    let file: Settings = match &a.config {
        Some(f) => toml::from_str(
            &loader_gym_plant::read_text_file(f, loader_gym_plant::CONFIG_FILE_LIMIT_BYTES)
                .with_context(|| format!("reading {}", f.display()))?,
        )
        .with_context(|| format!("parsing {}", f.display()))?,
        None => Settings::default(),
    };
    let s = merge!(a.flags, file; listen, max_envs, max_batch, max_message_bytes, idle_timeout_s, max_envs_per_client, memory_budget_mb,
        max_evaluates, max_evaluate_episodes, max_connections, max_connections_per_peer, max_streams_per_connection, handshake_timeout_s, keepalive_interval_s,
        keepalive_timeout_s, request_timeout_s, orphan_grace_s, shutdown_grace_s, compute_threads, io_threads, compute_nice, token_file, tls_cert, tls_key, tls_client_ca);
    let (addr, config) = config_of(&s)?;
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()))
        .init();
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(io_threads_of(&s)?).enable_all().build()?;
    let grace = config.limits.shutdown_grace;
    let served = rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(&addr).await.with_context(|| format!("listening on {addr}"))?;
        let bound = listener.local_addr()?;
        if let Some(why) = exposure(bound, &config, s.insecure) {
            bail!(why);
        }
        tracing::info!(address = %bound, limits = ?config.limits, tls = config.tls.is_some(), tokens = config.tokens.as_ref().map_or(0, |t| t.len()), "serving loader-gym");
        // The first line on stdout names the bound address (useful with port 0).
        println!("listening on {bound}");
        let (parent_pid, with_stdin) = (a.parent_pid, a.exit_with_stdin);
        let shutdown = async move {
            tokio::select! {
                _ = shutdown_signal() => {},
                _ = crate::lifeline::ended(parent_pid, with_stdin) => {},
            }
            stop_by(grace + EXIT_AFTER_GRACE);
        };
        loader_gym_server::run(listener, shutdown, config).await?;
        anyhow::Ok(())
    });
    // Env work still running on the blocking pool (a rock pile being built) is not
    // waited for: the streams it served have ended.
    rt.shutdown_timeout(Duration::from_millis(200));
    served
}

/// How long after the shutdown grace the process exits whatever is still running [s].
const EXIT_AFTER_GRACE: Duration = Duration::from_secs(4);

/// Ends the process `after` from now unless it has ended by then: a reset or a step
/// computing on an answering thread cannot hold a shutdown past its bound.
fn stop_by(after: Duration) {
    std::thread::spawn(move || {
        std::thread::sleep(after);
        tracing::warn!(after_s = after.as_secs_f64(), "work still running after the shutdown grace; exiting");
        std::process::exit(0);
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_public_address_needs_tls_and_tokens_unless_insecure() {
        let (_, c) = config_of(&Settings::default()).unwrap();
        let public: SocketAddr = "0.0.0.0:50051".parse().unwrap();
        let why = exposure(public, &c, false).unwrap();
        assert!(why.contains("TLS") && why.contains("token file") && why.contains("--insecure"), "{why}");
        assert!(exposure(public, &c, true).is_none());
        assert!(exposure("127.0.0.1:1".parse().unwrap(), &c, false).is_none());
        assert!(exposure("[::1]:1".parse().unwrap(), &c, false).is_none());
    }

    #[test]
    fn settings_out_of_range_name_the_field_and_range() {
        let bad = |s: Settings| config_of(&s).unwrap_err().to_string();
        assert_eq!(
            bad(Settings { shutdown_grace_s: Some(-1.0), ..Default::default() }),
            "shutdown_grace_s = -1: allowed [0.1, 3600] seconds"
        );
        assert_eq!(
            bad(Settings { max_connections: Some(8), max_connections_per_peer: Some(9), ..Default::default() }),
            "max_connections_per_peer = 9: allowed 1 to max_connections (8)"
        );
        let (_, c) = config_of(&Settings { max_connections: Some(8), ..Default::default() }).unwrap();
        assert_eq!(c.limits.max_connections_per_peer, 8, "the default share is 128, within the cap");
        // Values the server would accept and not honour.
        for (s, want) in [
            (
                Settings { keepalive_interval_s: Some(1e-300), ..Default::default() },
                "keepalive_interval_s = 1e-300: allowed [1, 3600] seconds",
            ),
            (
                Settings { request_timeout_s: Some(1e-300), ..Default::default() },
                "request_timeout_s = 1e-300: allowed [0.1, 86400] seconds",
            ),
            (Settings { handshake_timeout_s: Some(0.01), ..Default::default() }, "handshake_timeout_s = 0.01: allowed [0.1, 600] seconds"),
            (Settings { max_message_bytes: Some(1), ..Default::default() }, "max_message_bytes = 1: allowed 65536 to 1073741824"),
        ] {
            assert_eq!(bad(s), want);
        }
        assert_eq!(bad(Settings { max_envs_per_client: Some(0), ..Default::default() }), "max_envs_per_client = 0: allowed 1 to 1048576");
        assert!(bad(Settings { tls_cert: Some("c.pem".into()), ..Default::default() }).contains("both or neither"));
        assert!(bad(Settings { compute_threads: Some(0), ..Default::default() }).contains("compute_threads = 0"));
        let io = |n| io_threads_of(&Settings { io_threads: n, ..Default::default() });
        assert_eq!(io(Some(0)).unwrap_err().to_string(), "io_threads = 0: allowed 1 to 1024");
        assert_eq!(io(Some(2000)).unwrap_err().to_string(), "io_threads = 2000: allowed 1 to 1024");
        assert_eq!(io(Some(3)).unwrap(), 3);
        assert!(io(None).unwrap() >= 1);
    }
}
