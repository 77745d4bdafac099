//! The gRPC service: thin handlers that convert, call the domain, and convert back.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::pin::Pin;
use std::sync::{Arc, Mutex};

use loader_gym_controllers::{Alc, POLICY_PRESETS, alc_preset, policies_for};
use loader_gym_episode::{EpisodeOptions, StudySetup, default_threads, run_batch};
use loader_gym_plant::{MACHINE_PRESETS, PILE_PRESETS, PlantConfig};
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tokio_stream::{Stream, StreamExt};
use tonic::{Request, Response, Status, Streaming};

use crate::convert::{episode, policy_with_overrides, spec};
use crate::gym::{EnvBatch, GymConfig, GymError};
use crate::pb;
use crate::pb::loader_gym_server::LoaderGym;
use crate::registry::Registry;

/// Protocol version of `proto/loadergym/v1`.
pub const PROTOCOL_VERSION: u32 = 1;

/// The service state: the registry of env batches.
#[derive(Clone)]
pub struct Service {
    registry: Arc<Registry>,
}

impl Service {
    /// A service over a registry.
    pub fn new(registry: Arc<Registry>) -> Self {
        Service { registry }
    }

    fn create(&self, r: pb::CreateEnvsRequest) -> Result<pb::CreateEnvsResponse, GymError> {
        let cfg = Arc::new(GymConfig::try_from(r.config.ok_or_else(|| GymError::InvalidArgument("config: required".into()))?)?);
        let n = r.num_envs as usize;
        let c = cfg.clone();
        let (handle, _) = self.registry.insert(move || EnvBatch::new(c, n), n)?;
        tracing::info!(handle, num_envs = n, machine = %cfg.plant.machine.name, "created env batch");
        Ok(pb::CreateEnvsResponse { handle, spec: Some(spec(&cfg)) })
    }

    /// Runs `f` on a handle's batch; a panic inside closes the handle and reports INTERNAL.
    fn with_batch<T>(&self, handle: u64, f: impl FnOnce(&mut EnvBatch) -> Result<T, GymError>) -> Result<T, GymError> {
        let batch = self.registry.get(handle)?;
        let result = catch_unwind(AssertUnwindSafe(|| {
            let mut b = batch.lock().map_err(|_| GymError::Internal(format!("handle = {handle}: env batch is poisoned")))?;
            f(&mut b)
        }));
        match result {
            Ok(r) => r,
            Err(_) => {
                self.registry.remove(handle);
                tracing::error!(handle, "env batch panicked; handle closed");
                Err(GymError::Internal(format!("handle = {handle}: an env failed internally and the handle was closed; create a new one")))
            }
        }
    }

    fn reset(&self, r: pb::ResetRequest) -> Result<pb::ResetResponse, GymError> {
        self.with_batch(r.handle, |b| {
            let (observations, infos) = b.reset(r.seed, &r.mask)?;
            Ok(pb::ResetResponse { observations, info: Some(crate::convert::batch_info(&infos)) })
        })
    }

    fn step(&self, r: pb::StepRequest) -> Result<pb::StepResponse, GymError> {
        self.with_batch(r.handle, |b| Ok(b.step(&r.actions)?.into()))
    }

    fn close(&self, r: pb::CloseRequest) -> Result<pb::CloseResponse, GymError> {
        if self.registry.remove(r.handle) {
            Ok(pb::CloseResponse {})
        } else {
            Err(GymError::NotFound(format!("handle = {}: no such env batch", r.handle)))
        }
    }

    fn session_one(&self, req: pb::SessionRequest, owned: &Mutex<Vec<u64>>) -> pb::SessionResponse {
        use pb::session_request::Request as Q;
        use pb::session_response::Response as A;
        let result = match req.request {
            Some(Q::Create(c)) => self.create(c).map(|r| {
                owned.lock().expect("session lock").push(r.handle);
                A::Create(r)
            }),
            Some(Q::Reset(r)) => self.reset(r).map(A::Reset),
            Some(Q::Step(s)) => self.step(s).map(A::Step),
            Some(Q::Close(c)) => self.close(c).map(A::Close),
            None => Err(GymError::InvalidArgument("request: one of create, reset, step, close is required".into())),
        };
        let response = result.unwrap_or_else(|e| {
            let s: Status = e.into();
            A::Error(pb::SessionError { code: s.code() as i32, message: s.message().to_string() })
        });
        pb::SessionResponse { response: Some(response) }
    }
}

type BoxStream<T> = Pin<Box<dyn Stream<Item = Result<T, Status>> + Send>>;

#[tonic::async_trait]
impl LoaderGym for Service {
    async fn get_server_info(&self, _: Request<pb::GetServerInfoRequest>) -> Result<Response<pb::ServerInfo>, Status> {
        let l = self.registry.limits();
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
        }))
    }

    async fn get_spec(&self, r: Request<pb::EnvConfig>) -> Result<Response<pb::EnvSpec>, Status> {
        let cfg = GymConfig::try_from(r.into_inner())?;
        Ok(Response::new(spec(&cfg)))
    }

    async fn create_envs(&self, r: Request<pb::CreateEnvsRequest>) -> Result<Response<pb::CreateEnvsResponse>, Status> {
        Ok(Response::new(self.create(r.into_inner())?))
    }

    async fn reset(&self, r: Request<pb::ResetRequest>) -> Result<Response<pb::ResetResponse>, Status> {
        Ok(Response::new(Service::reset(self, r.into_inner())?))
    }

    async fn step(&self, r: Request<pb::StepRequest>) -> Result<Response<pb::StepResponse>, Status> {
        Ok(Response::new(Service::step(self, r.into_inner())?))
    }

    async fn close(&self, r: Request<pb::CloseRequest>) -> Result<Response<pb::CloseResponse>, Status> {
        Ok(Response::new(Service::close(self, r.into_inner())?))
    }

    type EvaluateStream = BoxStream<pb::EvaluateEpisode>;

    async fn evaluate(&self, r: Request<pb::EvaluateRequest>) -> Result<Response<Self::EvaluateStream>, Status> {
        let r = r.into_inner();
        let plant = PlantConfig { machine: Some(r.machine.clone()), pile: Some(r.pile.clone()), ..Default::default() }
            .into_params()
            .map_err(|e| Status::invalid_argument(format!("machine/pile: {e}")))?;
        let preset = alc_preset(&plant.machine, &r.policy).ok_or_else(|| {
            Status::invalid_argument(format!(
                "policy = {:?}: allowed {} for {}",
                r.policy,
                policies_for(&plant.machine).join(", "),
                r.machine
            ))
        })?;
        let policy = policy_with_overrides(preset, &r.params)?;
        if r.episodes == 0 || r.episodes > 100_000 {
            return Err(Status::invalid_argument(format!("episodes = {}: allowed 1 to 100000", r.episodes)));
        }
        let setup = StudySetup::of(&plant.machine).expect("every machine preset has a study setup");
        let mut plant = plant;
        plant.initial.lip_to_toe_m = setup.lip_to_toe_m;
        let params = Arc::new(plant);
        let (tx, rx) = mpsc::channel(256);
        let opts = EpisodeOptions {
            control_period_s: policy.control_period_s,
            time_limit_s: setup.episode_time_limit_s,
            record_trace: r.include_traces,
            randomisation: None,
        };
        tokio::task::spawn_blocking(move || {
            let alc = Alc::new(policy);
            let threads = default_threads();
            let seeds: Vec<u64> = (0..r.episodes as u64).map(|i| r.seed.wrapping_add(i)).collect();
            // Chunks keep results streaming while the rest run, in seed order.
            for chunk in seeds.chunks(threads * 8) {
                for e in run_batch(&params, &alc, chunk, threads, &opts) {
                    if tx.blocking_send(Ok(episode(&e.metrics, &e.trace))).is_err() {
                        return; // The client went away.
                    }
                }
            }
        });
        Ok(Response::new(Box::pin(ReceiverStream::new(rx))))
    }

    type SessionStream = BoxStream<pb::SessionResponse>;

    async fn session(&self, r: Request<Streaming<pb::SessionRequest>>) -> Result<Response<Self::SessionStream>, Status> {
        let mut inbound = r.into_inner();
        let (tx, rx) = mpsc::channel(64);
        let svc = self.clone();
        tokio::spawn(async move {
            let owned = Mutex::new(Vec::new());
            while let Some(msg) = inbound.next().await {
                let Ok(req) = msg else { break };
                let resp = svc.session_one(req, &owned);
                if tx.send(Ok(resp)).await.is_err() {
                    break;
                }
            }
            // The stream ended or broke: free what it created.
            let handles = owned.into_inner().unwrap_or_default();
            for h in &handles {
                svc.registry.remove(*h);
            }
            if !handles.is_empty() {
                tracing::info!(?handles, "session ended; freed its env batches");
            }
        });
        Ok(Response::new(Box::pin(ReceiverStream::new(rx))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registry::Limits;

    fn config() -> pb::EnvConfig {
        pb::EnvConfig { machine: "st14".into(), ..Default::default() }
    }

    #[test]
    fn a_panic_inside_one_handle_fails_it_with_internal_and_spares_the_others() {
        let svc = Service::new(Arc::new(Registry::new(Limits::default())));
        let a = svc.create(pb::CreateEnvsRequest { config: Some(config()), num_envs: 1 }).unwrap().handle;
        let b = svc.create(pb::CreateEnvsRequest { config: Some(config()), num_envs: 1 }).unwrap().handle;
        svc.reset(pb::ResetRequest { handle: b, seed: Some(1), mask: vec![] }).unwrap();
        // What a bug inside an env looks like to the service.
        let err = svc.with_batch::<()>(a, |_| panic!("injected")).unwrap_err();
        let status: Status = err.into();
        assert_eq!(status.code(), tonic::Code::Internal);
        assert!(status.message().contains(&format!("handle = {a}")), "{}", status.message());
        // The failed handle is gone; the other one still steps.
        let gone: Status = svc.step(pb::StepRequest { handle: a, actions: vec![0.0] }).unwrap_err().into();
        assert_eq!(gone.code(), tonic::Code::NotFound);
        assert!(svc.step(pb::StepRequest { handle: b, actions: vec![0.5] }).is_ok());
    }
}
