//! Asynchronous steps (Session send/recv, EnvPool's manner), steps of some envs, and
//! packed arrays, end to end against a real server: the same trajectories bit for
//! bit as synchronous steps, envs received in the order they finished, and every
//! misuse answered in-band with a message naming the field, the stream still serving.

mod common;

use std::time::Duration;

use common::{Server, client, create, info, reset, st14, start, step};
use loader_gym_server::Limits;
use loader_gym_server::pb::session_request::Request as Q;
use loader_gym_server::pb::session_response::Response as A;
use loader_gym_server::pb::{self, AutoresetMode};
use prost::Message;
use tokio::sync::mpsc;
use tonic::Streaming;

/// A Session stream: send a request, read its response.
struct Session {
    tx: mpsc::Sender<pb::SessionRequest>,
    rx: Streaming<pb::SessionResponse>,
}

impl Session {
    async fn open(s: &Server) -> Session {
        let mut c = client(s).await;
        let (tx, rx) = mpsc::channel(16);
        let rx = c.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
        Session { tx, rx }
    }

    async fn call(&mut self, q: Q) -> A {
        self.tx.send(pb::SessionRequest { request: Some(q) }).await.unwrap();
        let r = tokio::time::timeout(Duration::from_secs(60), self.rx.message()).await.expect("a session reply hung");
        r.unwrap().unwrap().response.unwrap()
    }

    async fn send(&mut self, handle: &str, env_ids: Vec<u32>, actions: Vec<f32>) -> A {
        self.call(Q::Send(pb::SendRequest { handle: handle.into(), env_ids, actions, ..Default::default() })).await
    }

    async fn recv(&mut self, handle: &str, batch_size: u32) -> A {
        self.call(Q::Recv(pb::RecvRequest { handle: handle.into(), batch_size, packed: false, send: None })).await
    }
}

/// Env `e`'s action at step `t`: a deterministic sweep across the bucket's range.
fn action(e: u32, t: usize) -> f32 {
    ((t as f32) * 0.13 + e as f32).sin()
}

/// One env's step: observation, reward, terminated, truncated, episode.
type EnvStep = (Vec<f32>, f32, bool, bool, u32);

fn split(r: &pb::StepResponse, ids: &[u32]) -> Vec<(u32, EnvStep)> {
    let k = r.observations.len() / r.rewards.len();
    let i = info(&r.info);
    ids.iter()
        .enumerate()
        .map(|(j, &e)| (e, (r.observations[j * k..(j + 1) * k].to_vec(), r.rewards[j], r.terminated[j], r.truncated[j], i.episode[j])))
        .collect()
}

fn error(a: A) -> pb::SessionError {
    match a {
        A::Error(e) => e,
        other => panic!("expected an error, got {other:?}"),
    }
}

/// EnvPool's loop on a Session: two halves in flight, receive one half, send it on
/// (alone, or carried by the next recv). Each env's steps, and the order of the recvs.
async fn envpool_loop(srv: &Server, cfg: pb::EnvConfig, n: u32, steps: usize, combined: bool) -> (Vec<Vec<EnvStep>>, Vec<Vec<u32>>) {
    let mut s = Session::open(srv).await;
    let A::Create(made) = s.call(Q::Create(pb::CreateEnvsRequest { config: Some(cfg), num_envs: n })).await else { panic!() };
    let h = made.handle;
    let A::Reset(_) = s.call(Q::Reset(pb::ResetRequest { handle: h.clone(), seed: Some(3), ..Default::default() })).await else { panic!() };
    let mut got: Vec<Vec<EnvStep>> = vec![Vec::new(); n as usize];
    let mut next_t = vec![0usize; n as usize];
    for half in [vec![2, 3], vec![0, 1]] {
        let acts = half.iter().map(|&e: &u32| action(e, 0)).collect();
        let A::Send(sent) = s.send(&h, half.clone(), acts).await else { panic!() };
        assert!(sent.in_flight == 2 || sent.in_flight == 4, "{sent:?}");
        for &e in &half {
            next_t[e as usize] = 1;
        }
    }
    let mut order = Vec::new();
    let mut carried: Option<pb::SendRequest> = None;
    while got.iter().any(|g| g.len() < steps) {
        let A::Recv(r) = s.call(Q::Recv(pb::RecvRequest { handle: h.clone(), batch_size: 2, packed: false, send: carried.take() })).await
        else {
            panic!()
        };
        assert_eq!(r.env_ids.len(), 2, "{r:?}");
        order.push(r.env_ids.clone());
        for (e, st) in split(&r, &r.env_ids) {
            got[e as usize].push(st);
        }
        let again: Vec<u32> = r.env_ids.iter().copied().filter(|&e| next_t[e as usize] < steps).collect();
        if !again.is_empty() {
            let actions = again.iter().map(|&e| action(e, next_t[e as usize])).collect();
            let send = pb::SendRequest { handle: h.clone(), env_ids: again.clone(), actions, ..Default::default() };
            if combined {
                carried = Some(send);
            } else {
                let A::Send(_) = s.call(Q::Send(send)).await else { panic!() };
            }
            for &e in &again {
                next_t[e as usize] += 1;
            }
        }
    }
    (got, order)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn send_and_recv_give_the_synchronous_trajectories_in_the_order_envs_finished() {
    let mut srv = start(Limits::default()).await;
    let mut c = client(&srv).await;
    let (n, steps) = (4u32, 60usize);
    // Same-step autoreset, so episodes end and restart inside the run.
    let cfg = pb::EnvConfig { episode_time_limit_s: 1.0, ..st14(AutoresetMode::SameStep) };
    let sync = create(&mut c, cfg.clone(), n).await;
    reset(&mut c, &sync, Some(3)).await;
    let mut want: Vec<Vec<EnvStep>> = vec![Vec::new(); n as usize];
    for t in 0..steps {
        let r = step(&mut c, &sync, (0..n).map(|e| action(e, t)).collect()).await.unwrap();
        for (e, s) in split(&r, &(0..n).collect::<Vec<_>>()) {
            want[e as usize].push(s);
        }
    }
    assert!(want[0].iter().any(|s| s.2 || s.3), "no episode ended: the test would not cover autoreset");

    // Sends alone, then sends carried by the recv that follows them (one message).
    for combined in [false, true] {
        let (got, order) = envpool_loop(&srv, cfg.clone(), n, steps, combined).await;
        assert_eq!(got, want, "asynchronous steps changed a trajectory (combined: {combined})");
        // Sends on a handle finish in the order sent: the halves alternate, 2-3 first.
        assert_eq!(order[0], vec![2, 3]);
        assert_eq!(order[1], vec![0, 1]);
        assert!(order.iter().zip(order.iter().skip(1)).all(|(a, b)| a != b), "{order:?}");
    }
    assert!(srv.stop(Duration::from_secs(10)).await);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn some_envs_and_packed_arrays_carry_the_same_values() {
    let mut srv = start(Limits::default()).await;
    let mut c = client(&srv).await;
    let (a, b) = (create(&mut c, st14(AutoresetMode::SameStep), 3).await, create(&mut c, st14(AutoresetMode::SameStep), 3).await);
    let ra = reset(&mut c, &a, Some(9)).await;
    let rb = c.reset(pb::ResetRequest { handle: b.clone(), seed: Some(9), packed: true, ..Default::default() }).await.unwrap().into_inner();
    let floats = |v: &[u8]| v.chunks_exact(4).map(|x| f32::from_le_bytes(x.try_into().unwrap())).collect::<Vec<_>>();
    assert!(rb.observations.is_empty());
    assert_eq!(floats(&rb.packed.unwrap().observations), ra.observations);
    for t in 0..40 {
        let acts: Vec<f32> = (0..3).map(|e| action(e, t)).collect();
        let plain = step(&mut c, &a, acts.clone()).await.unwrap();
        let packed = c
            .step(pb::StepRequest {
                handle: b.clone(),
                actions_packed: acts.iter().flat_map(|x| x.to_le_bytes()).collect(),
                packed: true,
                ..Default::default()
            })
            .await
            .unwrap()
            .into_inner();
        let p = packed.packed.as_ref().unwrap();
        assert!(packed.observations.is_empty() && packed.rewards.is_empty());
        assert_eq!(floats(&p.observations), plain.observations);
        assert_eq!(floats(&p.rewards), plain.rewards);
        assert_eq!(p.terminated, plain.terminated.iter().map(|&x| x as u8).collect::<Vec<_>>());
        assert_eq!(p.truncated, plain.truncated.iter().map(|&x| x as u8).collect::<Vec<_>>());
        assert_eq!(p.has_final, plain.has_final.iter().map(|&x| x as u8).collect::<Vec<_>>());
        assert_eq!(floats(&p.final_observations), plain.final_observations);
        // The info: its float64 columns packed in the stated order, the rest as is
        // (compared as bytes: unset values are NaN).
        let plain_info = info(&plain.info);
        let columns = [
            &plain_info.dig_time_s,
            &plain_info.dig_work,
            &plain_info.payload_weighed_kg,
            &plain_info.payload_true_kg,
            &plain_info.reward_time,
            &plain_info.reward_work,
            &plain_info.reward_payload,
            &plain_info.reward_failure,
            &plain_info.time_s,
            &plain_info.dig_work_true_j,
            &plain_info.wheel_slip_fraction,
        ];
        let want: Vec<u8> = columns.into_iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        assert_eq!(p.info_f64, want);
        let rest = |i: &pb::BatchInfo| pb::BatchInfo {
            phase: i.phase.clone(),
            failure: i.failure.clone(),
            baseline_action: i.baseline_action.clone(),
            episode: i.episode.clone(),
            ..Default::default()
        };
        assert_eq!(info(&packed.info).encode_to_vec(), rest(plain_info).encode_to_vec());
        if let Some(f) = &plain.final_info {
            assert_eq!(p.final_info_f64.len(), 8 * 11 * f.time_s.len());
        }
    }
    // A step of some envs moves only those, in the order asked.
    let before = step(&mut c, &a, vec![0.0; 3]).await.unwrap();
    let some = c.step(pb::StepRequest { handle: a.clone(), actions: vec![0.5, -0.5], env_ids: vec![2, 0], ..Default::default() }).await;
    let some = some.unwrap().into_inner();
    assert_eq!(some.env_ids, vec![2, 0]);
    let times = &info(&some.info).time_s;
    let before_t = &info(&before.info).time_s;
    assert!(times[0] > before_t[2] && times[1] > before_t[0], "{times:?} vs {before_t:?}");
    let all = step(&mut c, &a, vec![0.0; 3]).await.unwrap();
    let dt = info(&all.info).time_s[1] - before_t[1];
    assert!(dt > 0.0 && dt < 0.06, "env 1 was stepped with the others: {dt} s");
    assert!(srv.stop(Duration::from_secs(10)).await);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn misuse_of_send_and_recv_is_answered_in_band_and_the_stream_goes_on() {
    let mut srv = start(Limits::default()).await;
    let mut s = Session::open(&srv).await;
    let A::Create(made) = s.call(Q::Create(pb::CreateEnvsRequest { config: Some(st14(AutoresetMode::NextStep)), num_envs: 2 })).await
    else {
        panic!()
    };
    let h = made.handle;
    let invalid = tonic::Code::InvalidArgument as i32;
    let precondition = tonic::Code::FailedPrecondition as i32;
    // Nothing sent yet.
    let e = error(s.recv(&h, 1).await);
    assert!(e.code == precondition && e.message.contains("no envs sent"), "{e:?}");
    // Not reset: the send is accepted, its recv reports why it failed, the envs are free again.
    let A::Send(_) = s.send(&h, vec![0], vec![0.0]).await else { panic!() };
    let e = error(s.recv(&h, 0).await);
    assert!(e.code == precondition && e.message.contains("not been reset") && e.message.contains("envs [0]"), "{e:?}");
    let A::Reset(_) = s.call(Q::Reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), ..Default::default() })).await else { panic!() };
    for (ids, acts, code, needle) in
        [(vec![2], vec![0.0], invalid, "env_ids[0] = 2: allowed 0 to 1"), (vec![1, 1], vec![0.0, 0.0], invalid, "env_ids[1] = 1: repeats")]
    {
        let e = error(s.send(&h, ids, acts).await);
        assert!(e.code == code && e.message.contains(needle), "{e:?}");
    }
    let e = error(s.call(Q::Send(pb::SendRequest { handle: h.clone(), actions_packed: vec![1, 2, 3], ..Default::default() })).await);
    assert!(e.code == invalid && e.message.contains("actions_packed: 3 bytes"), "{e:?}");
    let A::Send(sent) = s.send(&h, vec![1], vec![0.2]).await else { panic!() };
    assert_eq!(sent.in_flight, 1);
    let e = error(s.send(&h, vec![1], vec![0.2]).await);
    assert!(e.code == precondition && e.message.contains("env 1 is sent and not yet received"), "{e:?}");
    let e = error(s.recv(&h, 2).await);
    assert!(e.code == invalid && e.message.contains("batch_size = 2: allowed 1 to 1"), "{e:?}");
    // A recv whose carried send is refused answers with the send's error and receives nothing.
    let bad = pb::SendRequest { handle: h.clone(), env_ids: vec![9], actions: vec![0.0], ..Default::default() };
    let e = error(s.call(Q::Recv(pb::RecvRequest { handle: h.clone(), batch_size: 1, packed: false, send: Some(bad) })).await);
    assert!(e.code == invalid && e.message.contains("env_ids[0] = 9: allowed 0 to 1"), "{e:?}");
    assert!(e.failed_send_env_ids.is_empty(), "a refused carried send was never in flight: {e:?}");
    for q in [
        Q::Step(pb::StepRequest { handle: h.clone(), actions: vec![0.0, 0.0], ..Default::default() }),
        Q::Reset(pb::ResetRequest { handle: h.clone(), ..Default::default() }),
    ] {
        let e = error(s.call(q).await);
        assert!(e.code == precondition && e.message.contains("1 envs sent and not yet received"), "{e:?}");
    }
    // Out-of-range actions fail at their recv, naming the env and the field.
    let A::Send(_) = s.send(&h, vec![0], vec![3.0]).await else { panic!() };
    let A::Recv(r) = s.recv(&h, 1).await else { panic!() };
    assert_eq!(r.env_ids, vec![1]);
    let e = error(s.recv(&h, 1).await);
    assert!(e.code == invalid && e.message.starts_with("actions[0] (env 0, bucket_valve) = 3"), "{e:?}");
    assert_eq!(e.failed_send_env_ids, vec![0], "a failed send names its envs, freed");
    // The stream still serves, and both envs step again.
    let A::Step(r) = s.call(Q::Step(pb::StepRequest { handle: h.clone(), actions: vec![0.1, 0.1], ..Default::default() })).await else {
        panic!()
    };
    assert_eq!(r.rewards.len(), 2);
    drop(s);
    assert!(srv.stop(Duration::from_secs(10)).await);
}
