//! Running the server: `run(listener, shutdown, limits)` is what `loader-gym serve`
//! calls after parsing its config, and what tests call on 127.0.0.1:0.

use std::future::Future;
use std::sync::Arc;

use tokio::net::TcpListener;
use tokio_stream::StreamExt;
use tokio_stream::wrappers::TcpListenerStream;

use crate::pb;
use crate::pb::loader_gym_server::LoaderGymServer;
use crate::registry::{Limits, Registry};
use crate::service::Service;

/// Serves until `shutdown` resolves, then drains in-flight calls.
pub async fn run(
    listener: TcpListener,
    shutdown: impl Future<Output = ()> + Send + 'static,
    limits: Limits,
) -> Result<(), tonic::transport::Error> {
    let registry = Arc::new(Registry::new(limits));
    // Idle handles expire.
    let reaper = {
        let registry = registry.clone();
        let period = (limits.idle_timeout / 4).clamp(std::time::Duration::from_millis(50), std::time::Duration::from_secs(5));
        tokio::spawn(async move {
            let mut tick = tokio::time::interval(period);
            loop {
                tick.tick().await;
                let n = registry.expire_idle();
                if n > 0 {
                    tracing::info!(expired = n, "freed idle env batches");
                }
            }
        })
    };
    let service = LoaderGymServer::new(Service::new(registry))
        .max_decoding_message_size(limits.max_message_bytes)
        .max_encoding_message_size(limits.max_message_bytes);
    let (reporter, health) = tonic_health::server::health_reporter();
    reporter.set_serving::<LoaderGymServer<Service>>().await;
    let reflection = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(pb::FILE_DESCRIPTOR_SET)
        .build_v1()
        .expect("the compiled descriptor set is valid");
    // `Server::tcp_nodelay` applies only to listeners tonic binds itself; on our own
    // listener each accepted socket needs it, or small responses wait ~40 ms for
    // delayed ACKs.
    let incoming = TcpListenerStream::new(listener).map(|s| {
        if let Ok(s) = &s {
            let _ = s.set_nodelay(true);
        }
        s
    });
    let result = tonic::transport::Server::builder()
        .tcp_nodelay(true)
        .add_service(health)
        .add_service(reflection)
        .add_service(service)
        .serve_with_incoming_shutdown(incoming, shutdown)
        .await;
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
    tracing::info!("shutting down");
}
