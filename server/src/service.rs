//! The gRPC service: thin handlers that convert, call the domain, and convert back.
//!
//! Env work runs off the async workers: anything heavier than a small reduced-pile
//! batch (a rock pile, a reset that runs the ALC to entry, a large batch) goes to the
//! blocking pool, at most `compute_slots` at once, so a long call on one handle holds
//! up no other handle beyond the CPU it shares; a small step stays inline, where it
//! takes a few microseconds. A panic in env work becomes INTERNAL (and frees the
//! handle it happened on), never a lost reply.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use loader_gym_controllers::{Alc, POLICY_PRESETS, alc_preset, policies_for};
use loader_gym_episode::{EpisodeOptions, StudySetup, run_batch};
use loader_gym_plant::{MACHINE_PRESETS, PILE_PRESETS, PlantConfig};
use tokio::sync::{Semaphore, mpsc, watch};
use tokio_stream::wrappers::ReceiverStream;
use tokio_stream::{Stream, StreamExt};
use tonic::{Request, Response, Status, Streaming};

use crate::convert::{episode, policy_with_overrides, spec};
use crate::gym::{EnvBatch, GymConfig, GymError, echo};
use crate::pb;
use crate::pb::loader_gym_server::LoaderGym;
use crate::principal::{Caller, ConnId, Principal};
use crate::registry::Registry;

/// Protocol version of `proto/loadergym/v2`.
pub const PROTOCOL_VERSION: u32 = 2;

/// Batches at least this large are heavy to step (they use every core).
const HEAVY_STEP_ENVS: usize = 64;
/// Batches at least this large are heavy to reset (a dig reset runs the ALC to entry).
const HEAVY_RESET_ENVS: usize = 8;

/// What the server shares between calls: the drain signal and the live counts.
pub struct ServerState {
    draining: watch::Receiver<bool>,
    sessions: AtomicUsize,
    evaluates: AtomicUsize,
    evaluate_episodes: AtomicU64,
    compute: Arc<Semaphore>,
    compute_slots: usize,
    compute_nice: i32,
    connections: std::sync::OnceLock<Arc<AtomicUsize>>,
    requires_token: bool,
}

impl ServerState {
    /// A state that drains when `draining` turns true; `compute_slots` heavy jobs at once.
    pub fn new(draining: watch::Receiver<bool>, compute_slots: usize) -> Self {
        let compute_slots = compute_slots.max(1);
        ServerState {
            draining,
            sessions: AtomicUsize::new(0),
            evaluates: AtomicUsize::new(0),
            evaluate_episodes: AtomicU64::new(0),
            compute: Arc::new(Semaphore::new(compute_slots)),
            compute_slots,
            compute_nice: 0,
            connections: std::sync::OnceLock::new(),
            requires_token: false,
        }
    }

    /// Runs env work at this niceness (0 to 19; see `priority`).
    pub fn with_compute_nice(mut self, nice: i32) -> Self {
        self.compute_nice = nice;
        self
    }

    /// Says that calls need a token (for `GetServerInfo`).
    pub fn with_tokens(mut self, required: bool) -> Self {
        self.requires_token = required;
        self
    }

    /// Shares the count of open connections (for `GetServerInfo`).
    pub fn set_connections(&self, open: Arc<AtomicUsize>) {
        let _ = self.connections.set(open);
    }

    /// Open connections now.
    pub fn connections(&self) -> usize {
        self.connections.get().map_or(0, |c| c.load(Ordering::SeqCst))
    }

    /// Sessions and Evaluates open now.
    pub fn streams_open(&self) -> usize {
        self.sessions.load(Ordering::SeqCst) + self.evaluates.load(Ordering::SeqCst)
    }

    fn draining(&self) -> bool {
        *self.draining.borrow()
    }
}

/// The service: the registry of env batches and the shared state.
#[derive(Clone)]
pub struct Service {
    registry: Arc<Registry>,
    state: Arc<ServerState>,
}

/// Decrements a counter when dropped.
struct Counted<'a>(&'a AtomicUsize);

impl Drop for Counted<'_> {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// The caller of a request: its principal (set by authentication) and connection.
pub fn caller_of<T>(r: &Request<T>) -> Caller {
    let principal = r.extensions().get::<Principal>().cloned().unwrap_or_else(Principal::anonymous);
    Caller { principal, conn: r.remote_addr().map(|a| ConnId(a.to_string())) }
}

/// Runs env work: inline when light, else on the blocking pool within the compute
/// slots; a panic becomes INTERNAL.
async fn compute<T: Send + 'static>(
    state: &ServerState,
    heavy: bool,
    f: impl FnOnce() -> Result<T, GymError> + Send + 'static,
) -> Result<T, GymError> {
    let guarded = |f: Box<dyn FnOnce() -> Result<T, GymError> + Send>| {
        catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| Err(GymError::Internal("env work failed internally".into())))
    };
    if !heavy {
        return guarded(Box::new(f));
    }
    let permit = state.compute.clone().acquire_owned().await.map_err(|_| GymError::Unavailable("the server is shutting down".into()))?;
    let nice = state.compute_nice;
    tokio::task::spawn_blocking(move || {
        let _permit = permit;
        crate::priority::lower_this_thread(nice);
        guarded(Box::new(f))
    })
    .await
    .unwrap_or_else(|e| Err(GymError::Internal(format!("env work failed internally: {e}"))))
}

impl Service {
    /// A service over a registry and a state.
    pub fn new(registry: Arc<Registry>, state: Arc<ServerState>) -> Self {
        Service { registry, state }
    }

    fn admit(&self) -> Result<(), GymError> {
        if self.state.draining() { Err(GymError::Unavailable("the server is shutting down: no new work".into())) } else { Ok(()) }
    }

    async fn create(&self, r: pb::CreateEnvsRequest, caller: &Caller) -> Result<pb::CreateEnvsResponse, GymError> {
        self.admit()?;
        let cfg = Arc::new(GymConfig::try_from(r.config.ok_or_else(|| GymError::InvalidArgument("config: required".into()))?)?);
        let n = r.num_envs as usize;
        let limit = self.registry.limits().max_message_bytes;
        if n > 0 && cfg.response_bytes(n) > limit {
            return Err(GymError::ResourceExhausted(format!(
                "num_envs = {n}: its Step responses would take about {} bytes with this config, over the server's message limit of {limit} bytes",
                cfg.response_bytes(n)
            )));
        }
        let reservation = self.registry.reserve(&caller.principal, n, cfg.env_bytes())?;
        let heavy = cfg.rocks() || n >= HEAVY_STEP_ENVS;
        let c = cfg.clone();
        let batch = compute(&self.state, heavy, move || Ok(EnvBatch::new(c, n))).await?;
        let handle = self.registry.insert(reservation, batch, caller);
        tracing::info!(num_envs = n, machine = %cfg.plant.machine.name, principal = %caller.principal.0, "created env batch");
        Ok(pb::CreateEnvsResponse { handle, spec: Some(spec(&cfg)) })
    }

    /// Runs `f` on a handle's batch; a panic inside frees the handle and reports INTERNAL.
    async fn with_batch<T: Send + 'static>(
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

    async fn reset(&self, r: pb::ResetRequest, caller: &Caller) -> Result<pb::ResetResponse, GymError> {
        self.admit()?;
        let heavy = |b: &EnvBatch| b.config().rocks() || b.len() >= HEAVY_RESET_ENVS;
        self.with_batch(&r.handle, caller, heavy, move |b| {
            let (observations, infos) = b.reset(r.seed, &r.mask)?;
            Ok(pb::ResetResponse { observations, info: Some(crate::convert::batch_info(&infos)) })
        })
        .await
    }

    async fn step(&self, r: pb::StepRequest, caller: &Caller) -> Result<pb::StepResponse, GymError> {
        self.admit()?;
        let heavy = |b: &EnvBatch| b.config().rocks() || b.len() >= HEAVY_STEP_ENVS;
        let handle = r.handle.clone();
        self.with_batch(&handle, caller, heavy, move |b| Ok(b.step(&r.actions)?.into())).await
    }

    fn close(&self, r: pb::CloseRequest, caller: &Caller) -> Result<pb::CloseResponse, GymError> {
        self.registry.remove(&r.handle, caller)?;
        Ok(pb::CloseResponse {})
    }

    async fn session_one(&self, req: pb::SessionRequest, caller: &Caller, owned: &mut Vec<String>) -> pb::SessionResponse {
        use pb::session_request::Request as Q;
        use pb::session_response::Response as A;
        let result = match req.request {
            Some(Q::Create(c)) => self.create(c, caller).await.map(|r| {
                owned.push(r.handle.clone());
                A::Create(r)
            }),
            Some(Q::Reset(r)) => self.reset(r, caller).await.map(A::Reset),
            Some(Q::Step(s)) => self.step(s, caller).await.map(A::Step),
            Some(Q::Close(c)) => self.close(c, caller).map(A::Close),
            None => Err(GymError::InvalidArgument("request: one of create, reset, step, close is required".into())),
        };
        let response = result.unwrap_or_else(|e| {
            let s: Status = e.into();
            A::Error(pb::SessionError { code: s.code() as i32, message: s.message().to_string() })
        });
        pb::SessionResponse { response: Some(response) }
    }

    fn evaluate_plan(
        &self,
        r: &pb::EvaluateRequest,
    ) -> Result<(std::sync::Arc<loader_gym_plant::PlantParams>, loader_gym_controllers::AlcParams, EpisodeOptions), GymError> {
        let Some(setup) = StudySetup::named(&r.machine) else {
            return Err(GymError::InvalidArgument(format!("machine = {}: allowed {}", echo(&r.machine), MACHINE_PRESETS.join(", "))));
        };
        let pile = if r.pile.is_empty() { setup.pile } else { r.pile.as_str() };
        if !PILE_PRESETS.contains(&pile) {
            return Err(GymError::InvalidArgument(format!("pile = {}: allowed {}", echo(&r.pile), PILE_PRESETS.join(", "))));
        }
        let plant = PlantConfig { machine: Some(r.machine.clone()), pile: Some(pile.to_string()), ..Default::default() }
            .into_params()
            .map_err(|e| GymError::InvalidArgument(crate::gym::cut(&e.to_string(), 600)))?;
        let preset = alc_preset(&plant.machine, &r.policy).ok_or_else(|| {
            GymError::InvalidArgument(format!(
                "policy = {}: allowed {} for {}",
                echo(&r.policy),
                policies_for(&plant.machine).join(", "),
                r.machine
            ))
        })?;
        let policy = policy_with_overrides(preset, &r.params)?;
        // The machine-specific checks too (poses within the cylinders' strokes).
        policy
            .validate_for("", &plant.machine)
            .map_err(|e| GymError::InvalidArgument(format!("params: {}", crate::gym::cut(&e.to_string(), 600))))?;
        if r.episodes == 0 || r.episodes > 100_000 {
            return Err(GymError::InvalidArgument(format!("episodes = {}: allowed 1 to 100000", r.episodes)));
        }
        let mut plant = plant;
        plant.initial.lip_to_toe_m = setup.lip_to_toe_m;
        let opts = EpisodeOptions {
            control_period_s: policy.control_period_s,
            time_limit_s: setup.episode_time_limit_s,
            record_trace: r.include_traces,
            randomisation: None,
        };
        Ok((Arc::new(plant), policy, opts))
    }
}

type BoxStream<T> = Pin<Box<dyn Stream<Item = Result<T, Status>> + Send>>;

#[tonic::async_trait]
impl LoaderGym for Service {
    async fn get_server_info(&self, r: Request<pb::GetServerInfoRequest>) -> Result<Response<pb::ServerInfo>, Status> {
        let l = self.registry.limits();
        let load = self.registry.load();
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
            sessions: self.state.sessions.load(Ordering::SeqCst) as u32,
            running_evaluates: self.state.evaluates.load(Ordering::SeqCst) as u32,
            draining: self.state.draining(),
            connections: self.state.connections() as u32,
            max_connections: l.max_connections as u32,
            requires_token: self.state.requires_token,
            principal: caller_of(&r).principal.0,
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

    async fn close(&self, r: Request<pb::CloseRequest>) -> Result<Response<pb::CloseResponse>, Status> {
        let caller = caller_of(&r);
        Ok(Response::new(Service::close(self, r.into_inner(), &caller)?))
    }

    type EvaluateStream = BoxStream<pb::EvaluateEpisode>;

    async fn evaluate(&self, r: Request<pb::EvaluateRequest>) -> Result<Response<Self::EvaluateStream>, Status> {
        self.admit()?;
        let r = r.into_inner();
        let (params, policy, opts) = self.evaluate_plan(&r)?;
        let l = self.registry.limits();
        // Admission: concurrent Evaluates and their episodes in all.
        let running = self.state.evaluates.fetch_add(1, Ordering::SeqCst);
        let guard = EvaluateGuard { state: self.state.clone(), episodes: r.episodes as u64 };
        let booked = self.state.evaluate_episodes.fetch_add(r.episodes as u64, Ordering::SeqCst);
        if running >= l.max_evaluates {
            return Err(Status::resource_exhausted(format!(
                "{running} Evaluate calls are running and the server allows {} at once",
                l.max_evaluates
            )));
        }
        if booked + r.episodes as u64 > l.max_evaluate_episodes {
            return Err(Status::resource_exhausted(format!(
                "episodes = {}: {booked} episodes of other Evaluate calls are in flight and the server allows {} in all",
                r.episodes, l.max_evaluate_episodes
            )));
        }
        let (tx, rx) = mpsc::channel(256);
        let threads = self.state.compute_slots;
        let nice = self.state.compute_nice;
        let draining = self.state.draining.clone();
        let permit = self.state.compute.clone().acquire_owned().await.map_err(|_| Status::unavailable("the server is shutting down"))?;
        tokio::task::spawn_blocking(move || {
            let (_guard, _permit) = (guard, permit);
            crate::priority::lower_this_thread(nice);
            let alc = Alc::new(policy);
            let seeds: Vec<u64> = (0..r.episodes as u64).map(|i| r.seed.wrapping_add(i)).collect();
            stream_chunks(&tx, &seeds, threads * 8, &draining, |chunk| {
                run_batch(&params, &alc, chunk, threads, &opts).iter().map(|e| episode(&e.metrics, &e.trace)).collect()
            });
        });
        Ok(Response::new(Box::pin(ReceiverStream::new(rx))))
    }

    type SessionStream = BoxStream<pb::SessionResponse>;

    async fn session(&self, r: Request<Streaming<pb::SessionRequest>>) -> Result<Response<Self::SessionStream>, Status> {
        self.admit()?;
        let caller = caller_of(&r);
        let mut inbound = r.into_inner();
        let (tx, rx) = mpsc::channel(64);
        let svc = self.clone();
        let grace = self.registry.limits().shutdown_grace;
        svc.state.sessions.fetch_add(1, Ordering::SeqCst);
        tokio::spawn(async move {
            let _counted = Counted(&svc.state.sessions);
            let mut owned = Vec::new();
            let mut draining = svc.state.draining.clone();
            let drained = async move {
                let _ = draining.wait_for(|d| *d).await;
                tokio::time::sleep(grace).await;
            };
            tokio::pin!(drained);
            loop {
                tokio::select! {
                    msg = inbound.next() => {
                        let req = match msg {
                            None => break,
                            Some(Ok(req)) => req,
                            // Undecodable or broken input ends the stream with a status.
                            // Undecodable bytes are INTERNAL by gRPC's status table, as
                            // tonic answers them on a unary call; an oversized message is
                            // RESOURCE_EXHAUSTED.
                            Some(Err(e)) => {
                                let code = match e.code() {
                                    tonic::Code::OutOfRange => tonic::Code::ResourceExhausted,
                                    tonic::Code::Ok => tonic::Code::Unknown,
                                    c => c,
                                };
                                let status = Status::new(code, format!("session: request stream broken: {}", crate::gym::cut(e.message(), 200)));
                                let _ = tx.send(Err(status)).await;
                                break;
                            }
                        };
                        let resp = svc.session_one(req, &caller, &mut owned).await;
                        if tx.send(Ok(resp)).await.is_err() {
                            break;
                        }
                    }
                    _ = &mut drained => {
                        let _ = tx.send(Err(Status::unavailable("the server is shutting down: session ended"))).await;
                        break;
                    }
                }
            }
            // The stream ended or broke: free what it created.
            for h in &owned {
                svc.registry.discard(h);
            }
            if !owned.is_empty() {
                tracing::info!(handles = owned.len(), "session ended; freed its env batches");
            }
        });
        Ok(Response::new(Box::pin(ReceiverStream::new(rx))))
    }
}

/// An Evaluate's work: its seeds in chunks of `chunk`, each chunk's episodes streamed
/// in seed order while the next runs. Between chunks it stops if the client went
/// away, or the server drains (then with UNAVAILABLE); a panic in `run` ends the
/// stream with INTERNAL, never with OK and episodes missing.
fn stream_chunks(
    tx: &mpsc::Sender<Result<pb::EvaluateEpisode, Status>>,
    seeds: &[u64],
    chunk: usize,
    draining: &watch::Receiver<bool>,
    mut run: impl FnMut(&[u64]) -> Vec<pb::EvaluateEpisode>,
) {
    for part in seeds.chunks(chunk.max(1)) {
        if tx.is_closed() {
            return;
        }
        if *draining.borrow() {
            let _ = tx.blocking_send(Err(Status::unavailable("the server is shutting down: Evaluate cancelled")));
            return;
        }
        let Ok(episodes) = catch_unwind(AssertUnwindSafe(|| run(part))) else {
            let _ = tx.blocking_send(Err(Status::internal("an evaluation worker failed internally; the remaining episodes were not run")));
            return;
        };
        for e in episodes {
            if tx.blocking_send(Ok(e)).is_err() {
                return; // The client went away.
            }
        }
    }
}

/// Books a running Evaluate and its episodes; released when the work ends.
struct EvaluateGuard {
    state: Arc<ServerState>,
    episodes: u64,
}

impl Drop for EvaluateGuard {
    fn drop(&mut self) {
        self.state.evaluates.fetch_sub(1, Ordering::SeqCst);
        self.state.evaluate_episodes.fetch_sub(self.episodes, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gym::Env;
    use crate::limits::Limits;

    fn service() -> Service {
        let (_tx, rx) = watch::channel(false);
        Service::new(Arc::new(Registry::new(Limits::default())), Arc::new(ServerState::new(rx, 2)))
    }

    fn config() -> pb::EnvConfig {
        pb::EnvConfig { machine: "st14".into(), ..Default::default() }
    }

    #[tokio::test]
    async fn a_panic_inside_one_handle_fails_it_with_internal_and_spares_the_others() {
        let svc = service();
        let me = Caller::local();
        let a = svc.create(pb::CreateEnvsRequest { config: Some(config()), num_envs: 1 }, &me).await.unwrap().handle;
        let b = svc.create(pb::CreateEnvsRequest { config: Some(config()), num_envs: 1 }, &me).await.unwrap().handle;
        svc.reset(pb::ResetRequest { handle: b.clone(), seed: Some(1), mask: vec![] }, &me).await.unwrap();
        // What a bug inside an env looks like to the service, inline and on the pool.
        for heavy in [false, true] {
            let h = svc.create(pb::CreateEnvsRequest { config: Some(config()), num_envs: 1 }, &me).await.unwrap().handle;
            let err = svc.with_batch::<()>(&h, &me, |_| heavy, |_| panic!("injected")).await.unwrap_err();
            let status: Status = err.into();
            assert_eq!(status.code(), tonic::Code::Internal);
            assert!(status.message().contains(&h), "{}", status.message());
            let gone: Status = svc.step(pb::StepRequest { handle: h, actions: vec![0.0] }, &me).await.unwrap_err().into();
            assert_eq!(gone.code(), tonic::Code::NotFound);
        }
        let _ = a;
        assert!(svc.step(pb::StepRequest { handle: b, actions: vec![0.5] }, &me).await.is_ok());
    }

    #[tokio::test]
    async fn a_panicking_evaluate_worker_ends_the_stream_with_internal_and_a_drain_with_unavailable() {
        let collect = |panic_at: Option<u64>, drain: bool| {
            let (tx, mut rx) = mpsc::channel(64);
            let (dtx, drx) = watch::channel(false);
            std::thread::spawn(move || {
                stream_chunks(&tx, &(0..12).collect::<Vec<u64>>(), 4, &drx, |part| {
                    if panic_at.is_some_and(|p| part.contains(&p)) {
                        panic!("injected");
                    }
                    if drain {
                        let _ = dtx.send(true);
                    }
                    part.iter().map(|&seed| pb::EvaluateEpisode { seed, ..Default::default() }).collect()
                })
            });
            let mut out = Vec::new();
            while let Some(x) = rx.blocking_recv() {
                out.push(x.map(|e| e.seed).map_err(|s| s.code()));
            }
            out
        };
        let all = tokio::task::spawn_blocking(move || collect(None, false)).await.unwrap();
        assert_eq!(all, (0..12).map(Ok).collect::<Vec<_>>());
        let broken = tokio::task::spawn_blocking(move || collect(Some(5), false)).await.unwrap();
        assert_eq!(broken, vec![Ok(0), Ok(1), Ok(2), Ok(3), Err(tonic::Code::Internal)]);
        let drained = tokio::task::spawn_blocking(move || collect(None, true)).await.unwrap();
        assert_eq!(drained, vec![Ok(0), Ok(1), Ok(2), Ok(3), Err(tonic::Code::Unavailable)]);
    }

    #[test]
    fn the_response_size_estimate_bounds_real_responses() {
        use prost::Message;
        for (task, mode) in
            [("dig", pb::AutoresetMode::SameStep), ("full", pb::AutoresetMode::SameStep), ("dig", pb::AutoresetMode::NextStep)]
        {
            let input = pb::EnvConfig { task: task.into(), autoreset_mode: mode as i32, episode_time_limit_s: 9.0, ..config() };
            let cfg = Arc::new(GymConfig::try_from(input).unwrap());
            let n = 16;
            let mut b = EnvBatch::new(cfg.clone(), n);
            let (observations, infos) = b.reset(Some(1), &[]).unwrap();
            let mut worst = pb::ResetResponse { observations, info: Some(crate::convert::batch_info(&infos)) }.encoded_len();
            let actions = vec![0.0; n * cfg.action_len()];
            let mut ended = false;
            for _ in 0..400 {
                let r: pb::StepResponse = b.step(&actions).unwrap().into();
                worst = worst.max(r.encoded_len());
                ended |= r.truncated.iter().chain(&r.terminated).any(|&x| x);
                if ended && mode == pb::AutoresetMode::SameStep {
                    break;
                }
            }
            assert!(ended, "{task}: an episode ended");
            let estimate = cfg.response_bytes(n);
            assert!(worst <= estimate && 3 * worst >= estimate, "{task} {mode:?}: {worst} B measured, {estimate} B estimated");
        }
    }

    #[test]
    fn the_reduced_envs_memory_estimate_bounds_its_size() {
        let cfg = GymConfig::try_from(config()).unwrap();
        assert!((std::mem::size_of::<Env>() as u64) < cfg.env_bytes(), "{} B", std::mem::size_of::<Env>());
    }
}
