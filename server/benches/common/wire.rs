//! The wire as the server benches drive it: the dig-task config they step, a server
//! with its TCP echo on a runtime of their own, the echo's round trips (the floor),
//! and a Session stepping a batch with packed arrays, as the Python vector env does.
#![allow(dead_code)]

use std::sync::Arc;
use std::time::{Duration, Instant};

use loader_gym_server::Limits;
use loader_gym_server::gym::{EnvBatch, GymConfig};
use loader_gym_server::pb::loader_gym_client::LoaderGymClient;
use loader_gym_server::pb::{self, EnvConfig};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

/// The haltpoll driver's longest poll before an idle vCPU halts [ns].
pub const HALT_POLL: &str = "/sys/module/haltpoll/parameters/guest_halt_poll_ns";

/// The guest's idle policy, for a bench's header: how long an idle vCPU polls before
/// it halts (`--bench idle_policy` measures what that does to the batch rows).
pub fn idle_policy() -> String {
    match std::fs::read_to_string(HALT_POLL) {
        Ok(ns) if ns.trim() == "0" => {
            "idle vCPUs halt at once (haltpoll guest_halt_poll_ns = 0): each wake-up of one is an exit to the host".into()
        }
        Ok(ns) => format!("idle vCPUs poll up to {} ns before they halt (haltpoll guest_halt_poll_ns)", ns.trim()),
        Err(_) => "no haltpoll cpuidle driver".into(),
    }
}

/// The ST14's dig task with the server's defaults.
pub fn config() -> EnvConfig {
    EnvConfig { machine: "st14".into(), ..Default::default() }
}

/// The `p` quantile of `v` [us].
pub fn percentile(v: &mut [Duration], p: f64) -> f64 {
    v.sort();
    v[((v.len() as f64 - 1.0) * p).round() as usize].as_secs_f64() * 1e6
}

/// A TCP echo on the current runtime; its address.
pub async fn echo_server() -> String {
    let l = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = l.local_addr().unwrap().to_string();
    tokio::spawn(async move {
        while let Ok((mut s, _)) = l.accept().await {
            s.set_nodelay(true).unwrap();
            tokio::spawn(async move {
                let mut buf = vec![0u8; 1 << 16];
                loop {
                    match s.read(&mut buf).await {
                        Ok(0) | Err(_) => break,
                        Ok(n) => {
                            if s.write_all(&buf[..n]).await.is_err() {
                                break;
                            }
                        }
                    }
                }
            });
        }
    });
    addr
}

/// Round trips of `request.max(response)` bytes each way through the echo at `addr`.
pub async fn echo_latency(addr: &str, request: usize, response: usize, n: usize) -> Vec<Duration> {
    // The echo sends the request's bytes and waits for as many back; it then sends
    // the response's worth too, so the floor moves the same bytes as a gRPC step.
    let mut s = TcpStream::connect(addr).await.unwrap();
    s.set_nodelay(true).unwrap();
    let bytes = request.max(response);
    let out = vec![7u8; bytes];
    let mut back = vec![0u8; bytes];
    let mut t = Vec::with_capacity(n);
    for _ in 0..n {
        let t0 = Instant::now();
        s.write_all(&out).await.unwrap();
        s.read_exact(&mut back).await.unwrap();
        t.push(t0.elapsed());
    }
    t
}

/// A server and a TCP echo on a runtime of their own with `io_threads` workers, as
/// `loader-gym serve --io-threads` runs them; returns the runtime (keep it) and the
/// gRPC and echo addresses.
pub fn server(io_threads: usize) -> (tokio::runtime::Runtime, String, String) {
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(io_threads).enable_all().build().unwrap();
    let (addr, echo) = rt.block_on(async {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = format!("http://{}", listener.local_addr().unwrap());
        tokio::spawn(loader_gym_server::run(listener, std::future::pending(), Limits::default()));
        (addr, echo_server().await)
    });
    (rt, addr, echo)
}

/// `steps` steps of every env of `handle`, on a Session of its own,
/// a message each way a step, packed arrays.
pub async fn session_steps(c: &mut LoaderGymClient<tonic::transport::Channel>, handle: &str, actions: &[f32], steps: usize) {
    use pb::session_request::Request;
    let (tx, rx) = tokio::sync::mpsc::channel(4);
    let mut resp = c.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
    for _ in 0..steps {
        let step = pb::StepRequest { handle: handle.into(), actions_packed: packed_actions(actions), packed: true, ..Default::default() };
        tx.send(pb::SessionRequest { request: Some(Request::Step(step)) }).await.unwrap();
        match resp.message().await.unwrap().unwrap().response {
            Some(pb::session_response::Response::Step(_)) => {}
            other => panic!("a step's answer: {other:?}"),
        }
    }
}

/// Actions as the packed field's little-endian bytes.
pub fn packed_actions(actions: &[f32]) -> Vec<u8> {
    actions.iter().flat_map(|a| a.to_le_bytes()).collect()
}

/// `n` single-env steps on an open Session (`tx` its requests, `resp` its answers),
/// each round trip timed.
pub async fn session_round_trips(
    tx: &tokio::sync::mpsc::Sender<pb::SessionRequest>,
    resp: &mut tonic::Streaming<pb::SessionResponse>,
    req: &pb::StepRequest,
    n: usize,
) -> Vec<Duration> {
    let mut t = Vec::with_capacity(n);
    for _ in 0..n {
        let t0 = Instant::now();
        tx.send(pb::SessionRequest { request: Some(pb::session_request::Request::Step(req.clone())) }).await.unwrap();
        resp.message().await.unwrap().unwrap();
        t.push(t0.elapsed());
    }
    t
}

/// Env-steps per second of `steps` steps of `batch` envs of `config()` stepped
/// in-process from a reset, every env with `actions`' share.
pub fn in_process(batch: usize, actions: &[f32], steps: usize) -> f64 {
    let mut b = EnvBatch::new(Arc::new(GymConfig::try_from(config()).unwrap()), batch);
    b.reset(Some(1), &[]).unwrap();
    let t0 = Instant::now();
    for _ in 0..steps {
        std::hint::black_box(b.step(actions).unwrap());
    }
    (steps * batch) as f64 / t0.elapsed().as_secs_f64()
}
