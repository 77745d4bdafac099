//! `dm_env_rpc.v1.Environment`: the `Process` stream, one response per request in
//! order, errors in-band as `google.rpc.Status` (their messages name the field, the
//! uid and what is allowed). Worlds are env handles of the loader-gym service,
//! created by and bound to the stream that created them (its principal's quotas and
//! the server's memory budget apply; they are freed when the stream ends). A stream
//! joins one world at a time; several worlds per stream are supported.

use std::collections::HashMap;

use tonic::{Request, Response, Status, Streaming};

use super::pb::environment_request::Payload as Q;
use super::pb::environment_response::Payload as A;
use super::pb::{self, EnvironmentStateType, Tensor};
use super::settings::{seed, world_config};
use super::tensor::{floats, scalar, scalar_action};
use super::world::{Joined, specs_of};
use crate::gym::{GymError, echo};
use crate::pb as lg;
use crate::principal::Caller;
use crate::service::{Service, caller_of};

/// The dm_env_rpc service, over the loader-gym service.
#[derive(Clone)]
pub struct DmEnvRpc {
    svc: Service,
}

impl DmEnvRpc {
    /// The service over `svc`'s registry and state.
    pub fn new(svc: Service) -> Self {
        DmEnvRpc { svc }
    }
}

/// One `Process` stream.
struct Process {
    svc: Service,
    caller: Caller,
    /// Worlds this stream created, with their env specs.
    worlds: HashMap<String, lg::EnvSpec>,
    /// Seeds set by ResetWorld for worlds not joined, used at their next join.
    pending_seeds: HashMap<String, u64>,
    joined: Option<Joined>,
}

/// An in-band error.
fn err(code: tonic::Code, message: String) -> A {
    A::Error(tonic_types::pb::Status { code: code as i32, message, details: vec![] })
}

fn invalid(message: String) -> A {
    err(tonic::Code::InvalidArgument, message)
}

fn gym(e: GymError) -> A {
    let s: Status = e.into();
    err(s.code(), s.message().to_string())
}

fn no_world(name: &str) -> A {
    err(tonic::Code::NotFound, format!("world_name = {}: no such world on this stream (worlds are the stream's own)", echo(name)))
}

impl Process {
    async fn create_world(&mut self, r: pb::CreateWorldRequest) -> A {
        let config = match world_config(&r.settings) {
            Ok(c) => c,
            Err(m) => return invalid(m),
        };
        match self.svc.create(lg::CreateEnvsRequest { config: Some(config), num_envs: 1 }, &self.caller).await {
            Ok(made) => {
                let spec = made.spec.unwrap_or_default();
                self.worlds.insert(made.handle.clone(), spec);
                A::CreateWorld(pb::CreateWorldResponse { world_name: made.handle })
            }
            Err(e) => gym(e),
        }
    }

    fn join_world(&mut self, r: pb::JoinWorldRequest) -> A {
        if let Some(j) = &self.joined {
            return err(tonic::Code::FailedPrecondition, format!("join_world: already joined world {}: LeaveWorld first", echo(&j.world)));
        }
        let Some(spec) = self.worlds.get(&r.world_name) else { return no_world(&r.world_name) };
        let s = match seed(&r.settings) {
            Ok(s) => s.or_else(|| self.pending_seeds.remove(&r.world_name)),
            Err(m) => return invalid(m),
        };
        let (specs, action_bounds) = specs_of(spec);
        let n = action_bounds.len();
        self.joined = Some(Joined {
            world: r.world_name,
            specs: specs.clone(),
            action_bounds,
            env_observations: spec.observations.len(),
            starting: true,
            seed: s,
            actions: vec![0.0; n],
        });
        A::JoinWorld(pb::JoinWorldResponse { specs: Some(specs) })
    }

    fn reset(&mut self, r: pb::ResetRequest) -> A {
        let Some(j) = &mut self.joined else {
            return err(tonic::Code::FailedPrecondition, "reset: no world joined: JoinWorld first".into());
        };
        match seed(&r.settings) {
            Ok(s) => {
                j.starting = true;
                j.seed = s;
                A::Reset(pb::ResetResponse { specs: Some(j.specs.clone()) })
            }
            Err(m) => invalid(m),
        }
    }

    fn reset_world(&mut self, r: pb::ResetWorldRequest) -> A {
        if !self.worlds.contains_key(&r.world_name) {
            return no_world(&r.world_name);
        }
        let s = match seed(&r.settings) {
            Ok(s) => s,
            Err(m) => return invalid(m),
        };
        match &mut self.joined {
            Some(j) if j.world == r.world_name => {
                j.starting = true;
                j.seed = s;
            }
            _ => {
                if let Some(s) = s {
                    self.pending_seeds.insert(r.world_name, s);
                }
            }
        }
        A::ResetWorld(pb::ResetWorldResponse {})
    }

    fn destroy_world(&mut self, r: pb::DestroyWorldRequest) -> A {
        if !self.worlds.contains_key(&r.world_name) {
            return no_world(&r.world_name);
        }
        if self.joined.as_ref().is_some_and(|j| j.world == r.world_name) {
            return err(tonic::Code::FailedPrecondition, format!("world_name = {}: joined: LeaveWorld first", echo(&r.world_name)));
        }
        self.worlds.remove(&r.world_name);
        self.pending_seeds.remove(&r.world_name);
        match self.svc.close(lg::CloseRequest { handle: r.world_name }, &self.caller) {
            Ok(_) => A::DestroyWorld(pb::DestroyWorldResponse {}),
            Err(e) => gym(e),
        }
    }

    async fn step(&mut self, r: pb::StepRequest) -> A {
        let Some(j) = &mut self.joined else {
            return err(tonic::Code::FailedPrecondition, "step: no world joined: JoinWorld first".into());
        };
        let total = j.env_observations as u64 + 2;
        if let Some(bad) = r.requested_observations.iter().find(|&&u| u == 0 || u > total) {
            return invalid(format!("requested_observations: uid {bad} is not an observation; allowed uids 1 to {total}"));
        }
        let (obs, reward, state, baseline) = if j.starting {
            // The first step of a sequence starts it; its actions are ignored.
            let req = lg::ResetRequest { handle: j.world.clone(), seed: j.seed.take(), ..Default::default() };
            match self.svc.reset(req, &self.caller).await {
                Ok(r) => {
                    j.starting = false;
                    let baseline = r.info.map(|i| i.baseline_action).unwrap_or_default();
                    (r.observations, 0.0, EnvironmentStateType::Running, baseline)
                }
                Err(e) => return gym(e),
            }
        } else {
            let mut actions = j.actions.clone();
            for (uid, t) in &r.actions {
                let Some(&(lo, hi)) = (*uid as usize).checked_sub(1).and_then(|i| j.action_bounds.get(i)) else {
                    return invalid(format!("actions: uid {uid} is not an action; allowed uids 1 to {}", j.action_bounds.len()));
                };
                let name = &j.specs.actions[uid].name;
                match scalar_action(&format!("actions[uid {uid}] ({name})"), t, lo, hi) {
                    Ok(v) => actions[*uid as usize - 1] = v,
                    Err(m) => return invalid(m),
                }
            }
            match self
                .svc
                .step(lg::StepRequest { handle: j.world.clone(), actions: actions.clone(), ..Default::default() }, &self.caller)
                .await
            {
                Ok(s) => {
                    j.actions = actions;
                    let (terminated, truncated) = (s.terminated.first() == Some(&true), s.truncated.first() == Some(&true));
                    j.starting = terminated || truncated;
                    let state = if terminated {
                        EnvironmentStateType::Terminated
                    } else if truncated {
                        EnvironmentStateType::Interrupted
                    } else {
                        EnvironmentStateType::Running
                    };
                    let baseline = s.info.map(|i| i.baseline_action).unwrap_or_default();
                    (s.observations, s.rewards.first().copied().unwrap_or(0.0), state, baseline)
                }
                Err(e) => return gym(e),
            }
        };
        let m = j.env_observations as u64;
        let mut observations: HashMap<u64, Tensor> = HashMap::new();
        for &uid in &r.requested_observations {
            let t = match uid {
                u if u <= m => scalar(obs[u as usize - 1]),
                u if u == m + 1 => scalar(reward),
                _ => floats(baseline.clone(), vec![baseline.len() as i32]),
            };
            observations.insert(uid, t);
        }
        A::Step(pb::StepResponse { state: state as i32, observations })
    }

    async fn answer(&mut self, req: pb::EnvironmentRequest) -> A {
        match req.payload {
            Some(Q::CreateWorld(r)) => self.create_world(r).await,
            Some(Q::JoinWorld(r)) => self.join_world(r),
            Some(Q::Step(r)) => self.step(r).await,
            Some(Q::Reset(r)) => self.reset(r),
            Some(Q::ResetWorld(r)) => self.reset_world(r),
            Some(Q::LeaveWorld(_)) => {
                self.joined = None;
                A::LeaveWorld(pb::LeaveWorldResponse {})
            }
            Some(Q::DestroyWorld(r)) => self.destroy_world(r),
            Some(Q::Extension(_)) => err(tonic::Code::Unimplemented, "extension: this server has no extensions".into()),
            None => {
                invalid("payload: one of create_world, join_world, step, reset, reset_world, leave_world, destroy_world is required".into())
            }
        }
    }
}

impl crate::stream::StreamHandler for Process {
    type Req = pb::EnvironmentRequest;
    type Resp = pb::EnvironmentResponse;
    const NAME: &'static str = "process";

    async fn one(&mut self, req: pb::EnvironmentRequest) -> pb::EnvironmentResponse {
        pb::EnvironmentResponse { payload: Some(self.answer(req).await) }
    }

    fn end(self) {
        for world in self.worlds.keys() {
            self.svc.discard(world);
        }
    }
}

#[tonic::async_trait]
impl pb::environment_server::Environment for DmEnvRpc {
    type ProcessStream = std::pin::Pin<Box<dyn tokio_stream::Stream<Item = Result<pb::EnvironmentResponse, Status>> + Send>>;

    async fn process(&self, r: Request<Streaming<pb::EnvironmentRequest>>) -> Result<Response<Self::ProcessStream>, Status> {
        self.svc.admit()?;
        let caller = caller_of(&r);
        let principal = caller.principal.clone();
        let handler = Process { svc: self.svc.clone(), caller, worlds: HashMap::new(), pending_seeds: HashMap::new(), joined: None };
        let (state, grace) = self.svc.stream_context();
        Ok(Response::new(Box::pin(crate::stream::serve(handler, r.into_inner(), state, grace, principal))))
    }
}
