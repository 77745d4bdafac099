//! Regression tests of the server defects a hostile client found (issue #14): one
//! client's long call, memory, a worker's panic, a broken Session, shutdown with
//! streams open, unbounded echoes and the size-limit status, and live load. The
//! security and transport defects are in `security.rs`.

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use common::{channel, client, create, eventually, raw_stream, reset, server_info, st14, start, step};
use loader_gym_server::pb::{self, AutoresetMode, EnvConfig};
use loader_gym_server::{Limits, ServeConfig};
use prost::Message;
use tonic::Code;

fn rocks() -> EnvConfig {
    EnvConfig { pile_model: "rocks".into(), ..st14(AutoresetMode::NextStep) }
}

/// Defect 1: long resets on rock-pile handles ran on the async workers and froze
/// every other client. Two of them now run while a bystander's calls all complete:
/// the bystander finishes first (an ordering, not a timing).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn long_resets_on_other_handles_hold_up_no_bystander() {
    let s = start(Limits::default()).await;
    let mut heavy = Vec::new();
    let done = Arc::new(AtomicBool::new(false));
    for k in 0..2u64 {
        let mut c = client(&s).await;
        let h = create(&mut c, rocks(), 3).await;
        let done = done.clone();
        heavy.push(tokio::spawn(async move {
            for seed in 0..2 {
                reset(&mut c, &h, Some(10 * k + seed)).await;
            }
            done.store(true, Ordering::SeqCst);
        }));
    }
    // Both long resets are under way (each takes seconds on two cores).
    tokio::time::sleep(Duration::from_millis(300)).await;
    let mut c = client(&s).await;
    let h = create(&mut c, st14(AutoresetMode::NextStep), 1).await;
    reset(&mut c, &h, Some(1)).await;
    for i in 0..20 {
        let load = server_info(&mut c).await;
        assert_eq!(load.live_envs, 7);
        step(&mut c, &h, vec![(i % 3) as f32 / 2.0]).await.unwrap();
    }
    assert!(!done.load(Ordering::SeqCst), "the bystander's 40 calls waited for the long resets");
    for t in heavy {
        t.await.unwrap();
    }
}

/// Defect 2: repeated observation names multiplied an env's memory, a batch whose
/// responses could not fit the message limit was created anyway, and nothing
/// bounded the memory the envs take.
#[tokio::test]
async fn requests_are_admitted_by_their_cost() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let repeated = EnvConfig { observations: vec!["time".into(), "boom_force".into(), "time".into()], ..st14(AutoresetMode::NextStep) };
    let e = c.create_envs(pb::CreateEnvsRequest { config: Some(repeated), num_envs: 1 }).await.unwrap_err();
    assert!(
        e.code() == Code::InvalidArgument
            && e.message().contains("config.observations[2]")
            && e.message().contains("repeats config.observations[0]"),
        "{}",
        e.message()
    );
    // A million names (about 6 MB of request) are refused without building anything.
    let million = EnvConfig { observations: vec!["time".into(); 1_000_000], ..st14(AutoresetMode::NextStep) };
    let e = c.create_envs(pb::CreateEnvsRequest { config: Some(million), num_envs: 256 }).await.unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument, "{}", e.message());
    assert!(e.message().len() < 300, "{}", e.message());
    let s = start(Limits { max_message_bytes: 256 << 10, memory_budget_bytes: 60 << 20, ..Limits::default() }).await;
    let mut c = client(&s).await;
    // 1,024 envs whose Step responses exceed a 256 KiB message limit: refused up front.
    let e = c.create_envs(pb::CreateEnvsRequest { config: Some(st14(AutoresetMode::SameStep)), num_envs: 1024 }).await.unwrap_err();
    assert!(e.code() == Code::ResourceExhausted && e.message().contains("message limit of 262144 bytes"), "{}", e.message());
    assert_eq!(server_info(&mut c).await.live_handles, 0);
    // The rock pile costs 25 MiB an env: two fit the 60 MiB budget, a third does not.
    let h = create(&mut c, rocks(), 2).await;
    let load = server_info(&mut c).await;
    assert_eq!((load.memory_used_bytes, load.memory_budget_bytes), (50 << 20, 60 << 20));
    let e = c.create_envs(pb::CreateEnvsRequest { config: Some(rocks()), num_envs: 1 }).await.unwrap_err();
    assert!(e.code() == Code::ResourceExhausted && e.message().contains("memory budget"), "{}", e.message());
    c.close(pb::CloseRequest { handle: h }).await.unwrap();
    create(&mut c, rocks(), 1).await;
}

/// Defect 3: out-of-range policy parameters reached the workers, which panicked,
/// and the stream ended OK with no episodes. The controllers' validation refuses
/// them up front. (A worker's panic becoming INTERNAL is the service's unit test.)
#[tokio::test]
async fn evaluate_refuses_parameters_the_controller_would_panic_on() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let r = pb::EvaluateRequest {
        machine: "r520s".into(),
        pile: String::new(),
        policy: "case2".into(),
        params: [("integral_max".to_string(), -1.0)].into(),
        seed: 1,
        episodes: 4,
        include_traces: false,
        ..Default::default()
    };
    let e = c.evaluate(r.clone()).await.unwrap_err();
    assert!(e.code() == Code::InvalidArgument && e.message().contains("integral_max"), "{}", e.message());
    // Values without a physical sign: no target force, no gain, no entry force, no
    // throttle (each dig would run to its timeout doing nothing). Case 3's law is
    // proportional, so its gain must be positive; the PI's may be 0 beside an integral.
    for (policy, param, v) in
        [("case2", "target", 0.0), ("case2", "entry_force", -1.0), ("case2", "throttle", 0.0), ("case3", "kp", 0.0), ("case3", "kp", -1e-9)]
    {
        let bad =
            pb::EvaluateRequest { machine: "st14".into(), policy: policy.into(), params: [(param.to_string(), v)].into(), ..r.clone() };
        let bad = if policy == "case2" { pb::EvaluateRequest { machine: "r520s".into(), ..bad } } else { bad };
        let e = c.evaluate(bad).await.unwrap_err();
        let field = format!("params[{param:?}]");
        assert!(e.code() == Code::InvalidArgument && e.message().starts_with(&format!("{field}: ")), "{policy} {param}: {}", e.message());
        assert!(e.message().contains("allowed a finite number in (0, "), "{}", e.message());
    }
}

/// Defect 4: undecodable bytes on a Session ended it with OK, left the next request
/// unanswered and freed its handle silently. Now the stream ends with a non-OK
/// status and the handle is freed.
#[tokio::test]
async fn a_session_fed_garbage_ends_with_an_error_status() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let ch = channel(&s.addr).await;
    let create = pb::SessionRequest {
        request: Some(pb::session_request::Request::Create(pb::CreateEnvsRequest {
            config: Some(st14(AutoresetMode::NextStep)),
            num_envs: 1,
        })),
    };
    let (tx, rx) = tokio::sync::mpsc::channel(4);
    let mut replies = raw_stream(&ch, "Session", tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap();
    tx.send(create.encode_to_vec()).await.unwrap();
    let first = pb::SessionResponse::decode(&replies.message().await.unwrap().unwrap()[..]).unwrap();
    assert!(matches!(first.response, Some(pb::session_response::Response::Create(_))), "{first:?}");
    assert_eq!(server_info(&mut c).await.sessions, 1);
    tx.send(vec![0xff, 0xff, 0xff, 0xff]).await.unwrap();
    let end = replies.message().await.unwrap_err();
    assert_ne!(end.code(), Code::Ok);
    assert!(end.message().contains("session"), "{}", end.message());
    assert!(eventually(Duration::from_secs(5), || async { server_info(&mut client(&s).await).await.live_handles == 0 }).await);
    // An in-band mistake (a step on no handle) stays in-band: the stream goes on.
    let (tx, rx) = tokio::sync::mpsc::channel(4);
    let mut replies = raw_stream(&ch, "Session", tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap();
    let bad = pb::SessionRequest {
        request: Some(pb::session_request::Request::Step(pb::StepRequest { handle: "nope".into(), actions: vec![], ..Default::default() })),
    };
    for _ in 0..2 {
        tx.send(bad.encode_to_vec()).await.unwrap();
        let r = pb::SessionResponse::decode(&replies.message().await.unwrap().unwrap()[..]).unwrap();
        let Some(pb::session_response::Response::Error(e)) = r.response else { panic!("{r:?}") };
        assert_eq!(e.code, Code::NotFound as i32);
    }
}

/// Defect 5 (in process): shutdown with a Session and an Evaluate open. Health turns
/// NOT_SERVING, new work is UNAVAILABLE, the Evaluate stops with UNAVAILABLE, the
/// Session ends with UNAVAILABLE after the grace, and the server returns.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_drains_open_streams_and_returns() {
    let mut s =
        start(ServeConfig { limits: Limits { shutdown_grace: Duration::from_millis(800), ..Limits::default() }, ..Default::default() })
            .await;
    let mut c = client(&s).await;
    let (tx, rx) = tokio::sync::mpsc::channel(4);
    let mut session = c.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
    let eval = pb::EvaluateRequest { machine: "st14".into(), policy: "case3".into(), seed: 1, episodes: 100_000, ..Default::default() };
    let mut evaluate = c.evaluate(eval).await.unwrap().into_inner();
    assert!(evaluate.message().await.unwrap().is_some(), "the Evaluate streams");
    s.signal();
    let ch = channel(&s.addr).await;
    let health = tonic_health::pb::health_client::HealthClient::new(ch);
    let not_serving = tonic_health::pb::health_check_response::ServingStatus::NotServing as i32;
    assert!(
        eventually(Duration::from_secs(5), || {
            let mut h = health.clone();
            async move {
                h.check(tonic_health::pb::HealthCheckRequest { service: "loadergym.v3.LoaderGym".into() })
                    .await
                    .is_ok_and(|r| r.into_inner().status == not_serving)
            }
        })
        .await
    );
    let e = c.create_envs(pb::CreateEnvsRequest { config: Some(st14(AutoresetMode::NextStep)), num_envs: 1 }).await.unwrap_err();
    assert_eq!(e.code(), Code::Unavailable, "{}", e.message());
    assert!(server_info(&mut c).await.draining);
    let mut episodes = 1;
    let end = loop {
        match evaluate.message().await {
            Ok(Some(_)) => episodes += 1,
            Ok(None) => panic!("the Evaluate ended OK after {episodes} episodes"),
            Err(e) => break e,
        }
    };
    assert_eq!(end.code(), Code::Unavailable, "{}", end.message());
    assert!(episodes < 1000, "the Evaluate went on for {episodes} episodes");
    let end = session.message().await.unwrap_err();
    assert_eq!(end.code(), Code::Unavailable, "{}", end.message());
    drop(tx);
    assert!(s.stop(Duration::from_secs(10)).await, "the server did not return");
}

/// Defect 8: a 100,000-character machine name came back as a metadata-size transport
/// error; the message-size limit answered OUT_OF_RANGE.
#[tokio::test]
async fn long_input_is_echoed_cut_and_size_limits_are_resource_exhausted() {
    let s = start(Limits { max_message_bytes: 8192, ..Limits::default() }).await;
    let mut c = client(&s).await;
    let long = EnvConfig { machine: "m".repeat(7000), ..Default::default() };
    let e = c.get_spec(long).await.unwrap_err();
    assert!(e.code() == Code::InvalidArgument && e.message().contains("(7000 characters)") && e.message().len() < 400, "{}", e.message());
    let e = c.step(pb::StepRequest { handle: "x".into(), actions: vec![0.0; 4000], ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), Code::ResourceExhausted, "request over the limit: {}", e.message());
    // A response over the limit (an episode's trace) ends the stream alike.
    let eval = pb::EvaluateRequest {
        machine: "st14".into(),
        policy: "case3".into(),
        seed: 1,
        episodes: 1,
        include_traces: true,
        ..Default::default()
    };
    let mut stream = c.evaluate(eval).await.unwrap().into_inner();
    let e = stream.message().await.unwrap_err();
    assert_eq!(e.code(), Code::ResourceExhausted, "response over the limit: {}", e.message());
    // Unbounded: a 100,000-character name is INVALID_ARGUMENT with a short message.
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let e = c.get_spec(EnvConfig { machine: "m".repeat(100_000), ..Default::default() }).await.unwrap_err();
    assert!(e.code() == Code::InvalidArgument && e.message().len() < 400, "{:?}: {}", e.code(), e.message());
    let d = tonic_types::StatusExt::get_details_bad_request(&e).expect("BadRequest details");
    assert_eq!(d.field_violations[0].field, "config.machine");
}

/// Defect 9: nothing reported live load.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn server_info_reports_live_load() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let idle = server_info(&mut c).await;
    assert_eq!((idle.live_envs, idle.live_handles, idle.sessions, idle.running_evaluates, idle.memory_used_bytes), (0, 0, 0, 0, 0));
    assert!(idle.connections >= 1 && idle.max_connections == 256 && !idle.draining);
    let a = create(&mut c, st14(AutoresetMode::NextStep), 2).await;
    let _b = create(&mut c, st14(AutoresetMode::NextStep), 1).await;
    let (_tx, rx) = tokio::sync::mpsc::channel::<pb::SessionRequest>(1);
    let _session = c.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
    let eval = pb::EvaluateRequest { machine: "st14".into(), policy: "case3".into(), seed: 1, episodes: 10_000, ..Default::default() };
    let evaluate = c.evaluate(eval).await.unwrap().into_inner();
    let busy = server_info(&mut c).await;
    assert_eq!((busy.live_envs, busy.live_handles, busy.sessions, busy.running_evaluates), (3, 2, 1, 1));
    assert!(busy.memory_used_bytes > 0);
    drop(evaluate);
    c.close(pb::CloseRequest { handle: a }).await.unwrap();
    assert!(
        eventually(Duration::from_secs(10), || async { server_info(&mut client(&s).await).await.running_evaluates == 0 }).await,
        "a dropped Evaluate stops"
    );
    let after = server_info(&mut c).await;
    assert_eq!((after.live_envs, after.live_handles), (1, 1));
}
