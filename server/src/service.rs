//! The gRPC service: thin handlers that convert, call the domain, and convert back.
//!
//! Env work runs off the async workers: anything heavier than a small reduced-pile
//! batch (a rock pile, a reset that runs the ALC to entry, a large batch) goes to the
//! compute pool (`state::compute`), so a long call on one handle holds up no other
//! handle beyond the CPU it shares; a small step stays inline, where it takes a few
//! microseconds. A panic in env work becomes INTERNAL (and frees the handle it
//! happened on), never a lost reply. Evaluate is `evaluate`.

use std::pin::Pin;
use std::sync::Arc;

use loader_gym_controllers::POLICY_PRESETS;
use loader_gym_plant::{MACHINE_PRESETS, PILE_PRESETS};
use tokio_stream::Stream;
use tonic::{Request, Response, Status, Streaming};

use crate::async_steps::{AsyncSteps, Stepper};
use crate::convert::spec;
use crate::gym::{BatchStep, EnvBatch, GymConfig, GymError, echo};
use crate::packed;
use crate::pb;
use crate::pb::loader_gym_server::LoaderGym;
use crate::principal::{Caller, ConnId, Principal};
use crate::registry::Registry;
pub use crate::state::ServerState;
use crate::state::compute;

/// Protocol version of `proto/loadergym/v3`.
pub const PROTOCOL_VERSION: u32 = 3;

/// The service as the asynchronous steps see it.
impl Stepper for Service {
    fn admit(&self) -> Result<(), GymError> {
        Service::admit(self)
    }

    async fn envs(&self, handle: &str, caller: &Caller) -> Result<usize, GymError> {
        self.with_batch(handle, caller, |_| false, |b| Ok(b.len())).await
    }

    async fn step(&self, handle: &str, caller: &Caller, ids: Vec<u32>, actions: Vec<f32>) -> Result<BatchStep, GymError> {
        self.step_envs(handle, caller, ids, actions, Ok).await
    }
}

/// The optional protocol features this server has (`ServerInfo.features`).
pub const FEATURES: [&str; 3] = ["packed_arrays", "env_ids", "async_steps"];

/// Creating at least this many reduced-pile envs is heavy (a rock pile's always is).
/// A step or reset is heavy when it runs on the env step pool
/// (`EnvBatch::steps_on_pool`, `resets_on_pool`), whose workers then run at the
/// compute threads' niceness, so the work of a light call on an async worker never
/// waits behind them.
const HEAVY_CREATE_ENVS: usize = 64;

/// The service: the registry of env batches and the shared state.
#[derive(Clone)]
pub struct Service {
    registry: Arc<Registry>,
    state: Arc<ServerState>,
}

/// Pixels a frame may have to be drawn on an answering thread: the default 480 x
/// 240, about 0.3 ms (`render/benches/frame.rs`: 0.30 ms at 480 x 240, 1.1 ms at
/// 960 x 480, so about 10 ms at 2048 x 2048).
const INLINE_RENDER_PIXELS: usize = 480 * 240;

/// Whether a frame of `pixels` goes to the compute pool: beyond the inline size, or
/// of a rock pile (its thousand fragments take a millisecond or two).
fn render_is_heavy(pixels: usize, rocks: bool) -> bool {
    rocks || pixels > INLINE_RENDER_PIXELS
}

/// The caller of a request: its principal (set by authentication) and connection.
pub fn caller_of<T>(r: &Request<T>) -> Caller {
    let principal = r.extensions().get::<Principal>().cloned().unwrap_or_else(Principal::anonymous);
    Caller { principal, conn: r.remote_addr().map(|a| ConnId(a.to_string())) }
}

impl Service {
    /// A service over a registry and a state.
    pub fn new(registry: Arc<Registry>, state: Arc<ServerState>) -> Self {
        Service { registry, state }
    }

    /// The server state and the shutdown grace, for streams served elsewhere.
    pub(crate) fn stream_context(&self) -> (Arc<ServerState>, std::time::Duration) {
        (self.state.clone(), self.registry.limits().shutdown_grace)
    }

    /// Frees a handle (a stream's own, at its end).
    pub(crate) fn discard(&self, handle: &str) {
        self.registry.discard(handle);
    }

    pub(crate) fn admit(&self) -> Result<(), GymError> {
        if self.state.draining() { Err(GymError::Unavailable("the server is shutting down: no new work".into())) } else { Ok(()) }
    }

    pub(crate) async fn create(&self, r: pb::CreateEnvsRequest, caller: &Caller) -> Result<pb::CreateEnvsResponse, GymError> {
        self.admit()?;
        let cfg = Arc::new(GymConfig::try_from(r.config.ok_or_else(|| GymError::invalid("config", "config: required"))?)?);
        let n = r.num_envs as usize;
        let limit = self.registry.limits().max_message_bytes;
        if n > 0 && cfg.response_bytes(n) > limit {
            return Err(GymError::ResourceExhausted(format!(
                "num_envs = {n}: its Step responses would take about {} bytes with this config, over the server's message limit of {limit} bytes",
                cfg.response_bytes(n)
            )));
        }
        let reservation = self.registry.reserve(&caller.principal, n, cfg.env_bytes())?;
        let heavy = cfg.rocks() || n >= HEAVY_CREATE_ENVS;
        let c = cfg.clone();
        let batch = compute(&self.state, heavy, move || Ok(EnvBatch::new(c, n))).await?;
        let handle = self.registry.insert(reservation, batch, caller);
        tracing::info!(num_envs = n, machine = %cfg.plant.machine.name, principal = %caller.principal.0, "created env batch");
        Ok(pb::CreateEnvsResponse { handle, spec: Some(spec(&cfg)) })
    }

    /// Runs `f` on a handle's batch; a panic inside frees the handle and reports INTERNAL.
    pub(crate) async fn with_batch<T: Send + 'static>(
        &self,
        handle: &str,
        caller: &Caller,
        heavy: impl FnOnce(&EnvBatch) -> bool,
        f: impl FnOnce(&mut EnvBatch) -> Result<T, GymError> + Send + 'static,
    ) -> Result<T, GymError> {
        let batch = self.registry.get(handle, caller)?;
        // Calls on one handle queue here, without holding a worker thread.
        let mut guard = batch.lock_owned().await;
        let is_heavy = heavy(&guard);
        let result = compute(&self.state, is_heavy, move || f(&mut guard)).await;
        if let Err(GymError::Internal(_)) = &result {
            self.registry.discard(handle);
            tracing::error!(handle, "env batch failed internally; handle closed");
            return Err(GymError::Internal(format!(
                "handle = {}: an env failed internally and the handle was closed; create a new one",
                echo(handle)
            )));
        }
        result
    }

    pub(crate) async fn reset(&self, r: pb::ResetRequest, caller: &Caller) -> Result<pb::ResetResponse, GymError> {
        self.admit()?;
        let heavy = |b: &EnvBatch| b.reset_is_heavy();
        self.with_batch(&r.handle, caller, heavy, move |b| {
            let (observations, infos) = b.reset(r.seed, &r.mask)?;
            let resp = pb::ResetResponse { observations, info: Some(crate::convert::batch_info(&infos)), packed: None };
            Ok(if r.packed { packed::pack_reset(resp) } else { resp })
        })
        .await
    }

    pub(crate) async fn step(&self, r: pb::StepRequest, caller: &Caller) -> Result<pb::StepResponse, GymError> {
        self.admit()?;
        let actions = packed::actions("actions", r.actions, &r.actions_packed)?;
        let (ids, pack) = (r.env_ids, r.packed);
        self.step_envs(&r.handle, caller, ids, actions, move |s| {
            let resp = pb::StepResponse::from(s);
            Ok(if pack { packed::pack_step(resp) } else { resp })
        })
        .await
    }

    /// Steps the envs `ids` of a handle (all when empty) and converts the result with
    /// `then`, on the compute pool when the step is heavy.
    pub(crate) async fn step_envs<T: Send + 'static>(
        &self,
        handle: &str,
        caller: &Caller,
        ids: Vec<u32>,
        actions: Vec<f32>,
        then: impl FnOnce(BatchStep) -> Result<T, GymError> + Send + 'static,
    ) -> Result<T, GymError> {
        let stepped = ids.len();
        let heavy = move |b: &EnvBatch| b.step_is_heavy(if stepped == 0 { b.len() } else { stepped });
        self.with_batch(handle, caller, heavy, move |b| then(b.step_envs(&ids, &actions)?)).await
    }

    async fn render(&self, r: pb::RenderRequest, caller: &Caller) -> Result<pb::RenderResponse, GymError> {
        self.admit()?;
        let size = crate::convert::render_size(r.width, r.height, self.registry.limits().max_message_bytes)?;
        let index = r.env_index as usize;
        let pixels = size.width * size.height;
        let heavy = move |b: &EnvBatch| render_is_heavy(pixels, b.config().rocks());
        self.with_batch(&r.handle, caller, heavy, move |b| {
            let frame = loader_gym_render::draw(&b.view(index)?, size);
            Ok(pb::RenderResponse { width: size.width as u32, height: size.height as u32, rgb: frame.rgb() })
        })
        .await
    }

    pub(crate) fn close(&self, r: pb::CloseRequest, caller: &Caller) -> Result<pb::CloseResponse, GymError> {
        self.registry.remove(&r.handle, caller)?;
        Ok(pb::CloseResponse {})
    }

    async fn session_one(
        &self,
        req: pb::SessionRequest,
        caller: &Caller,
        owned: &mut Vec<String>,
        steps: &mut AsyncSteps,
    ) -> pb::SessionResponse {
        use pb::session_request::Request as Q;
        use pb::session_response::Response as A;
        let mut failed_send = Vec::new();
        let result = match req.request {
            Some(Q::Create(c)) => self.create(c, caller).await.map(|r| {
                owned.push(r.handle.clone());
                A::Create(r)
            }),
            Some(Q::Reset(r)) => async {
                steps.idle(&r.handle, "reset")?;
                self.reset(r, caller).await
            }
            .await
            .map(A::Reset),
            Some(Q::Step(s)) => async {
                steps.idle(&s.handle, "step")?;
                self.step(s, caller).await
            }
            .await
            .map(A::Step),
            Some(Q::Close(c)) => {
                steps.forget(&c.handle);
                self.close(c, caller).map(A::Close)
            }
            Some(Q::Send(s)) => steps.send(self, s, caller).await.map(A::Send),
            Some(Q::Recv(r)) => steps.recv(self, r, caller).await.map(A::Recv).map_err(|e| {
                failed_send = e.failed_send;
                e.error
            }),
            None => Err(GymError::invalid("request", "request: one of create, reset, step, close, send, recv is required")),
        };
        let response = result.unwrap_or_else(|e| {
            let s: Status = e.into();
            A::Error(pb::SessionError { code: s.code() as i32, message: s.message().to_string(), failed_send_env_ids: failed_send })
        });
        pb::SessionResponse { response: Some(response) }
    }
}

type BoxStream<T> = Pin<Box<dyn Stream<Item = Result<T, Status>> + Send>>;

#[tonic::async_trait]
impl LoaderGym for Service {
    async fn get_server_info(&self, r: Request<pb::GetServerInfoRequest>) -> Result<Response<pb::ServerInfo>, Status> {
        let l = self.registry.limits();
        // A principal sees its own load and the server's capacity, never another's
        // work (without tokens every caller is the one anonymous principal).
        let principal = caller_of(&r).principal;
        let load = self.registry.load_of(&principal);
        let streams = self.state.streams_of(&principal);
        Ok(Response::new(pb::ServerInfo {
            server_version: env!("CARGO_PKG_VERSION").into(),
            protocol_version: PROTOCOL_VERSION,
            max_envs: l.max_envs as u32,
            max_batch: l.max_batch as u32,
            max_message_bytes: l.max_message_bytes as u64,
            idle_timeout_s: l.idle_timeout.as_secs_f64(),
            machines: MACHINE_PRESETS.iter().map(|s| s.to_string()).collect(),
            piles: PILE_PRESETS.iter().map(|s| s.to_string()).collect(),
            pile_models: loader_gym_plant::PileModel::NAMES.iter().map(|s| s.to_string()).collect(),
            tasks: vec!["dig".into(), "full".into()],
            policies: POLICY_PRESETS.iter().map(|s| s.to_string()).collect(),
            max_envs_per_client: l.max_envs_per_client as u32,
            max_evaluates: l.max_evaluates as u32,
            memory_budget_bytes: l.memory_budget_bytes,
            memory_used_bytes: load.bytes,
            live_envs: load.envs as u32,
            live_handles: load.handles as u32,
            sessions: streams.sessions as u32,
            running_evaluates: streams.evaluates as u32,
            draining: self.state.draining(),
            // Connections are counted before any token is read: only a server
            // without tokens (one principal) says how many are open.
            connections: if self.state.requires_token { 0 } else { self.state.connections() as u32 },
            max_connections: l.max_connections as u32,
            requires_token: self.state.requires_token,
            principal: principal.0,
            features: FEATURES.iter().map(|s| s.to_string()).collect(),
            latest_revision: crate::gym::LATEST_REVISION,
            revisions: crate::gym::REVISIONS.iter().map(|r| pb::RevisionInfo { number: r.number, changes: r.changes.into() }).collect(),
        }))
    }

    async fn get_spec(&self, r: Request<pb::EnvConfig>) -> Result<Response<pb::EnvSpec>, Status> {
        let cfg = GymConfig::try_from(r.into_inner())?;
        Ok(Response::new(spec(&cfg)))
    }

    async fn create_envs(&self, r: Request<pb::CreateEnvsRequest>) -> Result<Response<pb::CreateEnvsResponse>, Status> {
        let caller = caller_of(&r);
        Ok(Response::new(self.create(r.into_inner(), &caller).await?))
    }

    async fn reset(&self, r: Request<pb::ResetRequest>) -> Result<Response<pb::ResetResponse>, Status> {
        let caller = caller_of(&r);
        Ok(Response::new(Service::reset(self, r.into_inner(), &caller).await?))
    }

    async fn step(&self, r: Request<pb::StepRequest>) -> Result<Response<pb::StepResponse>, Status> {
        let caller = caller_of(&r);
        Ok(Response::new(Service::step(self, r.into_inner(), &caller).await?))
    }

    async fn render(&self, r: Request<pb::RenderRequest>) -> Result<Response<pb::RenderResponse>, Status> {
        let caller = caller_of(&r);
        Ok(Response::new(Service::render(self, r.into_inner(), &caller).await?))
    }

    async fn close(&self, r: Request<pb::CloseRequest>) -> Result<Response<pb::CloseResponse>, Status> {
        let caller = caller_of(&r);
        Ok(Response::new(Service::close(self, r.into_inner(), &caller)?))
    }

    type EvaluateStream = BoxStream<pb::EvaluateEpisode>;

    async fn evaluate(&self, r: Request<pb::EvaluateRequest>) -> Result<Response<Self::EvaluateStream>, Status> {
        self.admit()?;
        let principal = caller_of(&r).principal;
        let stream = crate::evaluate::start(&self.state, self.registry.limits(), r.into_inner(), principal).await?;
        Ok(Response::new(Box::pin(stream)))
    }

    type SessionStream = BoxStream<pb::SessionResponse>;

    async fn session(&self, r: Request<Streaming<pb::SessionRequest>>) -> Result<Response<Self::SessionStream>, Status> {
        self.admit()?;
        let caller = caller_of(&r);
        let grace = self.registry.limits().shutdown_grace;
        let principal = caller.principal.clone();
        let handler = SessionHandler { svc: self.clone(), caller, owned: Vec::new(), steps: AsyncSteps::default() };
        Ok(Response::new(Box::pin(crate::stream::serve(handler, r.into_inner(), self.state.clone(), grace, principal))))
    }
}

/// One Session stream: its caller, the handles it created, and its envs sent and
/// not yet received.
struct SessionHandler {
    svc: Service,
    caller: Caller,
    owned: Vec<String>,
    steps: AsyncSteps,
}

impl crate::stream::StreamHandler for SessionHandler {
    type Req = pb::SessionRequest;
    type Resp = pb::SessionResponse;
    const NAME: &'static str = "session";

    async fn one(&mut self, req: pb::SessionRequest) -> pb::SessionResponse {
        self.svc.session_one(req, &self.caller, &mut self.owned, &mut self.steps).await
    }

    fn end(self) {
        for h in &self.owned {
            self.svc.registry.discard(h);
        }
        if !self.owned.is_empty() {
            tracing::info!(handles = self.owned.len(), "session ended; freed its env batches");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::limits::Limits;

    fn service() -> Service {
        let (_tx, rx) = tokio::sync::watch::channel(false);
        Service::new(Arc::new(Registry::new(Limits::default())), Arc::new(ServerState::new(rx, 2)))
    }

    fn config() -> pb::EnvConfig {
        pb::EnvConfig { machine: "st14".into(), ..Default::default() }
    }

    #[test]
    fn frames_past_the_default_size_or_of_a_rock_pile_are_drawn_off_the_answering_threads() {
        assert!(!render_is_heavy(480 * 240, false));
        assert!(!render_is_heavy(64 * 64, false));
        assert!(render_is_heavy(480 * 241, false));
        assert!(render_is_heavy(2048 * 2048, false));
        assert!(render_is_heavy(64 * 64, true));
    }

    #[tokio::test]
    async fn a_panic_inside_one_handle_fails_it_with_internal_and_spares_the_others() {
        let svc = service();
        let me = Caller::local();
        let a = svc.create(pb::CreateEnvsRequest { config: Some(config()), num_envs: 1 }, &me).await.unwrap().handle;
        let b = svc.create(pb::CreateEnvsRequest { config: Some(config()), num_envs: 1 }, &me).await.unwrap().handle;
        svc.reset(pb::ResetRequest { handle: b.clone(), seed: Some(1), mask: vec![], ..Default::default() }, &me).await.unwrap();
        // What a bug inside an env looks like to the service, inline and on the pool.
        for heavy in [false, true] {
            let h = svc.create(pb::CreateEnvsRequest { config: Some(config()), num_envs: 1 }, &me).await.unwrap().handle;
            let err = svc.with_batch::<()>(&h, &me, |_| heavy, |_| panic!("injected")).await.unwrap_err();
            let status: Status = err.into();
            assert_eq!(status.code(), tonic::Code::Internal);
            assert!(status.message().contains(&h), "{}", status.message());
            let gone: Status =
                svc.step(pb::StepRequest { handle: h, actions: vec![0.0], ..Default::default() }, &me).await.unwrap_err().into();
            assert_eq!(gone.code(), tonic::Code::NotFound);
        }
        let _ = a;
        assert!(svc.step(pb::StepRequest { handle: b, actions: vec![0.5], ..Default::default() }, &me).await.is_ok());
    }
}
