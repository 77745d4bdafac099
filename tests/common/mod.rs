//! What the end-to-end tests share: a real server on 127.0.0.1:0 in this process,
//! tonic clients (plain, with a bearer token, or over TLS), and the few calls every
//! test makes.

#![allow(dead_code)]

use std::time::Duration;

use loader_gym_server::pb::loader_gym_client::LoaderGymClient;
use loader_gym_server::pb::{self, AutoresetMode, EnvConfig};
use loader_gym_server::{ServeConfig, ServeError};
use tokio::net::TcpListener;
use tonic::service::interceptor::InterceptedService;
use tonic::transport::{Channel, Endpoint};

/// A running server; dropping it starts its shutdown.
pub struct Server {
    pub addr: String,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    done: Option<tokio::task::JoinHandle<Result<(), ServeError>>>,
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
    }
}

impl Server {
    /// Asks the server to shut down and waits until `run` returns (at most `limit`);
    /// whether it returned in time.
    pub async fn stop(&mut self, limit: Duration) -> bool {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        match self.done.take() {
            Some(d) => matches!(tokio::time::timeout(limit, d).await, Ok(Ok(Ok(())))),
            None => true,
        }
    }

    /// Starts shutting down without waiting.
    pub fn signal(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
    }

    /// Whether `run` has returned.
    pub fn finished(&self) -> bool {
        self.done.as_ref().is_none_or(|d| d.is_finished())
    }
}

/// Starts a server with these limits or this config.
pub async fn start(config: impl Into<ServeConfig>) -> Server {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = format!("http://{}", listener.local_addr().unwrap());
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let done = tokio::spawn(loader_gym_server::run(
        listener,
        async move {
            let _ = rx.await;
        },
        config.into(),
    ));
    Server { addr, stop: Some(tx), done: Some(done) }
}

/// A client of `s`, once it answers.
pub async fn client(s: &Server) -> LoaderGymClient<Channel> {
    LoaderGymClient::new(channel(&s.addr).await)
}

/// A channel to `addr`, once it connects.
pub async fn channel(addr: &str) -> Channel {
    for _ in 0..100 {
        if let Ok(c) = Endpoint::from_shared(addr.to_string()).unwrap().connect().await {
            return c;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    panic!("server at {addr} did not come up");
}

/// Adds `authorization: Bearer <token>` to every call.
#[derive(Clone)]
pub struct Bearer(pub String);

impl tonic::service::Interceptor for Bearer {
    fn call(&mut self, mut r: tonic::Request<()>) -> Result<tonic::Request<()>, tonic::Status> {
        r.metadata_mut().insert("authorization", format!("Bearer {}", self.0).parse().unwrap());
        Ok(r)
    }
}

/// A client that sends a bearer token.
pub type TokenClient = LoaderGymClient<InterceptedService<Channel, Bearer>>;

/// A client of `s` with `token`.
pub async fn token_client(s: &Server, token: &str) -> TokenClient {
    LoaderGymClient::with_interceptor(channel(&s.addr).await, Bearer(token.into()))
}

/// The ST14 dig task.
pub fn st14(autoreset: AutoresetMode) -> EnvConfig {
    EnvConfig { machine: "st14".into(), autoreset_mode: autoreset as i32, ..Default::default() }
}

/// `c` with raw SI observations and the payload reward paid at the end only (the
/// latest revision's plant otherwise), for tests that read physical values.
pub fn raw(c: EnvConfig) -> EnvConfig {
    let overrides =
        pb::RevisionOverrides { observation_scaling: Some("raw".into()), payload_reward_as_captured: Some(false), ..Default::default() };
    EnvConfig { overrides: Some(overrides), ..c }
}

/// The batch info of a response.
pub fn info(i: &Option<pb::BatchInfo>) -> &pb::BatchInfo {
    i.as_ref().expect("a batch info")
}

pub async fn create(c: &mut LoaderGymClient<Channel>, config: EnvConfig, n: u32) -> String {
    c.create_envs(pb::CreateEnvsRequest { config: Some(config), num_envs: n }).await.unwrap().into_inner().handle
}

pub async fn reset(c: &mut LoaderGymClient<Channel>, handle: &str, seed: Option<u64>) -> pb::ResetResponse {
    c.reset(pb::ResetRequest { handle: handle.into(), seed, mask: vec![], ..Default::default() }).await.unwrap().into_inner()
}

pub async fn step(c: &mut LoaderGymClient<Channel>, handle: &str, actions: Vec<f32>) -> Result<pb::StepResponse, tonic::Status> {
    c.step(pb::StepRequest { handle: handle.into(), actions, ..Default::default() }).await.map(|r| r.into_inner())
}

/// The ALC's own dig from `seed` (the env's baseline action every step): the
/// observations and rewards of every step as bits, the failure, and the weighed
/// payload at the end.
pub async fn baseline_dig(c: &mut LoaderGymClient<Channel>, config: EnvConfig, seed: u64) -> (Vec<u32>, String, f64) {
    let h = create(c, config, 1).await;
    let r = reset(c, &h, Some(seed)).await;
    let mut action = info(&r.info).baseline_action.clone();
    let mut bits = Vec::new();
    loop {
        let r = step(c, &h, action).await.unwrap();
        bits.extend(r.observations.iter().chain(&r.rewards).map(|v| v.to_bits()));
        let i = info(&r.info);
        if r.terminated[0] || r.truncated[0] {
            return (bits, i.failure[0].clone(), i.payload_weighed_kg[0]);
        }
        action = i.baseline_action.clone();
    }
}

/// Evaluate's R520S Case 2 digs on the Queens limestone pile from seed 3, four of
/// them: the request the plant-setting tests vary one field of.
pub fn r520s_case2_evaluation() -> pb::EvaluateRequest {
    pb::EvaluateRequest {
        machine: "r520s".into(),
        pile: "queens_limestone".into(),
        policy: "case2".into(),
        seed: 3,
        episodes: 4,
        ..Default::default()
    }
}

/// The digs `r520s_case2_evaluation` asks for, run by the harness in this process as
/// Evaluate runs them (the study's 1.5 m start, 120 s), on the plant `plant` makes.
pub fn r520s_case2_harness(plant: impl FnOnce(&mut loader_gym_plant::PlantParams)) -> Vec<loader_gym_episode::Episode> {
    use loader_gym_controllers::{Alc, alc_preset};
    use loader_gym_episode::{EpisodeOptions, run_batch};
    let m = loader_gym_plant::r520s();
    let p = alc_preset(&m, "case2").unwrap();
    let mut params = loader_gym_plant::PlantParams::new(m, loader_gym_plant::pile_preset("queens_limestone").unwrap());
    params.initial.lip_to_toe_m = 1.5;
    plant(&mut params);
    let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 120.0, record_trace: false, randomisation: None };
    run_batch(&std::sync::Arc::new(params), &Alc::new(p), &[3, 4, 5, 6], 1, &opts)
}

/// Every dig an Evaluate call streams, or its status.
pub async fn evaluate_all(c: &mut LoaderGymClient<Channel>, r: pb::EvaluateRequest) -> Result<Vec<pb::EvaluateEpisode>, tonic::Status> {
    let mut stream = c.evaluate(r).await?.into_inner();
    let mut out = Vec::new();
    while let Some(e) = stream.message().await? {
        out.push(e);
    }
    Ok(out)
}

/// The server's info now.
pub async fn server_info(c: &mut LoaderGymClient<Channel>) -> pb::ServerInfo {
    c.get_server_info(pb::GetServerInfoRequest {}).await.unwrap().into_inner()
}

/// Polls `f` every 20 ms until it holds, at most `limit`; whether it did.
pub async fn eventually<F: std::future::Future<Output = bool>>(limit: Duration, mut f: impl FnMut() -> F) -> bool {
    let end = tokio::time::Instant::now() + limit;
    while tokio::time::Instant::now() < end {
        if f().await {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    false
}

/// A codec that sends and receives raw message bytes, for requests no generated
/// client would send.
#[derive(Clone, Copy, Default)]
pub struct Raw;

impl tonic::codec::Codec for Raw {
    type Encode = Vec<u8>;
    type Decode = Vec<u8>;
    type Encoder = Raw;
    type Decoder = Raw;
    fn encoder(&mut self) -> Raw {
        Raw
    }
    fn decoder(&mut self) -> Raw {
        Raw
    }
}

impl tonic::codec::Encoder for Raw {
    type Item = Vec<u8>;
    type Error = tonic::Status;
    fn encode(&mut self, item: Vec<u8>, dst: &mut tonic::codec::EncodeBuf<'_>) -> Result<(), tonic::Status> {
        bytes::BufMut::put_slice(dst, &item);
        Ok(())
    }
}

impl tonic::codec::Decoder for Raw {
    type Item = Vec<u8>;
    type Error = tonic::Status;
    fn decode(&mut self, src: &mut tonic::codec::DecodeBuf<'_>) -> Result<Option<Vec<u8>>, tonic::Status> {
        let n = bytes::Buf::remaining(src);
        Ok(Some(bytes::Buf::copy_to_bytes(src, n).to_vec()))
    }
}

/// Calls `method` of the LoaderGym service with raw bytes; the raw reply.
pub async fn raw_unary(ch: &Channel, method: &str, body: Vec<u8>) -> Result<Vec<u8>, tonic::Status> {
    let mut g = tonic::client::Grpc::new(ch.clone());
    g.ready().await.map_err(|e| tonic::Status::unavailable(e.to_string()))?;
    let path = http::uri::PathAndQuery::try_from(format!("/loadergym.v3.LoaderGym/{method}")).unwrap();
    g.unary(tonic::Request::new(body), path, Raw).await.map(|r| r.into_inner())
}

/// Opens a raw stream to `method` (Session or Evaluate) with these messages.
pub async fn raw_stream(
    ch: &Channel,
    method: &str,
    messages: impl tokio_stream::Stream<Item = Vec<u8>> + Send + 'static,
) -> Result<tonic::Streaming<Vec<u8>>, tonic::Status> {
    raw_stream_at(ch, &format!("/loadergym.v3.LoaderGym/{method}"), messages).await
}

/// A bidirectional stream of raw bytes to any method path ("/package.Service/Method").
pub async fn raw_stream_at(
    ch: &Channel,
    path: &str,
    messages: impl tokio_stream::Stream<Item = Vec<u8>> + Send + 'static,
) -> Result<tonic::Streaming<Vec<u8>>, tonic::Status> {
    let mut g = tonic::client::Grpc::new(ch.clone());
    g.ready().await.map_err(|e| tonic::Status::unavailable(e.to_string()))?;
    let path = http::uri::PathAndQuery::try_from(path.to_string()).unwrap();
    g.streaming(tonic::Request::new(messages), path, Raw).await.map(|r| r.into_inner())
}

/// Asserts `e` is INVALID_ARGUMENT with exactly the message `want`.
pub fn assert_invalid(e: &tonic::Status, want: &str) {
    assert!(e.code() == tonic::Code::InvalidArgument && e.message() == want, "{:?}: {} (wanted {want})", e.code(), e.message());
}
