//! Accepted connections, counted and watched: at most `max_connections` open and
//! `max_connections_per_peer` from one IP address (more are closed on accept), a
//! handshake deadline (a plaintext connection that has not sent the HTTP/2 preface
//! and first frame header in time is closed; a TLS one, whose bytes say nothing of
//! what they carry, by its first call, which the gate reports in `FirstCalls`), and
//! a notice when one closes, so the handles it used start their orphan grace.

use std::collections::HashMap;
use std::future::Future;
use std::io;
use std::net::{IpAddr, SocketAddr};
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::Duration;

use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::mpsc;
use tokio::time::Sleep;
use tokio_stream::wrappers::ReceiverStream;
use tonic::transport::server::{Connected, TcpConnectInfo};

use crate::principal::ConnId;
use crate::registry::Registry;

/// Bytes a client sends before the handshake counts as done: the 24-byte HTTP/2
/// preface and a 9-byte frame header (RFC 9113 §3.4).
const HANDSHAKE_BYTES: usize = 33;

/// One accepted connection.
pub struct Tracked {
    stream: TcpStream,
    info: TcpConnectInfo,
    read: usize,
    deadline: Option<Pin<Box<Sleep>>>,
    open: Arc<AtomicUsize>,
    peers: Peers,
    /// Set by the connection's first call (TLS connections only).
    first_call: Option<Arc<AtomicBool>>,
    first_calls: FirstCalls,
    registry: Arc<Registry>,
}

/// TLS connections that have not made a call yet, by peer: the gate marks each one's
/// first call, which ends its handshake deadline.
#[derive(Clone, Default)]
pub struct FirstCalls(Arc<Mutex<HashMap<SocketAddr, Arc<AtomicBool>>>>);

impl FirstCalls {
    fn map(&self) -> std::sync::MutexGuard<'_, HashMap<SocketAddr, Arc<AtomicBool>>> {
        // One insert or remove per change: a poisoned map is still consistent.
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn register(&self, peer: SocketAddr) -> Arc<AtomicBool> {
        let flag = Arc::new(AtomicBool::new(false));
        self.map().insert(peer, flag.clone());
        flag
    }

    fn forget(&self, peer: &SocketAddr) {
        self.map().remove(peer);
    }

    /// A call arrived on the connection from `peer`.
    pub fn arrived(&self, peer: SocketAddr) {
        if let Some(flag) = self.map().remove(&peer) {
            flag.store(true, Ordering::SeqCst);
        }
    }
}

/// Open connections by peer address.
type Peers = Arc<Mutex<HashMap<IpAddr, usize>>>;

fn lock(peers: &Peers) -> std::sync::MutexGuard<'_, HashMap<IpAddr, usize>> {
    // One insert or decrement per change: a poisoned map is still consistent.
    peers.lock().unwrap_or_else(|p| p.into_inner())
}

impl Drop for Tracked {
    fn drop(&mut self) {
        self.open.fetch_sub(1, Ordering::SeqCst);
        if let Some(peer) = self.info.remote_addr {
            self.first_calls.forget(&peer);
            let mut g = lock(&self.peers);
            if let Some(n) = g.get_mut(&peer.ip()) {
                *n -= 1;
                if *n == 0 {
                    g.remove(&peer.ip());
                }
            }
        }
        if let Some(peer) = self.info.remote_addr {
            self.registry.connection_closed(&ConnId(peer.to_string()));
        }
    }
}

impl Connected for Tracked {
    type ConnectInfo = TcpConnectInfo;
    fn connect_info(&self) -> TcpConnectInfo {
        self.info.clone()
    }
}

impl AsyncRead for Tracked {
    fn poll_read(mut self: Pin<&mut Self>, cx: &mut Context<'_>, buf: &mut ReadBuf<'_>) -> Poll<io::Result<()>> {
        let me = &mut *self;
        if me.first_call.as_ref().is_some_and(|f| f.load(Ordering::SeqCst)) {
            me.deadline = None;
            me.first_call = None;
        }
        if let Some(d) = me.deadline.as_mut()
            && d.as_mut().poll(cx).is_ready()
        {
            return Poll::Ready(Err(io::Error::new(io::ErrorKind::TimedOut, "handshake timeout")));
        }
        let before = buf.filled().len();
        let r = Pin::new(&mut me.stream).poll_read(cx, buf);
        if r.is_ready() {
            me.read += buf.filled().len() - before;
            if me.first_call.is_none() && me.read >= HANDSHAKE_BYTES {
                me.deadline = None;
            }
        }
        r
    }
}

impl AsyncWrite for Tracked {
    fn poll_write(mut self: Pin<&mut Self>, cx: &mut Context<'_>, buf: &[u8]) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.stream).poll_write(cx, buf)
    }
    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_flush(cx)
    }
    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_shutdown(cx)
    }
    fn poll_write_vectored(mut self: Pin<&mut Self>, cx: &mut Context<'_>, bufs: &[io::IoSlice<'_>]) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.stream).poll_write_vectored(cx, bufs)
    }
    fn is_write_vectored(&self) -> bool {
        self.stream.is_write_vectored()
    }
}

/// What the accept loop needs.
pub struct Acceptor {
    /// Open connections now, shared with the server's load report.
    pub open: Arc<AtomicUsize>,
    /// At most this many open.
    pub max_connections: usize,
    /// At most this many open from one IP address.
    pub max_connections_per_peer: usize,
    /// The handshake deadline.
    pub handshake_timeout: Duration,
    /// Whether connections speak TLS (the deadline then runs to the first call).
    pub tls: bool,
    /// Where the gate reports first calls.
    pub first_calls: FirstCalls,
    /// Told when a connection closes.
    pub registry: Arc<Registry>,
}

impl Acceptor {
    /// Accepts on `listener` until the returned stream is dropped.
    pub fn incoming(self, listener: TcpListener) -> ReceiverStream<io::Result<Tracked>> {
        let (tx, rx) = mpsc::channel(16);
        let peers: Peers = Arc::default();
        tokio::spawn(async move {
            loop {
                let accepted = tokio::select! {
                    a = listener.accept() => a,
                    _ = tx.closed() => return,
                };
                let (stream, peer) = match accepted {
                    Ok(s) => s,
                    Err(e) => {
                        // Out of file descriptors and the like: wait, then go on.
                        tracing::warn!(error = %e, "accept failed");
                        tokio::time::sleep(Duration::from_millis(50)).await;
                        continue;
                    }
                };
                if self.open.load(Ordering::SeqCst) >= self.max_connections {
                    tracing::warn!(%peer, max = self.max_connections, "connection refused: too many open");
                    drop(stream);
                    continue;
                }
                {
                    let mut g = lock(&peers);
                    let from_peer = g.entry(peer.ip()).or_default();
                    if *from_peer >= self.max_connections_per_peer {
                        tracing::warn!(%peer, max = self.max_connections_per_peer, "connection refused: too many open from this address");
                        drop(stream);
                        continue;
                    }
                    *from_peer += 1;
                }
                self.open.fetch_add(1, Ordering::SeqCst);
                // `Server::tcp_nodelay` applies only to listeners tonic binds itself;
                // without it small responses wait ~40 ms for delayed ACKs.
                let _ = stream.set_nodelay(true);
                let info = TcpConnectInfo { local_addr: stream.local_addr().ok(), remote_addr: Some(peer) };
                let t = Tracked {
                    stream,
                    info,
                    read: 0,
                    deadline: Some(Box::pin(tokio::time::sleep(self.handshake_timeout))),
                    open: self.open.clone(),
                    peers: peers.clone(),
                    first_call: self.tls.then(|| self.first_calls.register(peer)),
                    first_calls: self.first_calls.clone(),
                    registry: self.registry.clone(),
                };
                if tx.send(Ok(t)).await.is_err() {
                    return;
                }
            }
        });
        ReceiverStream::new(rx)
    }
}
