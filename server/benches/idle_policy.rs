//! The host's idle policy against the 256-env batch target: `--bench grpc`'s 256-env
//! Session drive-in (117 steps from a reset, packed arrays, the default server of 2
//! I/O threads) and the same batch stepped in-process, with this guest's idle vCPUs
//! halting at once (`haltpoll.guest_halt_poll_ns=0`, as this project's VMs boot) and
//! polling for up to 200 us before they halt (the haltpoll driver's own default), in
//! alternating rounds; beside them the TCP echo of a 256-env step's bytes and of a
//! single env's, and a single-env Session step. A halted vCPU is woken by an
//! interrupt that exits to the host; a polling one sees its wake-up in memory, so
//! the difference is what the hand-offs between threads on different vCPUs cost.
//!
//! It changes a kernel setting, so it runs only when asked
//! (`LOADER_GYM_BENCH_IDLE_POLICY=1`), as root, on a guest with the haltpoll cpuidle
//! driver; it puts the value it found back when it ends, panics or is interrupted
//! with Ctrl-C. Otherwise it prints the setting and what it would need. Run:
//! `LOADER_GYM_BENCH_IDLE_POLICY=1 cargo bench -p loader-gym-server --bench idle_policy`.

use std::time::{Duration, Instant};

use loader_gym_server::pb;
use loader_gym_server::pb::loader_gym_client::LoaderGymClient;
use prost::Message;

mod common;
use common::wire::{
    HALT_POLL, config, echo_latency, idle_policy, in_process, packed_actions, percentile, server, session_round_trips, session_steps,
};
use common::{median, spread};

/// Asks for the run (it changes `HALT_POLL` while it runs).
const ASK: &str = "LOADER_GYM_BENCH_IDLE_POLICY";

/// The settings compared [ns]: halting at once, and the driver's default poll.
const SETTINGS: [u64; 2] = [0, 200_000];

/// Pairs of alternating rounds.
const PAIRS: usize = 20;

/// The batch and its steps a round, as `--bench grpc`'s drive-in rows.
const BATCH: usize = 256;
const STEPS: usize = 117;

/// Single-env round trips a round, of each kind.
const CALLS: usize = 500;

/// Set once the bench is interrupted: no setting is written after the one put back.
static STOPPED: std::sync::Mutex<bool> = std::sync::Mutex::new(false);

/// Sets the poll [ns], unless the bench was interrupted.
fn set(ns: &str) {
    let stopped = STOPPED.lock().unwrap_or_else(|p| p.into_inner());
    if !*stopped {
        std::fs::write(HALT_POLL, ns).unwrap_or_else(|e| panic!("{HALT_POLL}: {e}"));
    }
}

/// Puts the setting found back when dropped.
struct Restore(String);

impl Drop for Restore {
    fn drop(&mut self) {
        if let Err(e) = std::fs::write(HALT_POLL, &self.0) {
            eprintln!("could not restore {HALT_POLL} to {}: {e}; write it back by hand", self.0.trim());
        }
    }
}

fn main() {
    let found = match std::fs::read_to_string(HALT_POLL) {
        Ok(v) => v,
        Err(e) => {
            println!("{HALT_POLL}: {e}: no haltpoll cpuidle driver here; nothing measured");
            return;
        }
    };
    println!("idle policy: {}", idle_policy());
    if std::env::var_os(ASK).is_none() {
        println!("nothing measured: set {ASK}=1 to compare halting and polling idle vCPUs (root; the value is put back after)");
        return;
    }
    // Writing the value found changes nothing, and shows whether this may write it.
    if let Err(e) = std::fs::write(HALT_POLL, &found) {
        println!("{HALT_POLL} is not writable here ({e}): run as root; nothing measured");
        return;
    }
    let restore = Restore(found.clone());
    let (rt, addr, echo) = server(2);
    // Ctrl-C: the setting back, then out, holding the lock so no round sets another.
    rt.spawn(async move {
        if tokio::signal::ctrl_c().await.is_ok() {
            let mut stopped = STOPPED.lock().unwrap_or_else(|p| p.into_inner());
            *stopped = true;
            let _ = std::fs::write(HALT_POLL, &found);
            std::process::exit(130);
        }
    });
    let client = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
    client.block_on(measure(addr, echo));
    drop(restore);
    drop(rt);
}

/// One round's figures: env-steps/s over gRPC and in-process, and p50s [us] of the
/// echo of a 256-env step's bytes, of a single env's, and of a single-env Session step.
#[derive(Clone, Copy)]
struct Round {
    grpc: f64,
    local: f64,
    echo_batch: f64,
    echo_single: f64,
    single: f64,
}

async fn measure(addr: String, echo: String) {
    tokio::time::sleep(Duration::from_millis(100)).await;
    let channel = tonic::transport::Endpoint::from_shared(addr).unwrap().tcp_nodelay(true).connect().await.unwrap();
    let mut c = LoaderGymClient::new(channel).max_decoding_message_size(64 << 20);
    let actions = vec![0.5f32; BATCH];
    // A 256-env step's bytes each way, and a single env's, from real steps.
    let client = c.clone();
    let sizes = |envs: usize| {
        let mut c = client.clone();
        async move {
            let h =
                c.create_envs(pb::CreateEnvsRequest { config: Some(config()), num_envs: envs as u32 }).await.unwrap().into_inner().handle;
            c.reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), mask: vec![], ..Default::default() }).await.unwrap();
            let req =
                pb::StepRequest { handle: h.clone(), actions_packed: packed_actions(&vec![0.5; envs]), packed: true, ..Default::default() };
            let resp = c.step(req.clone()).await.unwrap().into_inner();
            (h, req, resp.encoded_len())
        }
    };
    let (batch_handle, batch_req, batch_bytes) = sizes(BATCH).await;
    c.close(pb::CloseRequest { handle: batch_handle }).await.unwrap();
    let (single_handle, single_req, single_bytes) = sizes(1).await;
    let (tx, rx) = tokio::sync::mpsc::channel(1);
    let mut single_session = c.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
    let mut rounds: [Vec<Round>; 2] = [Vec::new(), Vec::new()];
    // One pair first, not counted: the server's and the pool's threads started.
    for r in 0..2 * (PAIRS + 1) {
        let k = r % 2;
        set(&SETTINGS[k].to_string());
        tokio::time::sleep(Duration::from_millis(20)).await;
        let h = c.create_envs(pb::CreateEnvsRequest { config: Some(config()), num_envs: BATCH as u32 }).await.unwrap().into_inner().handle;
        c.reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), mask: vec![], ..Default::default() }).await.unwrap();
        let t0 = Instant::now();
        session_steps(&mut c, &h, &actions, STEPS).await;
        let grpc = (STEPS * BATCH) as f64 / t0.elapsed().as_secs_f64();
        c.close(pb::CloseRequest { handle: h }).await.unwrap();
        let local = in_process(BATCH, &actions, STEPS);
        let echo_batch = percentile(&mut echo_latency(&echo, batch_req.encoded_len(), batch_bytes, CALLS / 5).await, 0.5);
        let echo_single = percentile(&mut echo_latency(&echo, single_req.encoded_len(), single_bytes, CALLS).await, 0.5);
        let single = percentile(&mut session_round_trips(&tx, &mut single_session, &single_req, CALLS).await, 0.5);
        if r >= 2 {
            rounds[k].push(Round { grpc, local, echo_batch, echo_single, single });
        }
    }
    drop(tx);
    c.close(pb::CloseRequest { handle: single_handle }).await.unwrap();
    println!("host load average: {}", std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim());
    println!(
        "{BATCH}-env Session drive-in ({STEPS} steps from a reset, packed arrays, server of 2 I/O threads) against in-process, and round trips, with idle vCPUs halting at once or polling first; {PAIRS} pairs of alternating rounds (a step: {} B request, {batch_bytes} B response; a single env's: {single_bytes} B response)",
        batch_req.encoded_len()
    );
    println!(
        "| idle vCPUs ({HALT_POLL}) | {BATCH}-env gRPC env-steps/s | in-process env-steps/s | gRPC / in-process, median of per-round ratios | TCP echo of a {BATCH}-env step's bytes, p50 us | TCP echo of a single env's, p50 us | single-env Session step, p50 us |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (k, name) in ["halt at once (0 ns)", "poll first (200,000 ns)"].iter().enumerate() {
        let col = |f: fn(&Round) -> f64, digits| spread(&rounds[k].iter().map(f).collect::<Vec<_>>(), digits);
        println!(
            "| {name} | {} | {} | {} | {} | {} | {} |",
            col(|r| r.grpc, 0),
            col(|r| r.local, 0),
            col(|r| r.grpc / r.local, 2),
            col(|r| r.echo_batch, 1),
            col(|r| r.echo_single, 1),
            col(|r| r.single, 1)
        );
    }
    let per_pair = |f: fn(&Round) -> f64| {
        let v: Vec<f64> = rounds[1].iter().zip(&rounds[0]).map(|(p, h)| f(p) / f(h)).collect();
        format!("{:.2}x", median(&v))
    };
    println!(
        "polling over halting, median of per-pair ratios: gRPC env-steps/s {}, in-process {}; echo of a {BATCH}-env step's bytes {} the time, single-env Session step {}",
        per_pair(|r| r.grpc),
        per_pair(|r| r.local),
        per_pair(|r| r.echo_batch),
        per_pair(|r| r.single)
    );
}
