//! gRPC round trips and batched throughput, measured side by side in one run, in
//! alternating rounds: single-env step latency (unary and bidi streaming) against a
//! plain TCP echo of the same number of bytes (the floor), and env-steps per second
//! for batches of 1 to 1024 over gRPC (unary, with packed arrays, on a Session stream
//! a step at a time with packed arrays as the Python client steps, and in two halves
//! sent asynchronously on a Session) against the same batch stepped in-process; for
//! 256 envs also over whole episodes (1,000 steps, resets included), the work a
//! learner's steps carry.
//! Every ratio is the median of per-round ratios, shown with its range, and the
//! floor's own spread is printed so a busy host shows (a slowed echo flatters a
//! ratio against it). The latency rows compare servers with 1 and 2 I/O threads
//! (`loader-gym serve --io-threads`) side by side; the batches use the one with 2.
//! Then whether two halves of a batch's work really run on two cores: on a thread
//! spawned for them, against the env step pool.
//! Last, the latency rows again with the whole bench on one core (a child process of
//! this bench, pinned to CPU 0 before it starts a thread): client, servers and echo
//! share it, so each hand-off between them is a switch on that core. On this
//! project's 2-core Firecracker VMs a hand-off to the other vCPU waits for it to
//! wake, and the unpinned echo's p50 has measured 6-10 us on a quiet host and 87-101
//! us on others, where the one-core echo measured 20-22 us: a floor that the other
//! vCPU's wake-ups do not set, for the same paths.
//! Run: `cargo bench -p loader-gym-server --bench grpc`.

use std::time::{Duration, Instant};

use loader_gym_server::pb;
use loader_gym_server::pb::loader_gym_client::LoaderGymClient;
use prost::Message;

mod common;
use common::spread;
use common::wire::{config, echo_latency, idle_policy, in_process, packed_actions, percentile, server, session_round_trips, session_steps};

/// Rounds of the latency and the throughput measurements.
const ROUNDS: usize = 7;
const ROUNDS_BATCH: usize = 5;

/// Servers with these I/O threads, side by side; the client runs on a current-thread
/// runtime of its own, as another process would.
const IO_THREADS: [usize; 2] = [1, 2];

/// The batches run on the server with this many I/O threads: one per core on a
/// 2-core host, the default. The Session rows run on both servers.
const BATCH_IO_THREADS: usize = 2;

/// Set in the child process that measures the latency rows on one core.
const ONE_CORE: &str = "LOADER_GYM_BENCH_ONE_CORE";

fn main() {
    let one_core = std::env::var_os(ONE_CORE).is_some();
    if one_core {
        // Before any runtime starts: every thread of this process inherits it.
        pin_to_cpu0();
    }
    let servers: Vec<_> = IO_THREADS.iter().map(|&n| server(n)).collect();
    let client = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
    client.block_on(measure(servers.iter().map(|(_, a, e)| (a.clone(), e.clone())).collect(), one_core));
    drop(servers);
    if one_core {
        return;
    }
    parallel_work();
    println!();
    println!("the single-env rows again, the whole bench pinned to CPU 0 (a child process):");
    let me = std::env::current_exe().expect("the bench's own path");
    let status =
        std::process::Command::new(me).args(std::env::args().skip(1)).env(ONE_CORE, "1").status().expect("the one-core run starts");
    assert!(status.success(), "the one-core run failed: {status}");
}

/// Pins the calling thread, and so every thread it starts after, to CPU 0.
fn pin_to_cpu0() {
    // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET writes inside it, and
    // sched_setaffinity reads `size_of::<cpu_set_t>()` bytes of it.
    let rc = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(0, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    assert_eq!(rc, 0, "sched_setaffinity to CPU 0: {}", std::io::Error::last_os_error());
}

/// Whether two halves of a batch really run on two cores, the floor under a large
/// batch's step: two items of the same CPU work (about 300 us each, as a 128-env
/// batch's halves) on one thread, on the calling thread and a scoped thread spawned
/// for the step (how `EnvBatch` stepped before the step pool), and on the env step
/// pool (`gym::pool`); back to back, and 0.5 ms apart, as between a server's batch
/// steps. Alternating rounds; wall p50 per round and its speed-up over one thread.
/// On a 2-core VM whose kernel puts a woken or new thread on its waker's core, the
/// scoped thread's speed-up is near 1.
fn parallel_work() {
    let per_round = 200;
    let work = |n: u64| {
        let mut x = 1u64;
        for i in 0..n {
            x = std::hint::black_box(x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(i));
        }
        x
    };
    // Iterations for about 300 us on this host (median of 9 timings of 1e6).
    let mut t: Vec<Duration> = (0..9)
        .map(|_| {
            let t0 = Instant::now();
            work(1_000_000);
            t0.elapsed()
        })
        .collect();
    let n = (300.0 / percentile(&mut t, 0.5) * 1e6) as u64;
    let serial = || {
        work(n);
        work(n);
    };
    let scoped = || {
        std::thread::scope(|s| {
            let other = s.spawn(|| work(n));
            work(n);
            other.join().expect("the scoped thread");
        })
    };
    let pooled = || {
        std::hint::black_box(loader_gym_server::gym::pool::map_each(&mut [n, n], |&mut n| work(n)));
    };
    let cases: [&dyn Fn(); 3] = [&serial, &scoped, &pooled];
    // Per (gap, case): p50 per round [us].
    let mut p50: [[Vec<f64>; 3]; 2] = Default::default();
    for _ in 0..ROUNDS {
        for (g, rows) in p50.iter_mut().enumerate() {
            for (case, row) in cases.iter().zip(rows.iter_mut()) {
                let mut t: Vec<Duration> = (0..per_round)
                    .map(|_| {
                        if g == 1 {
                            std::thread::sleep(Duration::from_micros(500));
                        }
                        let t0 = Instant::now();
                        case();
                        t0.elapsed()
                    })
                    .collect();
                row.push(percentile(&mut t, 0.5));
            }
        }
    }
    println!();
    println!(
        "two items of about 300 us of CPU work each, {ROUNDS} alternating rounds of {per_round}; {} cores, step pool of {} workers",
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        loader_gym_server::gym::pool::workers()
    );
    println!(
        "| how | between runs | wall p50 us, median over rounds (min-max) | speed-up over one thread, median of per-round ratios (min-max) |"
    );
    println!("|---|---|---|---|");
    let names = ["one thread, one item after the other", "the caller and a scoped thread spawned for it", "the env step pool"];
    for (g, rows) in p50.iter().enumerate() {
        for (name, row) in names.iter().zip(rows) {
            let speedup: Vec<f64> = rows[0].iter().zip(row).map(|(one, this)| one / this).collect();
            let gap = if g == 0 { "back to back" } else { "0.5 ms idle" };
            println!("| {name} | {gap} | {} | {} |", spread(row, 0), spread(&speedup, 2));
        }
    }
}

async fn measure(servers: Vec<(String, String)>, latency_only: bool) {
    tokio::time::sleep(Duration::from_millis(100)).await;
    let n = 7000;
    let per_round = n / ROUNDS;
    // Per server: its client, the echo's address, a step request and an open Session.
    let mut paths = Vec::new();
    let (mut req_bytes, mut resp_bytes) = (0, 0);
    for (addr, echo) in &servers {
        let channel = tonic::transport::Endpoint::from_shared(addr.clone()).unwrap().tcp_nodelay(true).connect().await.unwrap();
        let mut c = LoaderGymClient::new(channel).max_decoding_message_size(64 << 20);
        let h = c.create_envs(pb::CreateEnvsRequest { config: Some(config()), num_envs: 1 }).await.unwrap().into_inner().handle;
        c.reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), mask: vec![], ..Default::default() }).await.unwrap();
        let req = pb::StepRequest { handle: h, actions: vec![0.5], ..Default::default() };
        let sample = c.step(req.clone()).await.unwrap().into_inner();
        (req_bytes, resp_bytes) = (req.encoded_len(), sample.encoded_len());
        let (tx, rx) = tokio::sync::mpsc::channel(1);
        let resp = c.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
        paths.push((c, echo.clone(), req, tx, resp));
    }
    // Single env: per server, the echo floor, unary Step and the bidi Session step, in
    // alternating rounds so that a busy host slows the floor and the paths alike.
    // Per round and server: p50 of echo, unary, bidi [us].
    let mut rounds: Vec<Vec<[f64; 3]>> = vec![Vec::new(); paths.len()];
    for _ in 0..ROUNDS {
        for (k, (c, echo_addr, req, tx, resp)) in paths.iter_mut().enumerate() {
            let mut echo = echo_latency(echo_addr, req_bytes, resp_bytes, per_round).await;
            let mut unary = Vec::with_capacity(per_round);
            for _ in 0..per_round {
                let t0 = Instant::now();
                c.step(req.clone()).await.unwrap();
                unary.push(t0.elapsed());
            }
            let mut streaming = session_round_trips(tx, resp, req, per_round).await;
            rounds[k].push([percentile(&mut echo, 0.5), percentile(&mut unary, 0.5), percentile(&mut streaming, 0.5)]);
        }
    }
    // A client of each server, by its I/O threads.
    let clients: Vec<_> = paths.into_iter().map(|p| p.0).collect();
    let client_of = |io: usize| clients[IO_THREADS.iter().position(|&n| n == io).expect("a server with these I/O threads")].clone();

    println!("host load average: {}", std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim());
    println!("idle policy: {}", idle_policy());
    println!(
        "single-env step round trip on loopback, {ROUNDS} alternating rounds of {per_round} calls of each, ST14 dig task (protobuf: {req_bytes} B request, {resp_bytes} B response); each server and its echo on a runtime with that many I/O threads, the client on a current-thread runtime of its own"
    );
    println!("| server I/O threads | path | p50 us, median over rounds (min-max) | p50 / echo p50, median of per-round ratios (min-max) |");
    println!("|---|---|---|---|");
    for (s, io) in IO_THREADS.iter().enumerate() {
        for (k, name) in [
            (0, format!("TCP echo, {} B (floor)", req_bytes.max(resp_bytes))),
            (1, "gRPC unary Step".into()),
            (2, "gRPC bidi Session step".into()),
        ] {
            let p50: Vec<f64> = rounds[s].iter().map(|r| r[k]).collect();
            let ratio: Vec<f64> = rounds[s].iter().map(|r| r[k] / r[0]).collect();
            println!("| {io} | {name} | {} | {} |", spread(&p50, 1), spread(&ratio, 2));
        }
    }
    if latency_only {
        return;
    }
    println!();
    println!(
        "batched env-steps per second (ST14 dig task, one handle: unary Step of every env; packed: arrays as bytes; two halves: EnvPool's loop on a Session, one half stepping while the other's results travel) vs the same batch stepped whole in-process, {ROUNDS_BATCH} alternating rounds"
    );
    println!(
        "| batch | gRPC env-steps/s, median (min-max) | in-process env-steps/s, median (min-max) | gRPC / in-process, median of per-round ratios (min-max) |"
    );
    println!("|---|---|---|---|");
    // The Session rows on both servers: a step's answer crosses the I/O threads.
    let b = BATCH_IO_THREADS;
    for (batch, mode, io) in [
        (1usize, Mode::Unary, b),
        (4, Mode::Unary, b),
        (16, Mode::Unary, b),
        (64, Mode::Unary, b),
        (256, Mode::Unary, b),
        (256, Mode::Episodes, b),
        (256, Mode::Packed, b),
        (256, Mode::SessionPacked, 1),
        (256, Mode::SessionPacked, 2),
        (256, Mode::SessionEpisodes, b),
        (256, Mode::AsyncHalves, b),
        (1024, Mode::Unary, b),
        (1024, Mode::Packed, b),
        (1024, Mode::SessionPacked, 1),
        (1024, Mode::SessionPacked, 2),
        (1024, Mode::AsyncHalves, b),
    ] {
        let mut c = client_of(io);
        let whole = matches!(mode, Mode::Episodes | Mode::SessionEpisodes);
        let steps = if whole { EPISODE_STEPS } else { (30_000 / batch).clamp(30, 1000) };
        let actions = vec![0.5f32; batch];
        let (mut grpc, mut local) = (Vec::new(), Vec::new());
        for _ in 0..ROUNDS_BATCH {
            let h =
                c.create_envs(pb::CreateEnvsRequest { config: Some(config()), num_envs: batch as u32 }).await.unwrap().into_inner().handle;
            c.reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), mask: vec![], ..Default::default() }).await.unwrap();
            let t0 = Instant::now();
            match mode {
                Mode::AsyncHalves => async_halves(&mut c, &h, batch, steps).await,
                Mode::SessionPacked | Mode::SessionEpisodes => session_steps(&mut c, &h, &actions, steps).await,
                Mode::Unary | Mode::Episodes | Mode::Packed => {
                    for _ in 0..steps {
                        let request = if mode == Mode::Packed {
                            pb::StepRequest {
                                handle: h.clone(),
                                actions_packed: packed_actions(&actions),
                                packed: true,
                                ..Default::default()
                            }
                        } else {
                            pb::StepRequest { handle: h.clone(), actions: actions.clone(), ..Default::default() }
                        };
                        c.step(request).await.unwrap();
                    }
                }
            }
            grpc.push((steps * batch) as f64 / t0.elapsed().as_secs_f64());
            c.close(pb::CloseRequest { handle: h }).await.unwrap();
            local.push(in_process(batch, &actions, steps));
        }
        let ratio: Vec<f64> = grpc.iter().zip(&local).map(|(g, l)| g / l).collect();
        let name = match mode {
            Mode::Unary => batch.to_string(),
            Mode::Episodes => format!("{batch}, {EPISODE_STEPS} steps: whole episodes with their resets"),
            Mode::Packed => format!("{batch}, packed arrays"),
            Mode::SessionPacked => format!("{batch}, packed arrays, each step a message each way on a Session; server of {io} I/O threads"),
            Mode::SessionEpisodes => {
                format!("{batch}, {EPISODE_STEPS} steps: whole episodes, packed arrays on a Session (as the Python vector env trains)")
            }
            Mode::AsyncHalves => format!("{batch}, two halves sent asynchronously on a Session"),
        };
        println!("| {name} | {} | {} | {} |", spread(&grpc, 0), spread(&local, 0), spread(&ratio, 2));
    }
}

/// Steps of the whole-episodes row: 50 s of the ST14's 50 ms control period, several
/// dig-task episodes per env.
const EPISODE_STEPS: usize = 1000;

/// How the batched rows step over gRPC.
#[derive(Clone, Copy, PartialEq)]
enum Mode {
    /// Unary Step of every env, arrays as repeated fields.
    Unary,
    /// As `Unary`, for `EPISODE_STEPS` steps: whole episodes, their final steps and
    /// automatic resets included, as a learner steps. (The other rows' 117 steps from
    /// a reset are a dig's cheap drive-in: measured in-process, 255-358k env-steps/s
    /// against 111-151k over whole episodes, so they weigh the call's cost about 2.3x
    /// more than training does.)
    Episodes,
    /// Unary Step of every env, arrays as packed bytes.
    Packed,
    /// Step of every env on a Session stream, arrays as packed bytes: one message
    /// each way a step, no call set up per step, as the Python vector env steps.
    SessionPacked,
    /// As `SessionPacked`, for `EPISODE_STEPS` steps: whole episodes with their
    /// resets, the way the Python vector env steps while a learner trains.
    SessionEpisodes,
    /// On a Session stream, in EnvPool's manner: both halves sent, then each recv of
    /// one half sends that half's next actions with it, so the server steps one half
    /// while the other's results travel. The same env-steps as the unary rows.
    AsyncHalves,
}

/// `steps` steps of every env of `handle` (`batch` envs), as `Mode::AsyncHalves`.
async fn async_halves(c: &mut LoaderGymClient<tonic::transport::Channel>, handle: &str, batch: usize, steps: usize) {
    use pb::session_request::Request;
    let half = batch / 2;
    let send = |ids: Vec<u32>| pb::SendRequest { handle: handle.into(), actions: vec![0.5; ids.len()], env_ids: ids, ..Default::default() };
    let (tx, rx) = tokio::sync::mpsc::channel(4);
    let mut resp = c.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
    for ids in [(0..half as u32).collect(), (half as u32..batch as u32).collect()] {
        tx.send(pb::SessionRequest { request: Some(Request::Send(send(ids))) }).await.unwrap();
        resp.message().await.unwrap().unwrap();
    }
    let mut ids: Vec<u32> = Vec::new();
    // Two recvs a step of every env. Each recv but the first and the last sends the
    // half the one before it received: 2 + (2 steps - 2) halves sent, 2 steps received.
    for k in 0..2 * steps {
        let next = if k == 0 || k == 2 * steps - 1 { None } else { Some(send(std::mem::take(&mut ids))) };
        let recv = pb::RecvRequest { handle: handle.into(), batch_size: half as u32, send: next, ..Default::default() };
        tx.send(pb::SessionRequest { request: Some(Request::Recv(recv)) }).await.unwrap();
        match resp.message().await.unwrap().unwrap().response {
            Some(pb::session_response::Response::Recv(r)) => ids = r.env_ids,
            other => panic!("a recv's answer: {other:?}"),
        }
    }
}
