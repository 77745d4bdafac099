//! Serving a bidirectional stream of requests, one response per request in order:
//! the loop both `Session` and dm_env_rpc's `Process` run. Undecodable or broken
//! input ends the stream with a status (INTERNAL for undecodable bytes, as gRPC's
//! status table and tonic's unary path give; RESOURCE_EXHAUSTED for an oversized
//! message); a shutdown ends it with UNAVAILABLE after the grace period; whatever
//! the stream created is freed when it ends, however it ends.
//!
//! The responses are a stream that the call's own task pulls: each pull reads the
//! next request and answers it there, so a request and its response cross no task
//! or channel of their own (a thread hand-off each on a busy runtime, tens of
//! microseconds on small VMs). Dropping the stream (the client went away) drops the
//! request in progress and frees what the stream created.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::task::{Context, Poll};
use std::time::Duration;

use tokio::sync::watch;
use tokio::time::Instant;
use tokio_stream::{Stream, StreamExt};
use tonic::{Status, Streaming};

use crate::principal::Principal;
use crate::state::ServerState;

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

/// The responses of `handler` to `inbound`, as the call's response stream.
pub fn serve<H: StreamHandler>(
    handler: H,
    inbound: Streaming<H::Req>,
    state: Arc<ServerState>,
    grace: Duration,
    principal: Principal,
) -> Served<H> {
    state.sessions.fetch_add(1, Ordering::SeqCst);
    state.count_stream(&principal, true, 1);
    let draining = state.draining.clone();
    let live = Live { handler: Some(handler), inbound, state, draining, grace, deadline: None, done: false, principal };
    Served { next: Some(Box::pin(next(live))) }
}

/// A stream being served: its handler, its requests, and the shutdown it watches.
/// Dropped (ended, broken or abandoned), it frees what the stream created.
struct Live<H: StreamHandler> {
    handler: Option<H>,
    inbound: Streaming<H::Req>,
    state: Arc<ServerState>,
    draining: watch::Receiver<bool>,
    grace: Duration,
    /// When a shutdown ends the stream, once it has begun.
    deadline: Option<Instant>,
    done: bool,
    principal: Principal,
}

impl<H: StreamHandler> Drop for Live<H> {
    fn drop(&mut self) {
        if let Some(h) = self.handler.take() {
            h.end();
        }
        self.state.sessions.fetch_sub(1, Ordering::SeqCst);
        self.state.count_stream(&self.principal, true, -1);
    }
}

/// A response (None: the stream is over), and the stream to go on with.
type Pulled<H> = (Option<Result<<H as StreamHandler>::Resp, Status>>, Live<H>);

/// The responses of a stream; each is computed when the call pulls it.
pub struct Served<H: StreamHandler> {
    next: Option<Pin<Box<dyn Future<Output = Pulled<H>> + Send>>>,
}

impl<H: StreamHandler> Stream for Served<H> {
    type Item = Result<H::Resp, Status>;

    fn poll_next(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<Self::Item>> {
        let Some(pending) = self.next.as_mut() else { return Poll::Ready(None) };
        match pending.as_mut().poll(cx) {
            Poll::Pending => Poll::Pending,
            Poll::Ready((None, _live)) => {
                self.next = None;
                Poll::Ready(None)
            }
            Poll::Ready((Some(item), live)) => {
                self.next = Some(Box::pin(next(live)));
                Poll::Ready(Some(item))
            }
        }
    }
}

/// Resolves once a shutdown's grace period is over (the deadline is set when the
/// shutdown is first seen, so requests that keep coming do not extend it).
async fn drained(draining: &mut watch::Receiver<bool>, deadline: &mut Option<Instant>, grace: Duration) {
    if deadline.is_none() {
        let _ = draining.wait_for(|d| *d).await;
        *deadline = Some(Instant::now() + grace);
    }
    tokio::time::sleep_until(deadline.expect("set above")).await;
}

/// Reads the next request and answers it.
async fn next<H: StreamHandler>(mut live: Live<H>) -> Pulled<H> {
    if live.done {
        return (None, live);
    }
    let Live { inbound, draining, deadline, grace, .. } = &mut live;
    let msg = tokio::select! {
        msg = inbound.next() => msg,
        _ = drained(draining, deadline, *grace) => {
            live.done = true;
            let status = Status::unavailable(format!("the server is shutting down: {} ended", H::NAME));
            return (Some(Err(status)), live);
        }
    };
    let item = match msg {
        None => None,
        Some(Ok(req)) => Some(Ok(live.handler.as_mut().expect("a live handler").one(req).await)),
        Some(Err(e)) => {
            let code = match e.code() {
                tonic::Code::OutOfRange => tonic::Code::ResourceExhausted,
                tonic::Code::Ok => tonic::Code::Unknown,
                c => c,
            };
            live.done = true;
            Some(Err(Status::new(code, format!("{}: request stream broken: {}", H::NAME, crate::gym::cut(e.message(), 200)))))
        }
    };
    (item, live)
}
