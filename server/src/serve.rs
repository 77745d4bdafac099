//! Running the server: `run(listener, shutdown, config)` is what `loader-gym serve`
//! calls after parsing its flags, and what tests call on 127.0.0.1:0.
//!
//! Shutdown drains: when `shutdown` resolves, health turns NOT_SERVING, new work is
//! refused with UNAVAILABLE, running Evaluates stop, open Sessions end with
//! UNAVAILABLE after the grace period; then connections close gracefully, and at
//! the latest `HARD_STOP` after the grace `run` returns regardless.

use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;
use std::time::Duration;

use tokio::net::TcpListener;
use tokio::sync::watch;
use tonic::transport::{Certificate, Identity, ServerTlsConfig};

use crate::conn::{Acceptor, FirstCalls};
use crate::dm::DmEnvRpc;
use crate::dm::pb::environment_server::EnvironmentServer;
use crate::gate::Gate;
use crate::limits::Limits;
use crate::pb;
use crate::pb::loader_gym_server::LoaderGymServer;
use crate::registry::Registry;
use crate::service::{ServerState, Service};
use crate::tokens::Tokens;

/// After the grace, connections get this long to close before `run` returns.
const HARD_STOP: Duration = Duration::from_secs(5);

/// TLS material, PEM encoded.
#[derive(Clone)]
pub struct TlsFiles {
    /// The server's certificate chain.
    pub cert_pem: Vec<u8>,
    /// Its private key.
    pub key_pem: Vec<u8>,
    /// When set, clients must present a certificate this CA signed.
    pub client_ca_pem: Option<Vec<u8>>,
}

impl std::fmt::Debug for TlsFiles {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TlsFiles").field("client_certificates", &self.client_ca_pem.is_some()).finish()
    }
}

/// Niceness of the compute threads unless configured (see `priority`).
pub const DEFAULT_COMPUTE_NICE: i32 = 19;

/// Everything `run` needs besides the listener.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    /// What the server admits.
    pub limits: Limits,
    /// TLS, when set.
    pub tls: Option<TlsFiles>,
    /// Bearer tokens, when set; without them every caller is `anonymous`.
    pub tokens: Option<Tokens>,
    /// Heavy env jobs at once (0: one per core).
    pub compute_slots: usize,
    /// Niceness of the threads that run env work (0 to 19): above the async workers'
    /// 0, so a light call is answered while every core computes.
    pub compute_nice: i32,
}

impl Default for ServeConfig {
    fn default() -> Self {
        ServeConfig { limits: Limits::default(), tls: None, tokens: None, compute_slots: 0, compute_nice: DEFAULT_COMPUTE_NICE }
    }
}

impl From<Limits> for ServeConfig {
    fn from(limits: Limits) -> Self {
        ServeConfig { limits, ..Default::default() }
    }
}

/// Why the server could not run.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] tonic::transport::Error),
}

/// Serves until `shutdown` resolves, then drains (see the module's doc).
pub async fn run(
    listener: TcpListener,
    shutdown: impl Future<Output = ()> + Send + 'static,
    config: impl Into<ServeConfig>,
) -> Result<(), ServeError> {
    let config = config.into();
    let limits = config.limits;
    let registry = Arc::new(Registry::new(limits));
    let (drain_tx, drain_rx) = watch::channel(false);
    let slots = if config.compute_slots == 0 { std::thread::available_parallelism().map_or(2, |n| n.get()) } else { config.compute_slots };
    let state = Arc::new(ServerState::new(drain_rx, slots).with_tokens(config.tokens.is_some()).with_compute_nice(config.compute_nice));
    let open = Arc::new(AtomicUsize::new(0));
    let first_calls = FirstCalls::default();
    state.set_connections(open.clone());

    let reaper = {
        let registry = registry.clone();
        let period = (limits.idle_timeout.min(limits.orphan_grace) / 4).clamp(Duration::from_millis(20), Duration::from_secs(5));
        tokio::spawn(async move {
            let mut tick = tokio::time::interval(period);
            loop {
                tick.tick().await;
                let n = registry.expire();
                if n > 0 {
                    tracing::info!(expired = n, "freed idle or orphaned env batches");
                }
            }
        })
    };

    let inner = Service::new(registry.clone(), state.clone());
    let dm = EnvironmentServer::new(DmEnvRpc::new(inner.clone()))
        .max_decoding_message_size(limits.max_message_bytes)
        .max_encoding_message_size(limits.max_message_bytes);
    let service =
        LoaderGymServer::new(inner).max_decoding_message_size(limits.max_message_bytes).max_encoding_message_size(limits.max_message_bytes);
    let (reporter, health) = tonic_health::server::health_reporter();
    reporter.set_serving::<LoaderGymServer<Service>>().await;
    reporter.set_serving::<EnvironmentServer<DmEnvRpc>>().await;
    let reflection = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(pb::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(crate::dm::pb::FILE_DESCRIPTOR_SET)
        .build_v1()
        .expect("the compiled descriptor set is valid");

    let mut builder = tonic::transport::Server::builder()
        .tcp_nodelay(true)
        .http2_keepalive_interval(Some(limits.keepalive_interval))
        .http2_keepalive_timeout(Some(limits.keepalive_timeout))
        .max_concurrent_streams(Some(limits.max_streams_per_connection))
        .timeout(limits.request_timeout);
    if let Some(tls) = &config.tls {
        let mut t = ServerTlsConfig::new().identity(Identity::from_pem(&tls.cert_pem, &tls.key_pem)).timeout(limits.handshake_timeout);
        if let Some(ca) = &tls.client_ca_pem {
            t = t.client_ca_root(Certificate::from_pem(ca));
        }
        builder = builder.tls_config(t)?;
    }
    let incoming = Acceptor {
        open,
        max_connections: limits.max_connections,
        max_connections_per_peer: limits.max_connections_per_peer,
        handshake_timeout: limits.handshake_timeout,
        tls: config.tls.is_some(),
        first_calls: first_calls.clone(),
        registry: registry.clone(),
    }
    .incoming(listener);

    // The drain: refuse new work, wait for Sessions and Evaluates to end (they end
    // themselves by the grace), then let tonic close the connections.
    let (stopped_tx, stopped_rx) = watch::channel(false);
    let drain = {
        let state = state.clone();
        async move {
            shutdown.await;
            tracing::info!("shutting down: draining");
            let _ = drain_tx.send(true);
            let _ = stopped_tx.send(true);
            reporter.set_not_serving::<LoaderGymServer<Service>>().await;
            reporter.set_service_status("", tonic_health::ServingStatus::NotServing).await;
            let deadline = tokio::time::Instant::now() + limits.shutdown_grace + Duration::from_millis(200);
            while state.streams_open() > 0 && tokio::time::Instant::now() < deadline {
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
            drop(drain_tx);
        }
    };
    let serve = builder
        .layer(Gate::new(config.tokens.clone(), first_calls))
        .add_service(health)
        .add_service(reflection)
        .add_service(service)
        .add_service(dm)
        .serve_with_incoming_shutdown(incoming, drain);
    let hard_stop = async move {
        let mut s = stopped_rx;
        let _ = s.wait_for(|d| *d).await;
        tokio::time::sleep(limits.shutdown_grace + HARD_STOP).await;
    };
    let result = tokio::select! {
        r = serve => r.map_err(ServeError::from),
        _ = hard_stop => {
            tracing::warn!(open = state.connections(), "connections still open after the grace; stopping anyway");
            Ok(())
        }
    };
    reaper.abort();
    result
}

/// Resolves on SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        if let Ok(mut s) = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            s.recv().await;
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
    tracing::info!("shutdown signal received");
}
