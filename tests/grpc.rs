//! End-to-end tests of the gRPC server: the real server on 127.0.0.1:0, driven by a
//! real tonic client.

mod common;

use std::time::Duration;

use common::{client, create, evaluate_all, info, raw, reset, st14, start, step};
use loader_gym_server::Limits;
use loader_gym_server::pb::loader_gym_client::LoaderGymClient;
use loader_gym_server::pb::{self, AutoresetMode, EnvConfig, RevisionOverrides};
use tonic::Code;
use tonic::transport::Channel;

/// Env `i`'s info, every value to the bit, for comparisons.
fn row(b: &Option<pb::BatchInfo>, i: usize, actions: usize) -> String {
    let b = info(b);
    let bits = |v: &[f64]| v[i].to_bits();
    format!(
        "{} {} {} {} {} {} {} {} {} {} {} {} {:?}",
        b.phase[i],
        b.failure[i],
        bits(&b.dig_time_s),
        bits(&b.dig_work),
        bits(&b.payload_weighed_kg),
        bits(&b.payload_true_kg),
        bits(&b.reward_time),
        bits(&b.reward_work),
        bits(&b.reward_payload),
        bits(&b.reward_failure),
        bits(&b.time_s),
        b.episode[i],
        b.baseline_action.get(i * actions..(i + 1) * actions).map(|a| a.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
    )
}

#[tokio::test]
async fn discovery_names_versions_limits_and_spaces() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let info = c.get_server_info(pb::GetServerInfoRequest {}).await.unwrap().into_inner();
    assert_eq!(info.protocol_version, 3);
    assert_eq!(info.machines, vec!["r520s", "st14"]);
    assert!(info.tasks.contains(&"dig".to_string()) && info.policies.contains(&"case3".to_string()));
    let spec = c.get_spec(st14(AutoresetMode::NextStep)).await.unwrap().into_inner();
    assert_eq!(spec.dtype, "float32");
    assert_eq!(spec.observations.len(), 14);
    assert_eq!(spec.actions.len(), 1);
    assert_eq!(spec.actions[0].name, "bucket_valve");
    assert_eq!((spec.actions[0].low, spec.actions[0].high), (-1.0, 1.0));
    let force = spec.observations.iter().find(|o| o.name == "boom_force").unwrap();
    assert!(force.unit.contains("vehicle") && force.raw_high > 1e7 && force.high == 1.0, "{force:?}");
    let full = c.get_spec(EnvConfig { task: "full".into(), ..st14(AutoresetMode::NextStep) }).await.unwrap().into_inner();
    assert_eq!(
        full.actions.iter().map(|a| a.name.as_str()).collect::<Vec<_>>(),
        ["boom_valve", "bucket_valve", "throttle", "brake", "gear"]
    );
}

#[tokio::test]
async fn seeded_resets_repeat_and_unseeded_resets_continue_the_stream() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let h = create(&mut c, st14(AutoresetMode::NextStep), 1).await;
    let a = reset(&mut c, &h, Some(7)).await;
    let a2 = reset(&mut c, &h, None).await;
    let b = reset(&mut c, &h, Some(7)).await;
    let b2 = reset(&mut c, &h, None).await;
    assert_eq!(a.observations, b.observations);
    assert_eq!(a2.observations, b2.observations);
    assert_ne!(a.observations, a2.observations);
    assert_eq!(info(&a.info).phase[0], pb::Phase::Dig as i32, "the dig task starts at entry");
}

#[tokio::test]
async fn a_batch_steps_bit_for_bit_like_single_envs() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let n = 4;
    let batch = create(&mut c, st14(AutoresetMode::NextStep), n).await;
    let r = reset(&mut c, &batch, Some(10)).await;
    let mut singles = Vec::new();
    let mut single_obs = Vec::new();
    for i in 0..n {
        let h = create(&mut c, st14(AutoresetMode::NextStep), 1).await;
        single_obs.extend(reset(&mut c, &h, Some(10 + i as u64)).await.observations);
        singles.push(h);
    }
    assert_eq!(r.observations, single_obs);
    for k in 0..40 {
        let actions: Vec<f32> = (0..n).map(|i| ((k + i as i32) % 5) as f32 / 4.0).collect();
        let b = step(&mut c, &batch, actions.clone()).await.unwrap();
        for (i, h) in singles.iter().enumerate() {
            let one = step(&mut c, h, vec![actions[i]]).await.unwrap();
            let obs = &b.observations[i * 14..(i + 1) * 14];
            assert!(obs.iter().zip(&one.observations).all(|(x, y)| x.to_bits() == y.to_bits()), "step {k} env {i}");
            assert_eq!(b.rewards[i].to_bits(), one.rewards[0].to_bits());
            assert_eq!(row(&b.info, i, 1), row(&one.info, 0, 1));
        }
    }
}

/// A config whose episodes end by truncation a few steps after entry.
fn short(mode: AutoresetMode) -> EnvConfig {
    EnvConfig { episode_time_limit_s: 9.0, ..raw(st14(mode)) }
}

async fn step_until_end(c: &mut LoaderGymClient<Channel>, h: &str) -> (pb::StepResponse, pb::StepResponse) {
    let mut prev = step(c, h, vec![0.0]).await.unwrap();
    for _ in 0..400 {
        let r = step(c, h, vec![0.0]).await.unwrap();
        if r.terminated[0] || r.truncated[0] {
            return (prev, r);
        }
        prev = r;
    }
    panic!("the episode did not end");
}

#[tokio::test]
async fn next_step_autoreset_resets_on_the_step_after_the_end() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let h = create(&mut c, short(AutoresetMode::NextStep), 1).await;
    reset(&mut c, &h, Some(3)).await;
    let (_, end) = step_until_end(&mut c, &h).await;
    assert!(end.truncated[0] && !end.terminated[0]);
    assert_eq!(info(&end.info).episode[0], 0);
    let next = step(&mut c, &h, vec![0.7]).await.unwrap();
    assert!(!next.terminated[0] && !next.truncated[0]);
    assert_eq!(next.rewards[0], 0.0);
    assert_eq!(info(&next.info).episode[0], 1, "the step after the end is the new episode's reset");
    assert_ne!(next.observations, end.observations);
    assert_eq!(info(&next.info).time_s[0] as f32, next.observations[0], "observation 0 is the new episode's time");
}

#[tokio::test]
async fn same_step_autoreset_returns_the_final_observation_beside_the_reset_one() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let h = create(&mut c, short(AutoresetMode::SameStep), 1).await;
    reset(&mut c, &h, Some(3)).await;
    let (_, end) = step_until_end(&mut c, &h).await;
    assert!(end.has_final[0]);
    assert_eq!(info(&end.final_info).episode[0], 0);
    assert_eq!(info(&end.info).episode[0], 1);
    assert!(end.final_observations[0] >= 9.0, "final observation is at the time limit: {}", end.final_observations[0]);
    assert!(end.observations[0] < end.final_observations[0], "the returned observation is the reset one");
    // The same episode run with NEXT_STEP ends with the same final observation.
    let h2 = create(&mut c, short(AutoresetMode::NextStep), 1).await;
    reset(&mut c, &h2, Some(3)).await;
    let (_, end2) = step_until_end(&mut c, &h2).await;
    assert_eq!(end.final_observations, end2.observations);
}

#[tokio::test]
async fn disabled_autoreset_refuses_steps_until_a_masked_reset() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let h = create(&mut c, short(AutoresetMode::Disabled), 2).await;
    reset(&mut c, &h, Some(3)).await;
    let mut ended = None;
    for _ in 0..400 {
        let r = step(&mut c, &h, vec![0.0, 0.0]).await.unwrap();
        if let Some(i) = (0..2).find(|&i| r.terminated[i] || r.truncated[i]) {
            ended = Some(i);
            break;
        }
    }
    let i = ended.expect("an episode ended");
    let err = step(&mut c, &h, vec![0.0, 0.0]).await.unwrap_err();
    assert_eq!(err.code(), Code::FailedPrecondition);
    assert!(err.message().contains(&format!("env {i}")) && err.message().contains("mask"), "{}", err.message());
    let mask = (0..2).map(|k| k == i).collect();
    c.reset(pb::ResetRequest { handle: h.clone(), seed: None, mask, ..Default::default() }).await.unwrap();
    step(&mut c, &h, vec![0.0, 0.0]).await.unwrap();
}

#[tokio::test]
async fn evaluate_streams_what_the_harness_computes() {
    use loader_gym_controllers::{Alc, alc_preset};
    use loader_gym_episode::{EpisodeOptions, run_batch};
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let mut params = std::collections::HashMap::new();
    params.insert("target".to_string(), 11e6);
    let req = pb::EvaluateRequest {
        machine: "st14".into(),
        pile: "drift165_granite".into(),
        policy: "case3".into(),
        params,
        seed: 5,
        episodes: 6,
        include_traces: false,
        ..Default::default()
    };
    let got = evaluate_all(&mut c, req).await.unwrap();
    let m = loader_gym_plant::st14();
    let mut p = alc_preset(&m, "case3").unwrap();
    if let loader_gym_controllers::DigLaw::Admittance { law: loader_gym_controllers::AdmittanceLaw::TwoSidedP { target, .. }, .. } =
        &mut p.law
    {
        *target = 11e6;
    }
    let mut plant = loader_gym_plant::PlantParams::new(m, loader_gym_plant::pile_preset("drift165_granite").unwrap());
    plant.initial.lip_to_toe_m = 1.5;
    // No revision asked: the latest revision's plant knobs.
    let latest = loader_gym_server::gym::revision("revision", 0).unwrap().knobs_for("st14", loader_gym_plant::PileModel::Reduced);
    loader_gym_server::gym::apply_plant_knobs(&mut plant, "", &latest).unwrap();
    let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 120.0, record_trace: false, randomisation: None };
    let want = run_batch(&std::sync::Arc::new(plant), &Alc::new(p), &[5, 6, 7, 8, 9, 10], 1, &opts);
    assert_eq!(got.len(), 6);
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g.seed, w.metrics.seed);
        assert_eq!(g.dig_time_s, w.metrics.dig_time_s);
        assert_eq!(g.payload_weighed_kg, w.metrics.payload_weighed_kg);
        assert_eq!(g.payload_true_kg, w.metrics.payload_true_kg);
    }
}

#[tokio::test]
async fn evaluate_sets_any_policy_parameter_by_name_and_refuses_bad_ones_before_running() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let eval = |params: &[(&str, f64)]| pb::EvaluateRequest {
        machine: "r520s".into(),
        pile: "queens_limestone".into(),
        policy: "case2".into(),
        params: params.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        seed: 1,
        episodes: 2,
        include_traces: false,
        ..Default::default()
    };
    // A deep field by its dotted path and by its tail: both change the digs alike.
    let base = evaluate_all(&mut c, eval(&[])).await.unwrap();
    let by_path = evaluate_all(&mut c, eval(&[("law.valve.full_scale_velocity_mps", 0.02)])).await.unwrap();
    let by_tail = evaluate_all(&mut c, eval(&[("full_scale_velocity_mps", 0.02)])).await.unwrap();
    assert_eq!(by_path.len(), 2);
    assert_eq!(by_path, by_tail);
    assert_ne!(by_path[0].dig_time_s, base[0].dig_time_s);
    // Out of range, not a number, unknown, ambiguous: refused up front with the field and the allowed range.
    for (params, needles) in [
        (vec![("integral_max", -1.0)], vec!["law.law.integral_max", "[0, 1000000000000]"]),
        (vec![("kp", f64::NAN)], vec!["law.law.kp", "finite"]),
        (vec![("stuck.max_loops", 1.5)], vec!["stuck.max_loops", "whole number"]),
        (vec![("bogus", 1.0)], vec!["bogus", "unknown parameter", "law.law.ki"]),
        (vec![("deadband_compensation", 0.5)], vec!["ambiguous", "pose_control.deadband_compensation"]),
    ] {
        let e = evaluate_all(&mut c, eval(&params)).await.unwrap_err();
        assert_eq!(e.code(), Code::InvalidArgument, "{params:?}: {}", e.message());
        for n in needles {
            assert!(e.message().contains(n), "{params:?}: {n} not in {}", e.message());
        }
    }
}

#[tokio::test]
async fn bad_input_gets_the_right_code_and_names_the_field() {
    let s = start(Limits { max_envs: 8, ..Limits::default() }).await;
    let mut c = client(&s).await;
    let h = create(&mut c, st14(AutoresetMode::NextStep), 2).await;
    let e = step(&mut c, &h, vec![0.0, 0.0]).await.unwrap_err();
    assert_eq!(e.code(), Code::FailedPrecondition, "step before reset: {}", e.message());
    reset(&mut c, &h, Some(1)).await;
    let e = step(&mut c, &h, vec![0.0, f32::NAN]).await.unwrap_err();
    assert_eq!(e.code(), Code::InvalidArgument);
    assert!(e.message().contains("actions[1]") && e.message().contains("env 1") && e.message().contains("finite"), "{}", e.message());
    let e = step(&mut c, &h, vec![0.0, 1.5]).await.unwrap_err();
    assert!(e.code() == Code::InvalidArgument && e.message().contains("[-1, 1]"), "{}", e.message());
    let e = step(&mut c, &h, vec![0.0]).await.unwrap_err();
    assert!(
        e.code() == Code::InvalidArgument && e.message().contains("expected 2 envs x 1 components = 2 floats, got 1"),
        "{}",
        e.message()
    );
    let e = step(&mut c, "999", vec![0.0]).await.unwrap_err();
    assert!(e.code() == Code::NotFound && e.message().contains("handle = \"999\""), "{}", e.message());
    let e = c
        .create_envs(pb::CreateEnvsRequest { config: Some(EnvConfig { machine: "cat950".into(), ..Default::default() }), num_envs: 1 })
        .await
        .unwrap_err();
    assert!(
        e.code() == Code::InvalidArgument && e.message().contains("config.machine") && e.message().contains("r520s, st14"),
        "{}",
        e.message()
    );
    let e = c.get_spec(EnvConfig { control_period_s: 5.0, ..st14(AutoresetMode::NextStep) }).await.unwrap_err();
    assert!(e.code() == Code::InvalidArgument && e.message().contains("config.control_period_s"), "{}", e.message());
    let e = c.create_envs(pb::CreateEnvsRequest { config: Some(st14(AutoresetMode::NextStep)), num_envs: 7 }).await.unwrap_err();
    assert_eq!(e.code(), Code::ResourceExhausted, "{}", e.message());
    // With clipping asked for, the same out-of-range action is accepted.
    let clip = create(&mut c, EnvConfig { clip_actions: true, ..st14(AutoresetMode::NextStep) }, 1).await;
    reset(&mut c, &clip, Some(1)).await;
    step(&mut c, &clip, vec![1.5]).await.unwrap();
    // Nothing was lost: the first handle still steps.
    step(&mut c, &h, vec![0.0, 0.5]).await.unwrap();
}

#[tokio::test]
async fn a_session_that_disconnects_frees_its_envs() {
    let s = start(Limits { max_envs: 4, ..Limits::default() }).await;
    let mut c = client(&s).await;
    {
        let (tx, rx) = tokio::sync::mpsc::channel(4);
        let mut responses = c.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
        let create = pb::SessionRequest {
            request: Some(pb::session_request::Request::Create(pb::CreateEnvsRequest {
                config: Some(st14(AutoresetMode::NextStep)),
                num_envs: 3,
            })),
        };
        tx.send(create).await.unwrap();
        let r = responses.message().await.unwrap().unwrap();
        let Some(pb::session_response::Response::Create(made)) = r.response else { panic!("{r:?}") };
        let reset = pb::SessionRequest {
            request: Some(pb::session_request::Request::Reset(pb::ResetRequest {
                handle: made.handle,
                seed: Some(1),
                mask: vec![],
                ..Default::default()
            })),
        };
        tx.send(reset).await.unwrap();
        assert!(matches!(responses.message().await.unwrap().unwrap().response, Some(pb::session_response::Response::Reset(_))));
        // While the session lives, its 3 envs count against the limit of 4.
        let e = c.create_envs(pb::CreateEnvsRequest { config: Some(st14(AutoresetMode::NextStep)), num_envs: 3 }).await.unwrap_err();
        assert_eq!(e.code(), Code::ResourceExhausted);
    }
    // The stream is gone; its envs are freed shortly after.
    let mut ok = false;
    for _ in 0..50 {
        if c.create_envs(pb::CreateEnvsRequest { config: Some(st14(AutoresetMode::NextStep)), num_envs: 3 }).await.is_ok() {
            ok = true;
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert!(ok, "the session's envs were not freed");
}

#[tokio::test]
async fn idle_handles_expire() {
    let s = start(Limits { idle_timeout: Duration::from_millis(200), ..Limits::default() }).await;
    let mut c = client(&s).await;
    let h = create(&mut c, st14(AutoresetMode::NextStep), 1).await;
    tokio::time::sleep(Duration::from_millis(700)).await;
    let e = c.reset(pb::ResetRequest { handle: h, seed: Some(1), mask: vec![], ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn thirty_two_concurrent_clients_step_without_error() {
    let s = start(Limits::default()).await;
    let mut tasks = Vec::new();
    for k in 0..32u64 {
        let addr = s.addr.clone();
        tasks.push(tokio::spawn(async move {
            let mut c = LoaderGymClient::connect(addr).await.unwrap();
            let machine = if k % 2 == 0 { "st14" } else { "r520s" };
            let h = create(&mut c, EnvConfig { machine: machine.into(), ..Default::default() }, 2).await;
            reset(&mut c, &h, Some(k)).await;
            for i in 0..20 {
                step(&mut c, &h, vec![0.5, (i % 3) as f32 / 2.0]).await.unwrap();
            }
            c.close(pb::CloseRequest { handle: h }).await.unwrap();
        }));
    }
    for t in tasks {
        t.await.unwrap();
    }
}

#[tokio::test]
async fn health_reports_serving() {
    let s = start(Limits::default()).await;
    let _ = client(&s).await;
    let channel = tonic::transport::Endpoint::from_shared(s.addr.clone()).unwrap().connect().await.unwrap();
    let mut h = tonic_health::pb::health_client::HealthClient::new(channel);
    let r = h.check(tonic_health::pb::HealthCheckRequest { service: "loadergym.v3.LoaderGym".into() }).await.unwrap().into_inner();
    assert_eq!(r.status, tonic_health::pb::health_check_response::ServingStatus::Serving as i32);
}

#[tokio::test]
async fn reflection_lists_the_service_for_grpcurl() {
    use tonic_reflection::pb::v1::ServerReflectionRequest;
    use tonic_reflection::pb::v1::server_reflection_client::ServerReflectionClient;
    use tonic_reflection::pb::v1::server_reflection_request::MessageRequest;
    use tonic_reflection::pb::v1::server_reflection_response::MessageResponse;
    let s = start(Limits::default()).await;
    let _ = client(&s).await;
    let channel = tonic::transport::Endpoint::from_shared(s.addr.clone()).unwrap().connect().await.unwrap();
    let mut r = ServerReflectionClient::new(channel);
    let req = ServerReflectionRequest { host: String::new(), message_request: Some(MessageRequest::ListServices(String::new())) };
    let mut resp = r.server_reflection_info(tokio_stream::iter(vec![req])).await.unwrap().into_inner();
    let msg = resp.message().await.unwrap().unwrap();
    let Some(MessageResponse::ListServicesResponse(list)) = msg.message_response else { panic!("{msg:?}") };
    assert!(list.service.iter().any(|s| s.name == "loadergym.v3.LoaderGym"), "{list:?}");
}

#[tokio::test]
async fn an_agent_that_plays_the_baseline_action_digs_like_the_alc() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let h = create(&mut c, raw(st14(AutoresetMode::NextStep)), 1).await;
    let r = reset(&mut c, &h, Some(2)).await;
    // The reset info already carries the ALC's command for the first step.
    let mut action = info(&r.info).baseline_action.clone();
    assert_eq!(action.len(), 1);
    let mut total = 0.0;
    for _ in 0..2000 {
        let out = step(&mut c, &h, action.clone()).await.unwrap();
        total += out.rewards[0] as f64;
        let i = info(&out.info);
        if out.terminated[0] {
            assert_eq!(i.phase[0], pb::Phase::Done as i32, "{i:?}");
            let payload = i.payload_weighed_kg[0];
            assert!(payload > 10_000.0, "{i:?}");
            assert!(i.dig_time_s[0] > 3.0 && i.dig_work[0] > 0.0, "{i:?}");
            assert!((i.reward_payload[0] - payload / 1000.0).abs() < 1e-9);
            assert!(total > 0.0);
            return;
        }
        assert!(!out.truncated[0], "{i:?}");
        assert!(i.payload_weighed_kg[0].is_nan() && i.dig_time_s[0].is_nan(), "unset until the end");
        action = i.baseline_action.clone();
        assert_eq!(action.len(), 1);
    }
    panic!("the dig did not finish");
}

#[tokio::test]
async fn the_full_task_drives_the_machine_with_the_agents_commands() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let cfg = EnvConfig { task: "full".into(), episode_time_limit_s: 5.0, ..raw(st14(AutoresetMode::Disabled)) };
    let h = create(&mut c, cfg, 1).await;
    let r = reset(&mut c, &h, Some(1)).await;
    assert!(r.observations[11].abs() < 0.1, "wheel speed at rest (sensor noise only): {}", r.observations[11]);
    // Full throttle, no brake, first gear.
    let mut last = None;
    for _ in 0..40 {
        last = Some(step(&mut c, &h, vec![0.0, 0.0, 1.0, -1.0, 1.0]).await.unwrap());
    }
    let last = last.unwrap();
    assert!(last.observations[11] > 0.5, "the machine drives: wheel speed {}", last.observations[11]);
    assert_eq!(info(&last.info).baseline_action.len(), 5);
}

#[tokio::test]
async fn pile_randomisation_changes_the_dig_and_bad_ranges_are_named() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    async fn baseline_payload(c: &mut LoaderGymClient<Channel>, cfg: EnvConfig) -> f64 {
        let h = create(c, cfg, 1).await;
        let r = reset(c, &h, Some(4)).await;
        let mut action = info(&r.info).baseline_action.clone();
        for _ in 0..2000 {
            let out = step(c, &h, action.clone()).await.unwrap();
            if out.terminated[0] {
                return info(&out.info).payload_true_kg[0];
            }
            action = info(&out.info).baseline_action.clone();
        }
        panic!("no end");
    }
    // On the nominal plant, so that only the density differs between the two digs.
    let nominal = EnvConfig { nominal: true, ..st14(AutoresetMode::NextStep) };
    let plain = baseline_payload(&mut c, nominal.clone()).await;
    let dense = baseline_payload(&mut c, EnvConfig { rock_density_scale_min: 1.3, rock_density_scale_max: 1.3, ..nominal }).await;
    assert!(dense > 1.15 * plain, "denser rock, heavier load: {dense} vs {plain}");
    let e = c
        .get_spec(EnvConfig { pile_resistance_scale_min: 3.0, pile_resistance_scale_max: 3.0, ..st14(AutoresetMode::NextStep) })
        .await
        .unwrap_err();
    assert!(
        e.code() == Code::InvalidArgument && e.message().contains("config.pile_resistance_scale_min") && e.message().contains("[0.5, 2]"),
        "{}",
        e.message()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_rock_pile_is_selected_by_pile_model_and_a_bad_model_is_refused() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let server = c.get_server_info(pb::GetServerInfoRequest {}).await.unwrap().into_inner();
    assert_eq!(server.pile_models, vec!["reduced".to_string(), "rocks".to_string(), "multiscale".to_string()]);
    let rocks = EnvConfig { pile_model: "rocks".into(), ..st14(AutoresetMode::NextStep) };
    let h = create(&mut c, rocks.clone(), 1).await;
    let a = reset(&mut c, &h, Some(4)).await;
    let mut action = info(&a.info).baseline_action.clone();
    for _ in 0..40 {
        let out = step(&mut c, &h, action.clone()).await.unwrap();
        assert!(out.observations.iter().all(|v| v.is_finite()));
        action = info(&out.info).baseline_action.clone();
    }
    // Same seed on the reduced pile: another pile model, another trajectory.
    let hr = create(&mut c, st14(AutoresetMode::NextStep), 1).await;
    let b = reset(&mut c, &hr, Some(4)).await;
    assert_ne!(a.observations, b.observations, "the ALC's entry ends elsewhere on the rock pile");
    let e = c.get_spec(EnvConfig { pile_model: "sand".into(), ..st14(AutoresetMode::NextStep) }).await.unwrap_err();
    assert!(
        e.code() == Code::InvalidArgument
            && e.message().contains("config.pile_model")
            && e.message().contains("reduced, rocks, multiscale"),
        "{}",
        e.message()
    );
}

#[tokio::test]
async fn the_plants_variability_is_set_by_source_and_nominal_turns_it_off() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let first_obs = |r: &pb::ResetResponse| r.observations.clone();
    // Nominal: every seed starts the same dig; the study's plant does not.
    let nominal = create(&mut c, EnvConfig { nominal: true, ..st14(AutoresetMode::NextStep) }, 2).await;
    let r = reset(&mut c, &nominal, Some(10)).await;
    let k = r.observations.len() / 2;
    assert_eq!(r.observations[..k], r.observations[k..], "nominal envs 10 and 11 differ");
    let study = create(&mut c, st14(AutoresetMode::NextStep), 2).await;
    let r = reset(&mut c, &study, Some(10)).await;
    assert_ne!(r.observations[..k], r.observations[k..]);
    // One source alone (sensor noise) makes the seeds differ again.
    let off = pb::Range { min: 0.0, max: 0.0 };
    let only_sensors = EnvConfig {
        entry_variability: Some(off),
        floor_variability: Some(off),
        face_variability: Some(off),
        spillage_variability: Some(off),
        heterogeneity_variability: Some(off),
        sensor_variability: Some(pb::Range { min: 1.0, max: 1.0 }),
        ..st14(AutoresetMode::NextStep)
    };
    let h = create(&mut c, only_sensors, 2).await;
    let r = reset(&mut c, &h, Some(10)).await;
    assert_ne!(first_obs(&r)[..k], first_obs(&r)[k..]);
    // Bad ranges name the field and the range; nominal with a range is refused.
    let e = c
        .get_spec(EnvConfig { floor_variability: Some(pb::Range { min: 0.0, max: 7.0 }), ..st14(AutoresetMode::NextStep) })
        .await
        .unwrap_err();
    assert!(
        e.code() == Code::InvalidArgument && e.message().contains("floor_variability.max") && e.message().contains("[0, 5]"),
        "{}",
        e.message()
    );
    let e = c
        .get_spec(EnvConfig { face_variability: Some(pb::Range { min: 2.0, max: 1.0 }), ..st14(AutoresetMode::NextStep) })
        .await
        .unwrap_err();
    assert!(e.message().contains("face_variability.max") && e.message().contains("[2, 5]"), "{}", e.message());
    let e = c.get_spec(EnvConfig { nominal: true, entry_variability: Some(off), ..st14(AutoresetMode::NextStep) }).await.unwrap_err();
    assert!(e.message().contains("entry_variability") && e.message().contains("nominal"), "{}", e.message());
}

#[tokio::test]
async fn scaled_observations_are_the_raw_ones_mapped_onto_minus_one_to_one() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let scaling = |s: &str| Some(RevisionOverrides { observation_scaling: Some(s.into()), ..Default::default() });
    let raw_cfg = EnvConfig { overrides: scaling("raw"), ..st14(AutoresetMode::NextStep) };
    let scaled_cfg = EnvConfig { overrides: scaling("scaled"), ..raw_cfg.clone() };
    let raw_spec = c.get_spec(raw_cfg.clone()).await.unwrap().into_inner();
    let spec = c.get_spec(scaled_cfg.clone()).await.unwrap().into_inner();
    for (r, o) in raw_spec.observations.iter().zip(&spec.observations) {
        assert_eq!((o.low, o.high), (-1.0, 1.0), "{}", o.name);
        assert_eq!((o.raw_low, o.raw_high, &o.unit), (r.low, r.high, &r.unit), "{}", o.name);
        assert_eq!((r.raw_low, r.raw_high), (r.low, r.high), "{}", r.name);
    }
    let (hr, hs) = (create(&mut c, raw_cfg, 1).await, create(&mut c, scaled_cfg, 1).await);
    let (mut a, mut b) = (reset(&mut c, &hr, Some(5)).await.observations, reset(&mut c, &hs, Some(5)).await.observations);
    for t in 0..200 {
        for (k, o) in raw_spec.observations.iter().enumerate() {
            let want = 2.0 * (a[k] as f64 - o.low) / (o.high - o.low) - 1.0;
            assert!((b[k] as f64 - want).abs() < 1e-5, "step {t} {}: scaled {} vs raw {} mapped {want}", o.name, b[k], a[k]);
            assert!((-1.0..=1.0).contains(&b[k]));
        }
        a = step(&mut c, &hr, vec![0.5]).await.unwrap().observations;
        b = step(&mut c, &hs, vec![0.5]).await.unwrap().observations;
    }
}

#[tokio::test]
async fn the_alcs_pose_timeout_is_checked_and_revision_1s_is_15_s() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let timeout = |t: f64| EnvConfig {
        revision: 1,
        overrides: (t > 0.0 || t.is_nan()).then(|| RevisionOverrides { alc_pose_timeout_s: Some(t), ..Default::default() }),
        ..st14(AutoresetMode::Disabled)
    };
    for bad in [0.5, 601.0, f64::NAN, -3.0] {
        let e = c
            .get_spec(EnvConfig {
                overrides: Some(RevisionOverrides { alc_pose_timeout_s: Some(bad), ..Default::default() }),
                ..timeout(0.0)
            })
            .await
            .unwrap_err();
        assert!(
            e.code() == Code::InvalidArgument && e.message() == format!("config.overrides.alc_pose_timeout_s = {bad}: allowed [1, 600]"),
            "{}",
            e.message()
        );
    }
    // The ALC's own dig on an evaluation seed whose weighing pose takes over 15 s:
    // unset gives the same episode as 15, bit for bit, and fails at the weighing
    // pose; 30 weighs the load.
    let mut ends = Vec::new();
    for t in [0.0, 15.0, 30.0] {
        let h = create(&mut c, timeout(t), 1).await;
        let r = reset(&mut c, &h, Some(1_000_017)).await;
        let mut action = info(&r.info).baseline_action.clone();
        let mut rewards = Vec::new();
        loop {
            let r = step(&mut c, &h, action).await.unwrap();
            rewards.push(r.rewards[0]);
            let i = info(&r.info);
            if r.terminated[0] || r.truncated[0] {
                // The weighed payload as bits: NaN (nothing weighed) equals itself.
                ends.push((rewards, r.observations, i.failure[0].clone(), i.payload_weighed_kg[0].to_bits()));
                break;
            }
            action = i.baseline_action.clone();
        }
    }
    assert_eq!(ends[0], ends[1], "revision 1's is not 15 s");
    let weighed = |k: usize| f64::from_bits(ends[k].3);
    assert!(ends[0].2.starts_with("lift capacity exceeded") && weighed(0).is_nan(), "{:?}", (&ends[0].2, weighed(0)));
    assert!(ends[2].2.is_empty() && weighed(2) > 13_000.0, "{:?}", (&ends[2].2, weighed(2)));
}

#[tokio::test]
async fn the_payload_reward_as_captured_leaves_every_return_unchanged() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let plain = EnvConfig { revision: 1, ..st14(AutoresetMode::Disabled) };
    let shaped =
        EnvConfig { overrides: Some(RevisionOverrides { payload_reward_as_captured: Some(true), ..Default::default() }), ..plain.clone() };
    // A successful dig (curl 0.6), a failed one (no curl), and one cut by the time limit.
    for (curl, limit) in [(0.6f32, 0.0), (0.0, 0.0), (0.6, 14.0)] {
        let (a, b) = (
            create(&mut c, EnvConfig { episode_time_limit_s: limit, ..plain.clone() }, 1).await,
            create(&mut c, EnvConfig { episode_time_limit_s: limit, ..shaped.clone() }, 1).await,
        );
        reset(&mut c, &a, Some(11)).await;
        reset(&mut c, &b, Some(11)).await;
        let (mut ra, mut rb, mut early, mut steps) = (0.0f64, 0.0f64, 0.0f64, 0);
        for t in 0..4000 {
            steps = t;
            let x = step(&mut c, &a, vec![curl]).await.unwrap();
            let y = step(&mut c, &b, vec![curl]).await.unwrap();
            assert_eq!(x.observations, y.observations, "the same dynamics");
            ra += x.rewards[0] as f64;
            rb += y.rewards[0] as f64;
            if t < 100 {
                early += y.rewards[0] as f64 - x.rewards[0] as f64;
            }
            if x.terminated[0] || x.truncated[0] {
                assert_eq!((y.terminated[0], y.truncated[0]), (x.terminated[0], x.truncated[0]));
                break;
            }
        }
        assert!((ra - rb).abs() < 1e-3, "curl {curl}, limit {limit}: return {ra} without, {rb} with");
        assert!(steps > 100, "curl {curl}, limit {limit}: ended after {steps} steps");
        assert!(early > 0.1, "curl {curl}: captured material paid {early} in the first 5 s");
    }
}
