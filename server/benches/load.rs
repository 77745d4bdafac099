//! A bystander under load: one client's GetServerInfo and single-env Step latency
//! (p50, p99) alone, and while another client resets 32 rock-pile envs and runs a
//! 10,000-episode Evaluate on the same server. Rounds alternate idle and loaded;
//! the table gives every round and the median of the per-round ratios of loaded to
//! the idle round before it, with the idle rounds' own spread (the floor).
//! Run: `cargo bench -p loader-gym-server --bench load` (about three minutes on two
//! cores; each loaded round lasts as long as the 32 resets). The server, the load and
//! the bystander each have their own runtime. `LOADER_GYM_BENCH_NICE=0` runs the
//! compute threads at the async workers' priority, for comparison;
//! `LOADER_GYM_BENCH_ROUNDS` sets the rounds. `LOADER_GYM_BENCH_LOAD=render` makes
//! the load four clients each rendering 2048 x 2048 frames of their own env in a
//! loop instead (#51 item 7).

use std::time::{Duration, Instant};

use loader_gym_server::pb::loader_gym_client::LoaderGymClient;
use loader_gym_server::pb::{self, EnvConfig};
use tokio::runtime::Runtime;
use tonic::transport::Channel;

/// Calls of each kind the bystander makes per round.
const CALLS: usize = 2000;
/// Rounds of each kind.
const ROUNDS: usize = 4;

fn percentile(v: &mut [Duration], p: f64) -> f64 {
    v.sort();
    v[((v.len() as f64 - 1.0) * p).round() as usize].as_secs_f64() * 1e6
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

async fn connect(addr: &str) -> LoaderGymClient<Channel> {
    for _ in 0..100 {
        if let Ok(c) = LoaderGymClient::connect(addr.to_string()).await {
            return c;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    panic!("no server at {addr}");
}

/// The bystander's latencies: (GetServerInfo p50, p99, Step p50, p99) [us].
async fn bystander(c: &mut LoaderGymClient<Channel>, handle: &str) -> [f64; 4] {
    let (mut info, mut step) = (Vec::with_capacity(CALLS), Vec::with_capacity(CALLS));
    for i in 0..CALLS {
        let t = Instant::now();
        c.get_server_info(pb::GetServerInfoRequest {}).await.unwrap();
        info.push(t.elapsed());
        let t = Instant::now();
        c.step(pb::StepRequest { handle: handle.into(), actions: vec![(i % 5) as f32 / 4.0], ..Default::default() }).await.unwrap();
        step.push(t.elapsed());
    }
    [percentile(&mut info, 0.5), percentile(&mut info, 0.99), percentile(&mut step, 0.5), percentile(&mut step, 0.99)]
}

fn main() {
    let uptime = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let mut config = loader_gym_server::ServeConfig::default();
    if let Some(n) = std::env::var("LOADER_GYM_BENCH_NICE").ok().and_then(|v| v.parse().ok()) {
        config.compute_nice = n;
    }
    let server_rt = Runtime::new().unwrap();
    let listener = server_rt.block_on(tokio::net::TcpListener::bind("127.0.0.1:0")).unwrap();
    let addr = format!("http://{}", listener.local_addr().unwrap());
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let server = server_rt.spawn(loader_gym_server::run(
        listener,
        async move {
            let _ = stopped.await;
        },
        config.clone(),
    ));

    let render_load = std::env::var("LOADER_GYM_BENCH_LOAD").is_ok_and(|v| v == "render");
    // The load client: 32 rock-pile envs, created once (the render load: a reduced
    // env it does not use).
    // Its own runtime, on its own thread, that keeps the client's channel driven.
    let load_rt = tokio::runtime::Builder::new_multi_thread().worker_threads(1).enable_all().build().unwrap();
    // The render load: four clients, each with an env of its own to draw.
    let renderers: Vec<(LoaderGymClient<Channel>, String)> = if render_load {
        (0..4)
            .map(|_| {
                load_rt.block_on(async {
                    // A 2048 x 2048 frame is 12.6 MB, over tonic's default 4 MiB.
                    let mut c = connect(&addr).await.max_decoding_message_size(64 << 20);
                    let cfg = EnvConfig { machine: "st14".into(), ..Default::default() };
                    let h = c.create_envs(pb::CreateEnvsRequest { config: Some(cfg), num_envs: 1 }).await.unwrap().into_inner().handle;
                    c.reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), mask: vec![], ..Default::default() }).await.unwrap();
                    (c, h)
                })
            })
            .collect()
    } else {
        Vec::new()
    };
    let (heavy, rocks) = load_rt.block_on(async {
        let mut c = connect(&addr).await;
        let pile_model = if render_load { "reduced" } else { "rocks" };
        let cfg = EnvConfig { machine: "st14".into(), pile_model: pile_model.into(), ..Default::default() };
        let h = c.create_envs(pb::CreateEnvsRequest { config: Some(cfg), num_envs: 32 }).await.unwrap().into_inner().handle;
        (c, h)
    });

    // The bystander: its own thread and current-thread runtime, driven all the time
    // (so its connection answers the server's keepalive pings between rounds), told
    // when to measure.
    let (measure_tx, mut measure_rx) = tokio::sync::mpsc::channel::<std::sync::mpsc::Sender<[f64; 4]>>(1);
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let by_addr = addr.clone();
    let by_thread = std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
        rt.block_on(async move {
            let mut c = connect(&by_addr).await;
            let cfg = EnvConfig { machine: "st14".into(), ..Default::default() };
            let h = c.create_envs(pb::CreateEnvsRequest { config: Some(cfg), num_envs: 1 }).await.unwrap().into_inner().handle;
            c.reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), mask: vec![], ..Default::default() }).await.unwrap();
            bystander(&mut c, &h).await; // warm-up
            ready_tx.send(()).unwrap();
            while let Some(reply) = measure_rx.recv().await {
                reply.send(bystander(&mut c, &h).await).unwrap();
            }
        })
    });
    ready_rx.recv().unwrap();
    let measure = || {
        let (tx, rx) = std::sync::mpsc::channel();
        measure_tx.blocking_send(tx).unwrap();
        rx.recv().unwrap()
    };

    println!("host load average before the run: {}; compute threads at nice {}", uptime.trim(), config.compute_nice);
    println!(
        "bystander latency [us], {CALLS} calls of each kind per round; loaded = {}",
        if render_load {
            "four clients rendering 2048 x 2048 frames in a loop"
        } else {
            "another client resetting 32 rock-pile envs and running a 10,000-episode Evaluate"
        }
    );
    println!("| round | load | GetServerInfo p50 | GetServerInfo p99 | Step p50 | Step p99 | rock reset still running at the end |");
    println!("|---|---|---|---|---|---|---|");
    let mut idle_rows: Vec<[f64; 4]> = Vec::new();
    let mut ratios: Vec<[f64; 4]> = Vec::new();
    let rounds = std::env::var("LOADER_GYM_BENCH_ROUNDS").ok().and_then(|v| v.parse().ok()).unwrap_or(ROUNDS);
    for round in 0..rounds {
        let idle = measure();
        println!("| {round} | idle | {:.0} | {:.0} | {:.0} | {:.0} | |", idle[0], idle[1], idle[2], idle[3]);
        // Start the load on its own thread and runtime.
        let (started_tx, started_rx) = std::sync::mpsc::channel();
        let (stop_tx, mut stop_rx) = tokio::sync::oneshot::channel::<()>();
        let rocks_h = rocks.clone();
        let mut c = heavy.clone();
        if render_load {
            let load = load_rt.spawn({
                let renderers = renderers.clone();
                async move {
                    let mut tasks = Vec::new();
                    for (mut c, h) in renderers {
                        tasks.push(tokio::spawn(async move {
                            loop {
                                let r = pb::RenderRequest { handle: h.clone(), env_index: 0, width: 2048, height: 2048 };
                                c.render(r).await.unwrap();
                            }
                        }));
                    }
                    started_tx.send(()).unwrap();
                    let _ = stop_rx.await;
                    for t in tasks {
                        t.abort();
                    }
                    (0usize, false)
                }
            });
            started_rx.recv().unwrap();
            std::thread::sleep(Duration::from_millis(200));
            let loaded = measure();
            let _ = stop_tx.send(());
            let _ = load_rt.block_on(load).unwrap();
            println!("| {round} | loaded | {:.0} | {:.0} | {:.0} | {:.0} | |", loaded[0], loaded[1], loaded[2], loaded[3]);
            ratios.push(std::array::from_fn(|k| loaded[k] / idle[k]));
            idle_rows.push(idle);
            continue;
        }
        let load = load_rt.spawn(async move {
            let mut c2 = c.clone();
            let eval = pb::EvaluateRequest {
                machine: "st14".into(),
                policy: "case3".into(),
                seed: round as u64 * 10_000,
                episodes: 10_000,
                ..Default::default()
            };
            let mut stream = c2.evaluate(eval).await.unwrap().into_inner();
            let reset = tokio::spawn(async move {
                c.reset(pb::ResetRequest { handle: rocks_h, seed: Some(round as u64), mask: vec![], ..Default::default() }).await.unwrap();
            });
            // The Evaluate is streaming and the reset is under way.
            stream.message().await.unwrap();
            started_tx.send(()).unwrap();
            let mut episodes = 1usize;
            loop {
                tokio::select! {
                    m = stream.message() => match m.unwrap() { Some(_) => episodes += 1, None => break },
                    _ = &mut stop_rx => break,
                }
            }
            drop(stream); // Cancels the rest of the Evaluate.
            let running = !reset.is_finished();
            reset.await.unwrap();
            (episodes, running)
        });
        started_rx.recv().unwrap();
        std::thread::sleep(Duration::from_millis(200));
        let loaded = measure();
        let _ = stop_tx.send(());
        let (_episodes, running) = load_rt.block_on(load).unwrap();
        println!(
            "| {round} | loaded | {:.0} | {:.0} | {:.0} | {:.0} | {} |",
            loaded[0],
            loaded[1],
            loaded[2],
            loaded[3],
            if running { "yes" } else { "no" }
        );
        ratios.push(std::array::from_fn(|k| loaded[k] / idle[k]));
        idle_rows.push(idle);
    }
    let col = |rows: &[[f64; 4]], k: usize| rows.iter().map(|r| r[k]).collect::<Vec<f64>>();
    println!();
    println!("| metric | idle (median, min-max over rounds) [us] | loaded / idle, median of per-round ratios | per-round ratios |");
    println!("|---|---|---|---|");
    for (k, name) in ["GetServerInfo p50", "GetServerInfo p99", "Step p50", "Step p99"].iter().enumerate() {
        let idle = col(&idle_rows, k);
        let (lo, hi) = (idle.iter().copied().fold(f64::INFINITY, f64::min), idle.iter().copied().fold(0.0, f64::max));
        let r = col(&ratios, k);
        let each: Vec<String> = r.iter().map(|x| format!("{x:.2}")).collect();
        println!("| {name} | {:.0} ({lo:.0}-{hi:.0}) | {:.2} | {} |", median(idle.clone()), median(r.clone()), each.join(", "));
    }
    drop(measure_tx);
    by_thread.join().unwrap();
    let _ = stop.send(());
    let _ = server_rt.block_on(async { tokio::time::timeout(Duration::from_secs(20), server).await });
    let after = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("host load average after the run: {}", after.trim());
}
