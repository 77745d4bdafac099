//! Serving a bidirectional stream of requests, one response per request in order:
//! the loop both `Session` and dm_env_rpc's `Process` run. Undecodable or broken
//! input ends the stream with a status (INTERNAL for undecodable bytes, as gRPC's
//! status table and tonic's unary path give; RESOURCE_EXHAUSTED for an oversized
//! message); a shutdown ends it with UNAVAILABLE after the grace period; whatever
//! the stream created is freed when it ends, however it ends.

use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use tokio::sync::mpsc;
use tokio_stream::StreamExt;
use tokio_stream::wrappers::ReceiverStream;
use tonic::{Status, Streaming};

use crate::state::{Counted, ServerState};

/// What a stream does with each request, and at its end.
pub trait StreamHandler: Send + 'static {
    /// A request.
    type Req: Send + 'static;
    /// A response.
    type Resp: Send + 'static;
    /// The stream's name in messages ("session", "process").
    const NAME: &'static str;
    /// Answers one request (errors travel in-band, inside the response).
    fn one(&mut self, req: Self::Req) -> impl Future<Output = Self::Resp> + Send + '_;
    /// Frees what the stream created.
    fn end(self);
}

/// Runs `handler` over `inbound` on its own task; returns the responses.
pub fn serve<H: StreamHandler>(
    mut handler: H,
    mut inbound: Streaming<H::Req>,
    state: Arc<ServerState>,
    grace: Duration,
) -> ReceiverStream<Result<H::Resp, Status>> {
    let (tx, rx) = mpsc::channel(64);
    state.sessions.fetch_add(1, Ordering::SeqCst);
    tokio::spawn(async move {
        let _counted = Counted(&state.sessions);
        let mut draining = state.draining.clone();
        let drained = async move {
            let _ = draining.wait_for(|d| *d).await;
            tokio::time::sleep(grace).await;
        };
        tokio::pin!(drained);
        loop {
            tokio::select! {
                msg = inbound.next() => {
                    let req = match msg {
                        None => break,
                        Some(Ok(req)) => req,
                        Some(Err(e)) => {
                            let code = match e.code() {
                                tonic::Code::OutOfRange => tonic::Code::ResourceExhausted,
                                tonic::Code::Ok => tonic::Code::Unknown,
                                c => c,
                            };
                            let status = Status::new(code, format!("{}: request stream broken: {}", H::NAME, crate::gym::cut(e.message(), 200)));
                            let _ = tx.send(Err(status)).await;
                            break;
                        }
                    };
                    let resp = handler.one(req).await;
                    if tx.send(Ok(resp)).await.is_err() {
                        break;
                    }
                }
                _ = &mut drained => {
                    let _ = tx.send(Err(Status::unavailable(format!("the server is shutting down: {} ended", H::NAME)))).await;
                    break;
                }
            }
        }
        // The stream ended or broke: free what it created.
        handler.end();
    });
    ReceiverStream::new(rx)
}
