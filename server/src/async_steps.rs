//! Asynchronous steps on a Session stream, in EnvPool's manner: `send` starts
//! stepping some envs of a handle and is answered at once; `recv` waits until
//! `batch_size` of the envs sent are stepped and answers with them, in the order they
//! finished, so that a learner's inference on one part of its envs overlaps the
//! server's stepping of another.
//!
//! Each send is a task of its own, queued on the handle's lock behind earlier calls,
//! so sends on one handle step in the order sent; its result waits in this stream's
//! queue until a recv takes it. An env sent and not received cannot be sent again,
//! and a synchronous step or reset of the handle on this stream is refused until
//! every env sent is received. A failed send (bad actions, an env not reset) is
//! reported by the recv that reaches it, and its envs are free again.

use std::collections::{HashMap, VecDeque};
use std::future::Future;

use tokio::task::JoinHandle;

use crate::gym::{BatchStep, GymError, echo, select_envs};
use crate::packed;
use crate::pb;
use crate::principal::Caller;

/// What the asynchronous steps need of the service: admission, a handle's size, and
/// a step of some of its envs (the service's own, with its locks and compute pool).
pub(crate) trait Stepper: Clone + Send + Sync + 'static {
    /// Refuses new work while the server shuts down.
    fn admit(&self) -> Result<(), GymError>;
    /// Envs in a handle the caller owns.
    fn envs(&self, handle: &str, caller: &Caller) -> impl Future<Output = Result<usize, GymError>> + Send;
    /// Steps the envs `ids` of a handle.
    fn step(
        &self,
        handle: &str,
        caller: &Caller,
        ids: Vec<u32>,
        actions: Vec<f32>,
    ) -> impl Future<Output = Result<BatchStep, GymError>> + Send;
}

/// A send stepping on its own task.
type Stepping = JoinHandle<Result<BatchStep, GymError>>;

/// The envs of every handle sent on one stream and not yet received.
#[derive(Default)]
pub(crate) struct AsyncSteps {
    handles: HashMap<String, Queue>,
}

/// One handle's sends in flight, in the order sent, and results not yet received.
struct Queue {
    /// Envs in the handle.
    envs: usize,
    /// Which envs are sent and not yet received.
    in_flight: Vec<bool>,
    /// The sends still stepping (or stepped and not yet collected), oldest first.
    pending: VecDeque<(Vec<u32>, Stepping)>,
    /// Stepped envs not yet received, oldest first.
    ready: BatchStep,
}

impl Queue {
    /// Envs sent and not yet received.
    fn count(&self) -> usize {
        self.in_flight.iter().filter(|&&f| f).count()
    }
}

impl AsyncSteps {
    /// Refuses a synchronous `what` on a handle with envs in flight on this stream.
    pub fn idle(&self, handle: &str, what: &str) -> Result<(), GymError> {
        match self.handles.get(handle) {
            Some(q) if q.count() > 0 => Err(GymError::FailedPrecondition(format!(
                "{what}: handle = {} has {} envs sent and not yet received on this stream: recv them first",
                echo(handle),
                q.count()
            ))),
            _ => Ok(()),
        }
    }

    /// Forgets a closed handle (its sends still running finish on their own).
    pub fn forget(&mut self, handle: &str) {
        self.handles.remove(handle);
    }

    /// Starts stepping the envs of `r` (all when it names none).
    pub async fn send(&mut self, svc: &impl Stepper, r: pb::SendRequest, caller: &Caller) -> Result<pb::SendResponse, GymError> {
        svc.admit()?;
        let actions = packed::actions("actions", r.actions, &r.actions_packed)?;
        if !self.handles.contains_key(&r.handle) {
            // The handle's size, once (its owner is checked here too).
            let envs = svc.envs(&r.handle, caller).await?;
            let q = Queue { envs, in_flight: vec![false; envs], pending: VecDeque::new(), ready: BatchStep::default() };
            self.handles.insert(r.handle.clone(), q);
        }
        let q = self.handles.get_mut(&r.handle).expect("inserted above");
        let ids: Vec<u32> = select_envs(q.envs, &r.env_ids)?.into_iter().map(|i| i as u32).collect();
        if let Some((k, &id)) = ids.iter().enumerate().find(|(_, id)| q.in_flight[**id as usize]) {
            return Err(GymError::FailedPrecondition(format!(
                "env_ids[{k}] = {id}: env {id} is sent and not yet received; recv it before sending it again"
            )));
        }
        for &id in &ids {
            q.in_flight[id as usize] = true;
        }
        let (svc, caller, handle, sent) = (svc.clone(), caller.clone(), r.handle.clone(), ids.clone());
        let task = tokio::spawn(async move { svc.step(&handle, &caller, sent, actions).await });
        q.pending.push_back((ids, task));
        Ok(pb::SendResponse { in_flight: q.count() as u32 })
    }

    /// Starts `r.send` if it has one, then waits for `batch_size` envs sent on this
    /// stream and answers with them.
    pub async fn recv(&mut self, svc: &impl Stepper, r: pb::RecvRequest, caller: &Caller) -> Result<pb::StepResponse, RecvError> {
        if let Some(send) = r.send {
            self.send(svc, send, caller).await?;
        }
        let Some(q) = self.handles.get_mut(&r.handle).filter(|q| q.count() > 0) else {
            return Err(GymError::FailedPrecondition(format!(
                "recv: handle = {} has no envs sent and not yet received on this stream: send first",
                echo(&r.handle)
            ))
            .into());
        };
        let in_flight = q.count();
        let k = if r.batch_size == 0 { in_flight } else { r.batch_size as usize };
        if k > in_flight {
            return Err(GymError::invalid(
                "batch_size",
                format!(
                    "batch_size = {}: allowed 1 to {in_flight} (the envs sent and not yet received), or 0 for all of them",
                    r.batch_size
                ),
            )
            .into());
        }
        while q.ready.len() < k {
            let (ids, task) = q.pending.pop_front().expect("envs in flight are pending or ready");
            let result = task.await.unwrap_or_else(|e| Err(GymError::Internal(format!("env work failed internally: {e}"))));
            match result {
                Ok(step) => q.ready.append(step),
                Err(e) => {
                    for &id in &ids {
                        q.in_flight[id as usize] = false;
                    }
                    return Err(RecvError { error: prefixed(e, &ids), failed_send: ids });
                }
            }
        }
        let out = q.ready.take_front(k);
        for &id in &out.env_ids {
            q.in_flight[id as usize] = false;
        }
        let resp = pb::StepResponse::from(out);
        Ok(if r.packed { packed::pack_step(resp) } else { resp })
    }
}

/// A recv's error: its own, or that of the earlier send it reached, whose envs
/// (`failed_send`) are free again.
#[derive(Debug)]
pub struct RecvError {
    pub error: GymError,
    pub failed_send: Vec<u32>,
}

impl From<GymError> for RecvError {
    fn from(error: GymError) -> Self {
        RecvError { error, failed_send: Vec::new() }
    }
}

/// A failed send's error, saying which envs it was for.
fn prefixed(e: GymError, ids: &[u32]) -> GymError {
    let shown: Vec<String> = ids.iter().take(8).map(|i| i.to_string()).collect();
    let more = if ids.len() > 8 { format!(", ... ({} envs)", ids.len()) } else { String::new() };
    let which = format!("the send of envs [{}{more}] failed", shown.join(", "));
    match e {
        GymError::InvalidArgument { field, message } => GymError::InvalidArgument { field, message: format!("{message} ({which})") },
        GymError::FailedPrecondition(m) => GymError::FailedPrecondition(format!("{which}: {m}")),
        GymError::NotFound(m) => GymError::NotFound(format!("{which}: {m}")),
        other => other,
    }
}
