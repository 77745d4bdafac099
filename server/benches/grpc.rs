//! gRPC round trips and batched throughput, measured side by side in one run:
//! single-env step latency (unary and bidi streaming, p50 and p99) next to a plain
//! TCP echo of the same number of bytes (the floor), and env-steps per second for
//! batches of 1 to 1024 over gRPC next to the same batch stepped in-process.
//! Run: `cargo bench -p loader-gym-server --bench grpc`.

use std::sync::Arc;
use std::time::{Duration, Instant};

use loader_gym_server::Limits;
use loader_gym_server::gym::{EnvBatch, GymConfig};
use loader_gym_server::pb::loader_gym_client::LoaderGymClient;
use loader_gym_server::pb::{self, EnvConfig};
use prost::Message;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

fn config() -> EnvConfig {
    EnvConfig { machine: "st14".into(), ..Default::default() }
}

fn percentile(v: &mut [Duration], p: f64) -> f64 {
    v.sort();
    v[((v.len() as f64 - 1.0) * p).round() as usize].as_secs_f64() * 1e6
}

async fn echo_server() -> String {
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

async fn echo_latency(addr: &str, request: usize, response: usize, n: usize) -> Vec<Duration> {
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

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = format!("http://{}", listener.local_addr().unwrap());
    tokio::spawn(loader_gym_server::run(listener, std::future::pending(), Limits::default()));
    tokio::time::sleep(Duration::from_millis(100)).await;
    let channel = tonic::transport::Endpoint::from_shared(addr.clone()).unwrap().tcp_nodelay(true).connect().await.unwrap();
    let mut c = LoaderGymClient::new(channel).max_decoding_message_size(64 << 20);
    let n = 3000;

    // Single env, unary.
    let h = c.create_envs(pb::CreateEnvsRequest { config: Some(config()), num_envs: 1 }).await.unwrap().into_inner().handle;
    c.reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), mask: vec![] }).await.unwrap();
    let req = pb::StepRequest { handle: h, actions: vec![0.5] };
    let sample = c.step(req.clone()).await.unwrap().into_inner();
    let (req_bytes, resp_bytes) = (req.encoded_len(), sample.encoded_len());
    let mut unary = Vec::with_capacity(n);
    for _ in 0..n {
        let t0 = Instant::now();
        c.step(req.clone()).await.unwrap();
        unary.push(t0.elapsed());
    }

    // Single env, bidi stream.
    let (tx, rx) = tokio::sync::mpsc::channel(1);
    let mut resp = c.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
    let mut streaming = Vec::with_capacity(n);
    for _ in 0..n {
        let t0 = Instant::now();
        tx.send(pb::SessionRequest { request: Some(pb::session_request::Request::Step(req.clone())) }).await.unwrap();
        resp.message().await.unwrap().unwrap();
        streaming.push(t0.elapsed());
    }
    drop(tx);

    let echo_addr = echo_server().await;
    let mut echo = echo_latency(&echo_addr, req_bytes, resp_bytes, n).await;

    println!(
        "single-env step round trip on loopback, {n} calls each, ST14 dig task (protobuf: {req_bytes} B request, {resp_bytes} B response)"
    );
    println!("| path | p50 us | p99 us | p50 / echo p50 |");
    println!("|---|---|---|---|");
    let e50 = percentile(&mut echo, 0.5);
    let e99 = percentile(&mut echo, 0.99);
    println!("| TCP echo, {} B (floor) | {e50:.1} | {e99:.1} | 1.0 |", req_bytes.max(resp_bytes));
    let (u50, u99) = (percentile(&mut unary, 0.5), percentile(&mut unary, 0.99));
    println!("| gRPC unary Step | {u50:.1} | {u99:.1} | {:.1} |", u50 / e50);
    let (s50, s99) = (percentile(&mut streaming, 0.5), percentile(&mut streaming, 0.99));
    println!("| gRPC bidi Session step | {s50:.1} | {s99:.1} | {:.1} |", s50 / e50);

    println!();
    println!(
        "batched env-steps per second (ST14 dig task, one handle, unary Step) vs the same batch in-process, medians of 5 alternating rounds"
    );
    println!("| batch | gRPC env-steps/s | in-process env-steps/s | gRPC / in-process |");
    println!("|---|---|---|---|");
    for batch in [1usize, 4, 16, 64, 256, 1024] {
        let steps = (30_000 / batch).clamp(30, 1000);
        let actions = vec![0.5f32; batch];
        let (mut grpc, mut local) = (Vec::new(), Vec::new());
        // Five alternating rounds, each from the same seeds; medians reported.
        for _ in 0..5 {
            let h =
                c.create_envs(pb::CreateEnvsRequest { config: Some(config()), num_envs: batch as u32 }).await.unwrap().into_inner().handle;
            c.reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), mask: vec![] }).await.unwrap();
            let t0 = Instant::now();
            for _ in 0..steps {
                c.step(pb::StepRequest { handle: h.clone(), actions: actions.clone() }).await.unwrap();
            }
            grpc.push((steps * batch) as f64 / t0.elapsed().as_secs_f64());
            c.close(pb::CloseRequest { handle: h }).await.unwrap();
            let cfg = Arc::new(GymConfig::try_from(config()).unwrap());
            let mut b = EnvBatch::new(cfg, batch);
            b.reset(Some(1), &[]).unwrap();
            let t0 = Instant::now();
            for _ in 0..steps {
                std::hint::black_box(b.step(&actions).unwrap());
            }
            local.push((steps * batch) as f64 / t0.elapsed().as_secs_f64());
        }
        let med = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let (g, l) = (med(&mut grpc), med(&mut local));
        println!("| {batch} | {g:.0} | {l:.0} | {:.2} |", g / l);
    }
}
