//! A seeded, time-bounded fuzz of every RPC: random requests built from hostile
//! values (empty, huge, NaN, infinite, negative, long and non-ASCII strings, other
//! clients' and made-up handles), a third of them structurally mutated on the wire
//! (bytes flipped, cut, inserted, repeated). The server must not crash, must never
//! answer a well-formed request with INTERNAL or UNKNOWN, and must keep serving a
//! bystander throughout; afterwards it shuts down cleanly.

mod common;

use std::time::{Duration, Instant};

use common::{channel, client, create, raw_stream, raw_stream_at, raw_unary, reset, st14, start, step};
use loader_gym_server::Limits;
use loader_gym_server::pb::{self, AutoresetMode};
use prost::Message;
use tonic::Code;

/// Requests in all, unless the time bound comes first.
const REQUESTS: usize = 10_000;
/// The time bound.
const BUDGET: Duration = Duration::from_secs(60);

/// SplitMix64: small, seeded, enough for choosing.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }
    fn pick<T: Clone>(&mut self, xs: &[T]) -> T {
        xs[self.below(xs.len())].clone()
    }
    fn string(&mut self, valid: &[&str]) -> String {
        match self.below(8) {
            0 => String::new(),
            1 => "é✓\u{0}\u{202e}".repeat(1 + self.below(50)),
            2 => "x".repeat(self.pick(&[1, 64, 65, 1000, 20_000])),
            3 => format!("{:x}", self.next()),
            _ => self.pick(valid).to_string(),
        }
    }
    fn f64(&mut self, typical: f64) -> f64 {
        self.pick(&[
            0.0,
            -0.0,
            -1.0,
            1e-300,
            1e300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            typical,
            typical,
            typical * 0.5,
            typical * 2.0,
        ])
    }
    fn f32(&mut self) -> f32 {
        self.pick(&[0.0, -1.0, 1.0, 0.5, -0.5, 2.0, f32::NAN, f32::INFINITY, 1e30, f32::MIN_POSITIVE])
    }
    fn u32(&mut self, typical: u32) -> u32 {
        self.pick(&[0, 1, 2, typical, typical, 1025, 4097, u32::MAX])
    }
}

const MACHINES: &[&str] = &["st14", "r520s", "cat950"];
const PILES: &[&str] = &["", "drift165_granite", "queens_limestone", "sand"];
const POLICIES: &[&str] = &["case1", "case2", "case3", "bogus", ""];
const OBS: &[&str] = &["time", "boom_force", "payload_estimate", "nope"];

/// A valid config with `k` fields made hostile.
fn config(r: &mut Rng) -> pb::EnvConfig {
    let mut c = pb::EnvConfig {
        machine: r.pick(&["st14", "r520s"]).into(),
        task: r.pick(&["dig", "dig", "full", ""]).into(),
        autoreset_mode: r.pick(&[0, 1, 2]),
        clip_actions: r.chance(0.3),
        nominal: r.chance(0.2),
        observations: if r.chance(0.3) { vec!["time".into(), "boom_force".into()] } else { vec![] },
        ..Default::default()
    };
    let hostile = r.pick(&[0, 0, 1, 1, 2, 4]);
    for _ in 0..hostile {
        match r.below(19) {
            0 => c.machine = r.string(MACHINES),
            1 => c.pile = r.string(PILES),
            2 => c.task = r.string(&["dig", "full", "carry"]),
            3 => c.control_period_s = r.f64(0.05),
            4 => c.episode_time_limit_s = r.f64(20.0),
            5 => {
                c.reward = Some(pb::RewardWeights {
                    payload_weight: r.f64(1.0),
                    time_weight: r.f64(1.0),
                    work_weight: r.f64(1.0),
                    failure_penalty: r.f64(1.0),
                })
            }
            6 => c.autoreset_mode = r.pick(&[3, -1, i32::MAX]),
            7 => c.baseline_policy = r.string(POLICIES),
            8 => (c.lip_to_toe_min_m, c.lip_to_toe_max_m) = (r.f64(1.0), r.f64(2.0)),
            9 => c.observations = (0..r.pick(&[1, 3, 20, 5000])).map(|_| r.string(OBS)).collect(),
            10 => (c.pile_resistance_scale_min, c.pile_resistance_scale_max) = (r.f64(1.0), r.f64(1.0)),
            11 => (c.rock_density_scale_min, c.rock_density_scale_max) = (r.f64(1.0), r.f64(1.0)),
            12 => c.pile_model = r.string(&["reduced", "sand"]),
            13 => c.overrides.get_or_insert_default().alc_pose_timeout_s = Some(r.f64(30.0)),
            14 => c.overrides.get_or_insert_default().free_air_steps = Some(r.pick(&[0, 1, 4, 5, 17, u32::MAX])),
            15 => c.overrides.get_or_insert_default().pressure_solve = Some(r.string(&["bracketed", "newton", "secant"])),
            16 => c.overrides.get_or_insert_default().physics_step_s = Some(r.f64(0.01)),
            17 => c.revision = r.pick(&[0, 1, 6, 7, u32::MAX]),
            _ => {
                let range = Some(pb::Range { min: r.f64(0.5), max: r.f64(1.0) });
                match r.below(6) {
                    0 => c.entry_variability = range,
                    1 => c.floor_variability = range,
                    2 => c.face_variability = range,
                    3 => c.spillage_variability = range,
                    4 => c.heterogeneity_variability = range,
                    _ => c.sensor_variability = range,
                }
            }
        }
    }
    // The rock pile on the ST14 only: an R520S rock pile's first pour of a family is
    // 25-30 s of honest work on these machines (#50), which the hang bound would read
    // as a hang; the fuzz is after hostile values, not slow piles.
    if r.chance(0.02) && c.machine == "st14" {
        c.pile_model = "rocks".into();
    }
    c
}

/// A live handle and the floats its Step takes.
#[derive(Clone)]
struct Live {
    handle: String,
    actions: usize,
}

/// A request for `method`, encoded: mostly valid, with hostile values mixed in.
fn request(r: &mut Rng, method: &str, live: &[Live]) -> Vec<u8> {
    let target = |r: &mut Rng| {
        if !live.is_empty() && r.chance(0.8) { Some(r.pick(live)) } else { None }
    };
    let handle_of = |r: &mut Rng, t: &Option<Live>| {
        t.as_ref().map_or_else(|| r.string(&["1", "00000000000000000000000000000000"]), |l| l.handle.clone())
    };
    match method {
        "GetServerInfo" => pb::GetServerInfoRequest {}.encode_to_vec(),
        "GetSpec" => config(r).encode_to_vec(),
        "CreateEnvs" => pb::CreateEnvsRequest {
            config: r.chance(0.97).then(|| config(r)),
            num_envs: if r.chance(0.7) { 1 + r.below(4) as u32 } else { r.u32(2) },
        }
        .encode_to_vec(),
        "Reset" => {
            let t = target(r);
            pb::ResetRequest {
                handle: handle_of(r, &t),
                seed: r.chance(0.7).then(|| r.next()),
                mask: (0..r.pick(&[0, 0, 0, 1, 2, 5])).map(|_| r.chance(0.5)).collect(),
                packed: r.chance(0.3),
            }
            .encode_to_vec()
        }
        "Step" => {
            let t = target(r);
            let n = match &t {
                Some(l) if r.chance(0.8) => l.actions,
                _ => r.pick(&[0, 1, 2, 5, 3000]),
            };
            let actions: Vec<f32> =
                (0..n).map(|_| if r.chance(0.95) { (r.next() % 2001) as f32 / 1000.0 - 1.0 } else { r.f32() }).collect();
            // Some envs only, packed answers, packed (or broken packed) actions.
            let env_ids = if r.chance(0.2) { r.pick(&[vec![0], vec![0, 0], vec![1, 0], vec![7], vec![u32::MAX]]) } else { vec![] };
            let (actions, actions_packed) = match r.below(8) {
                0 => (vec![], actions.iter().flat_map(|a| a.to_le_bytes()).collect()),
                1 => (actions, (0..r.below(9)).map(|_| r.next() as u8).collect()),
                _ => (actions, vec![]),
            };
            pb::StepRequest { handle: handle_of(r, &t), actions, actions_packed, env_ids, packed: r.chance(0.3) }.encode_to_vec()
        }
        "Close" => {
            let t = target(r);
            pb::CloseRequest { handle: handle_of(r, &t) }.encode_to_vec()
        }
        "Render" => {
            let t = target(r);
            let side = |r: &mut Rng| r.pick(&[0, 0, 32, 64, 120, 31, 2049, u32::MAX]);
            let (width, height) = if r.chance(0.5) { (0, 0) } else { (side(r), side(r)) };
            pb::RenderRequest { handle: handle_of(r, &t), env_index: r.pick(&[0, 0, 0, 1, 7, u32::MAX]), width, height }.encode_to_vec()
        }
        "Evaluate" => {
            let mut e = pb::EvaluateRequest {
                machine: r.pick(&["st14", "r520s"]).into(),
                policy: r.pick(&["case1", "case2", "case3"]).into(),
                seed: r.next(),
                episodes: 1 + r.below(3) as u32,
                ..Default::default()
            };
            for _ in 0..r.pick(&[0, 1, 1, 2]) {
                match r.below(6) {
                    0 => e.machine = r.string(MACHINES),
                    1 => e.pile = r.string(PILES),
                    2 => e.policy = r.string(POLICIES),
                    3 => {
                        e.params = (0..1 + r.below(3))
                            .map(|_| (r.string(&["kp", "target", "integral_max", "law.law.ki", "stuck.max_loops"]), r.f64(1.0)))
                            .collect()
                    }
                    4 => e.episodes = r.pick(&[0, 100_001, u32::MAX]),
                    _ => e.include_traces = true,
                }
            }
            e.encode_to_vec()
        }
        _ => unreachable!(),
    }
}

fn session_request(r: &mut Rng, handles: &[Live]) -> Vec<u8> {
    use pb::session_request::Request as Q;
    let inner = match r.below(7) {
        0 => Some(Q::Create(pb::CreateEnvsRequest::decode(&request(r, "CreateEnvs", handles)[..]).unwrap())),
        1 => Some(Q::Reset(pb::ResetRequest::decode(&request(r, "Reset", handles)[..]).unwrap())),
        2 => Some(Q::Step(pb::StepRequest::decode(&request(r, "Step", handles)[..]).unwrap())),
        3 => Some(Q::Close(pb::CloseRequest::decode(&request(r, "Close", handles)[..]).unwrap())),
        // Asynchronous steps: a send of what a step would carry, a recv of any size.
        4 => {
            let s = pb::StepRequest::decode(&request(r, "Step", handles)[..]).unwrap();
            Some(Q::Send(pb::SendRequest { handle: s.handle, env_ids: s.env_ids, actions: s.actions, actions_packed: s.actions_packed }))
        }
        5 => {
            let handle = pb::CloseRequest::decode(&request(r, "Close", handles)[..]).unwrap().handle;
            // Sometimes with a send to start first.
            let send = r.chance(0.3).then(|| {
                let s = pb::StepRequest::decode(&request(r, "Step", handles)[..]).unwrap();
                pb::SendRequest { handle: s.handle, env_ids: s.env_ids, actions: s.actions, actions_packed: s.actions_packed }
            });
            Some(Q::Recv(pb::RecvRequest { handle, batch_size: r.pick(&[0, 0, 1, 2, 9, u32::MAX]), packed: r.chance(0.5), send }))
        }
        _ => None,
    };
    pb::SessionRequest { request: inner }.encode_to_vec()
}

/// A dm_env_rpc request for a stream that has created `worlds` and maybe joined one.
fn process_request(r: &mut Rng, worlds: &[String]) -> Vec<u8> {
    use loader_gym_server::dm::pb::tensor::{FloatArray, Payload, StringArray};
    use loader_gym_server::dm::pb::{self as dm, environment_request::Payload as Q};
    let world = |r: &mut Rng| if !worlds.is_empty() && r.chance(0.85) { r.pick(worlds) } else { r.string(&["nope", ""]) };
    let tensor = |r: &mut Rng| match r.below(4) {
        0 => dm::Tensor {
            payload: Some(Payload::Floats(FloatArray { array: (0..r.pick(&[1, 1, 1, 0, 3])).map(|_| r.f32()).collect() })),
            shape: vec![],
        },
        1 => dm::Tensor {
            payload: Some(Payload::Strings(StringArray { array: vec![r.string(&["st14", "r520s", "full", "rocks", "scaled"])] })),
            shape: vec![],
        },
        2 => dm::Tensor { payload: None, shape: vec![r.pick(&[-1, 0, 1, 5])] },
        _ => dm::Tensor { payload: Some(Payload::Int64s(dm::tensor::Int64Array { array: vec![r.next() as i64] })), shape: vec![] },
    };
    let settings = |r: &mut Rng, keys: &[&str]| (0..r.below(3)).map(|_| (r.string(keys), tensor(r))).collect();
    let payload = match r.below(8) {
        0 => Q::CreateWorld(dm::CreateWorldRequest {
            settings: settings(r, &["machine", "task", "pile", "nominal", "control_period_s", "observation_scaling", "revision", "x"]),
        }),
        1 => Q::JoinWorld(dm::JoinWorldRequest { world_name: world(r), settings: settings(r, &["seed", "x"]) }),
        2 | 3 => Q::Step(dm::StepRequest {
            actions: (0..r.below(3)).map(|_| (r.pick(&[1, 1, 2, 5, 0, u64::MAX]), tensor(r))).collect(),
            requested_observations: (0..r.below(4)).map(|_| r.pick(&[1, 3, 15, 16, 17, 0, 99])).collect(),
        }),
        4 => Q::Reset(dm::ResetRequest { settings: settings(r, &["seed", "x"]) }),
        5 => Q::ResetWorld(dm::ResetWorldRequest { world_name: world(r), settings: settings(r, &["seed"]) }),
        6 => Q::LeaveWorld(dm::LeaveWorldRequest {}),
        _ => Q::DestroyWorld(dm::DestroyWorldRequest { world_name: world(r) }),
    };
    dm::EnvironmentRequest { payload: Some(payload) }.encode_to_vec()
}

/// Structural damage to an encoded message.
fn mutate(r: &mut Rng, mut b: Vec<u8>) -> Vec<u8> {
    for _ in 0..1 + r.below(3) {
        match r.below(5) {
            0 if !b.is_empty() => {
                let i = r.below(b.len());
                b[i] ^= 1 << r.below(8);
            }
            1 if !b.is_empty() => b.truncate(r.below(b.len())),
            2 => {
                let i = r.below(b.len() + 1);
                let junk: Vec<u8> = (0..1 + r.below(8)).map(|_| r.next() as u8).collect();
                b.splice(i..i, junk);
            }
            3 if !b.is_empty() => {
                let i = r.below(b.len());
                let piece = b[i..].to_vec();
                b.extend(piece);
            }
            _ => b.push(0xff),
        }
    }
    b
}

/// Whether `b` decodes as the request type of `method`.
fn well_formed(method: &str, b: &[u8]) -> bool {
    match method {
        "GetServerInfo" => pb::GetServerInfoRequest::decode(b).is_ok(),
        "GetSpec" => pb::EnvConfig::decode(b).is_ok(),
        "CreateEnvs" => pb::CreateEnvsRequest::decode(b).is_ok(),
        "Reset" => pb::ResetRequest::decode(b).is_ok(),
        "Step" => pb::StepRequest::decode(b).is_ok(),
        "Close" => pb::CloseRequest::decode(b).is_ok(),
        "Render" => pb::RenderRequest::decode(b).is_ok(),
        "Evaluate" => pb::EvaluateRequest::decode(b).is_ok(),
        "Session" => pb::SessionRequest::decode(b).is_ok(),
        "Process" => loader_gym_server::dm::pb::EnvironmentRequest::decode(b).is_ok(),
        _ => false,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn thousands_of_hostile_requests_crash_nothing_and_a_bystander_is_served() {
    let limits = Limits {
        max_envs: 256,
        max_batch: 64,
        max_message_bytes: 1 << 20,
        memory_budget_bytes: 30 << 20,
        max_evaluates: 2,
        ..Limits::default()
    };
    let mut s = start(limits).await;
    let ch = channel(&s.addr).await;
    let mut bystander = client(&s).await;
    let mine = create(&mut bystander, st14(AutoresetMode::NextStep), 1).await;
    reset(&mut bystander, &mine, Some(1)).await;

    // Another seed explores further: LOADER_GYM_FUZZ_SEED=7 cargo test --release --test fuzz.
    let seed = std::env::var("LOADER_GYM_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0x0010_ade9_u64);
    let mut r = Rng(seed);
    let methods = ["GetServerInfo", "GetSpec", "CreateEnvs", "Reset", "Step", "Close", "Render", "Evaluate", "Session", "Process"];
    let mut handles: Vec<Live> = Vec::new();
    let mut codes = std::collections::BTreeMap::<String, usize>::new();
    let mut bad = Vec::new();
    let started = Instant::now();
    let mut sent = 0;
    while sent < REQUESTS && started.elapsed() < BUDGET {
        let method = r.pick(&methods);
        let mutated = r.chance(0.33);
        let outcome: Vec<(bool, Result<(), tonic::Status>)> = match method {
            "Process" => {
                // One dm_env_rpc stream, each request sent after the last reply, so later
                // requests can name the worlds the stream created.
                use loader_gym_server::dm::pb::{EnvironmentResponse, environment_response::Payload as A};
                let (tx, rx) = tokio::sync::mpsc::channel::<Vec<u8>>(1);
                let mut res = Ok(());
                let mut all_ok = true;
                match raw_stream_at(&ch, "/dm_env_rpc.v1.Environment/Process", tokio_stream::wrappers::ReceiverStream::new(rx)).await {
                    Err(e) => res = Err(e),
                    Ok(mut replies) => {
                        let mut worlds: Vec<String> = Vec::new();
                        for _ in 0..1 + r.below(8) {
                            let m = process_request(&mut r, &worlds);
                            let m = if mutated && r.chance(0.3) { mutate(&mut r, m) } else { m };
                            let ok = well_formed("Process", &m);
                            all_ok &= ok;
                            sent += 1;
                            if tx.send(m).await.is_err() {
                                break;
                            }
                            match tokio::time::timeout(Duration::from_secs(60), replies.message()).await {
                                Err(_) => panic!("a Process reply hung"),
                                Ok(Ok(Some(b))) => match EnvironmentResponse::decode(&b[..]).ok().and_then(|x| x.payload) {
                                    Some(A::CreateWorld(w)) => worlds.push(w.world_name),
                                    Some(A::Error(e)) => {
                                        *codes.entry(format!("Process/in-band {:?}", Code::from(e.code))).or_default() += 1;
                                        if ok && matches!(Code::from(e.code), Code::Internal | Code::Unknown) {
                                            bad.push(format!("Process in-band {:?}: {}", Code::from(e.code), e.message));
                                        }
                                        assert!(e.message.len() < 2000, "Process: a {} character message", e.message.len());
                                    }
                                    _ => {}
                                },
                                Ok(Ok(None)) => break,
                                Ok(Err(e)) => {
                                    res = Err(e);
                                    break;
                                }
                            }
                        }
                    }
                }
                vec![(all_ok, res)]
            }
            "Session" => {
                let msgs: Vec<Vec<u8>> = (0..1 + r.below(4))
                    .map(|_| {
                        let m = session_request(&mut r, &handles);
                        if mutated { mutate(&mut r, m) } else { m }
                    })
                    .collect();
                let forms: Vec<bool> = msgs.iter().map(|m| well_formed("Session", m)).collect();
                let n = msgs.len();
                sent += n;
                let all_ok = forms.iter().all(|&f| f);
                let result = match raw_stream(&ch, "Session", tokio_stream::iter(msgs)).await {
                    Err(e) => Err(e),
                    Ok(mut replies) => {
                        let mut res = Ok(());
                        for _ in 0..n {
                            match tokio::time::timeout(Duration::from_secs(30), replies.message()).await {
                                Err(_) => panic!("a Session reply hung"),
                                Ok(Ok(Some(b))) => {
                                    if let Ok(pb::SessionResponse { response: Some(pb::session_response::Response::Error(e)) }) =
                                        pb::SessionResponse::decode(&b[..])
                                    {
                                        *codes.entry(format!("Session/in-band {:?}", Code::from(e.code))).or_default() += 1;
                                        if all_ok && matches!(Code::from(e.code), Code::Internal | Code::Unknown) {
                                            bad.push(format!("Session in-band {:?}: {}", Code::from(e.code), e.message));
                                        }
                                    }
                                }
                                Ok(Ok(None)) => break,
                                Ok(Err(e)) => {
                                    res = Err(e);
                                    break;
                                }
                            }
                        }
                        res
                    }
                };
                vec![(all_ok, result)]
            }
            _ => {
                let body = request(&mut r, method, &handles);
                let body = if mutated { mutate(&mut r, body) } else { body };
                let ok = well_formed(method, &body);
                let sent_body = body.clone();
                sent += 1;
                let result = if method == "Evaluate" {
                    match raw_stream(&ch, "Evaluate", tokio_stream::iter(vec![body])).await {
                        Err(e) => Err(e),
                        // Read one episode, then walk away (the server stops the work).
                        Ok(mut stream) => {
                            match tokio::time::timeout(Duration::from_secs(60), stream.message()).await.expect("an Evaluate hung") {
                                Err(e) => Err(e),
                                Ok(_) => Ok(()),
                            }
                        }
                    }
                } else {
                    match tokio::time::timeout(Duration::from_secs(60), raw_unary(&ch, method, body)).await.expect("a call hung") {
                        Ok(reply) => {
                            if method == "CreateEnvs" {
                                let made = pb::CreateEnvsResponse::decode(&reply[..]).unwrap();
                                let envs = pb::CreateEnvsRequest::decode(&sent_body[..]).map_or(1, |q| q.num_envs as usize);
                                handles.push(Live { handle: made.handle, actions: envs * made.spec.map_or(1, |s| s.actions.len()) });
                            }
                            Ok(())
                        }
                        Err(e) => Err(e),
                    }
                };
                vec![(ok, result)]
            }
        };
        for (ok, result) in outcome {
            let code = result.as_ref().err().map_or(Code::Ok, |e| e.code());
            *codes.entry(format!("{method} {code:?}")).or_default() += 1;
            if let Err(e) = &result {
                if ok && matches!(code, Code::Internal | Code::Unknown) {
                    bad.push(format!("{method} {code:?}: {}", e.message()));
                }
                assert!(e.message().len() < 2000, "{method}: a {} character message", e.message().len());
            }
        }
        // Keep the handle pool small and free envs now and then.
        if handles.len() > 12 {
            let h = handles.remove(0);
            let _ = raw_unary(&ch, "Close", pb::CloseRequest { handle: h.handle }.encode_to_vec()).await;
        }
        if sent % 100 < 2 {
            bystander.get_server_info(pb::GetServerInfoRequest {}).await.expect("the bystander's GetServerInfo");
            step(&mut bystander, &mine, vec![0.25]).await.expect("the bystander's Step");
        }
    }
    eprintln!("seed {seed}: {sent} requests in {:.1} s; replies: {codes:#?}", started.elapsed().as_secs_f64());
    assert!(bad.is_empty(), "well-formed requests answered INTERNAL or UNKNOWN: {bad:#?}");
    assert!(sent >= 1000, "only {sent} requests within the time bound");
    step(&mut bystander, &mine, vec![0.25]).await.expect("the bystander is served after the fuzz");
    assert!(s.stop(Duration::from_secs(20)).await, "the server did not shut down after the fuzz");
}
