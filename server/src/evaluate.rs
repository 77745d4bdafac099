//! Evaluate: a built-in policy on many seeds, server-side. The request is checked
//! up front (machine, pile, policy, every parameter by the controllers' own
//! validation), admitted by cost, then run in small chunks on the compute pool, each
//! under a slot of its own (so batch work waits at most a chunk behind it), streaming
//! as it goes and stopping when the client goes away, stops reading for the idle
//! timeout, or the server drains.

use std::collections::VecDeque;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use loader_gym_controllers::{Alc, alc_preset, policies_for};
use loader_gym_episode::{EpisodeOptions, StudySetup, run_batch};
use loader_gym_plant::{MACHINE_PRESETS, PILE_PRESETS, PlantConfig};
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::Status;

use crate::convert::{episode, policy_with_overrides};
use crate::gym::{GymError, echo};
use crate::limits::Limits;
use crate::pb;
use crate::principal::Principal;
use crate::state::ServerState;

/// The plant, policy and options an Evaluate request asks for.
pub fn plan(
    r: &pb::EvaluateRequest,
) -> Result<(Arc<loader_gym_plant::PlantParams>, loader_gym_controllers::AlcParams, EpisodeOptions), GymError> {
    let Some(setup) = StudySetup::named(&r.machine) else {
        return Err(GymError::invalid("machine", format!("machine = {}: allowed {}", echo(&r.machine), MACHINE_PRESETS.join(", "))));
    };
    let pile = if r.pile.is_empty() { setup.pile } else { r.pile.as_str() };
    if !PILE_PRESETS.contains(&pile) {
        return Err(GymError::invalid("pile", format!("pile = {}: allowed {}", echo(&r.pile), PILE_PRESETS.join(", "))));
    }
    let plant = PlantConfig { machine: Some(r.machine.clone()), pile: Some(pile.to_string()), ..Default::default() }
        .into_params()
        .map_err(|e| GymError::invalid_request(crate::gym::cut(&e.to_string(), 600)))?;
    let preset = alc_preset(&plant.machine, &r.policy).ok_or_else(|| {
        GymError::invalid(
            "policy",
            format!("policy = {}: allowed {} for {}", echo(&r.policy), policies_for(&plant.machine).join(", "), r.machine),
        )
    })?;
    let policy = policy_with_overrides(preset, &r.params)?;
    // The machine-specific checks too (poses within the cylinders' strokes).
    policy.validate_for("", &plant.machine).map_err(|e| GymError::param("params", &e))?;
    if r.episodes == 0 || r.episodes > 100_000 {
        return Err(GymError::invalid("episodes", format!("episodes = {}: allowed 1 to 100000", r.episodes)));
    }
    let mut plant = plant;
    plant.initial.lip_to_toe_m = setup.lip_to_toe_m;
    let revision = crate::gym::revision("revision", r.revision)?;
    let overrides = r.overrides.clone().map(crate::gym::Overrides::from).unwrap_or_default();
    if let Some(env_only) = overrides.first_env_knob() {
        let field = format!("overrides.{env_only}");
        return Err(GymError::invalid(
            &field,
            format!("{field}: an env knob; allowed here only free_air_steps, pressure_solve, physics_step_s"),
        ));
    }
    let knobs = overrides.apply("overrides", revision.knobs_for(&r.machine, plant.pile_model))?;
    crate::gym::apply_plant_knobs(&mut plant, "overrides", &knobs)?;
    let opts = EpisodeOptions {
        control_period_s: policy.control_period_s,
        time_limit_s: setup.episode_time_limit_s,
        record_trace: r.include_traces,
        randomisation: None,
    };
    Ok((Arc::new(plant), policy, opts))
}

/// Admits an Evaluate (at most `max_evaluates` running, `max_evaluate_episodes` in
/// flight) and starts it on the compute pool; the stream of its episodes.
pub async fn start(
    state: &Arc<ServerState>,
    limits: &Limits,
    r: pb::EvaluateRequest,
    principal: Principal,
) -> Result<ReceiverStream<Result<pb::EvaluateEpisode, Status>>, Status> {
    let (params, policy, opts) = plan(&r)?;
    // Admission: concurrent Evaluates and their episodes in all.
    let running = state.evaluates.fetch_add(1, Ordering::SeqCst);
    state.count_stream(&principal, false, 1);
    let guard = EvaluateGuard { state: state.clone(), episodes: r.episodes as u64, principal };
    let booked = state.evaluate_episodes.fetch_add(r.episodes as u64, Ordering::SeqCst);
    if running >= limits.max_evaluates {
        return Err(Status::resource_exhausted(format!(
            "{running} Evaluate calls are running and the server allows {} at once",
            limits.max_evaluates
        )));
    }
    if booked + r.episodes as u64 > limits.max_evaluate_episodes {
        return Err(Status::resource_exhausted(format!(
            "episodes = {}: {booked} episodes of other Evaluate calls are in flight and the server allows {} in all",
            r.episodes, limits.max_evaluate_episodes
        )));
    }
    let (tx, rx) = mpsc::channel(256);
    let work = Chunks { state: state.clone(), chunk: EPISODES_PER_CHUNK, stall: limits.idle_timeout };
    let alc = Alc::new(policy);
    let seeds: Vec<u64> = (0..r.episodes as u64).map(|i| r.seed.wrapping_add(i)).collect();
    tokio::spawn(async move {
        let _guard = guard;
        let run = move |chunk: &[u64]| run_batch(&params, &alc, chunk, 1, &opts).iter().map(|e| episode(&e.metrics, &e.trace)).collect();
        work.stream(tx, seeds, Arc::new(run)).await;
    });
    Ok(ReceiverStream::new(rx))
}

/// Episodes one compute slot runs before it is handed back [-]: a few tens of
/// milliseconds of reduced-pile digs, so that batch work queued for a slot waits no
/// longer than that behind an Evaluate.
const EPISODES_PER_CHUNK: usize = 4;

/// How an Evaluate's seeds are run: in chunks, each on the compute pool under a slot
/// of its own taken from the same queue as every other env work, within the slots
/// Evaluates may hold (`ServerState::background_slot`: all but one while other env
/// work is about), at most one per compute slot at once, their episodes streamed in
/// seed order.
struct Chunks {
    state: Arc<ServerState>,
    chunk: usize,
    /// A client that reads nothing for this long has its Evaluate cancelled.
    stall: Duration,
}

impl Chunks {
    /// Runs `seeds` through `run` and streams the episodes to `tx`. Between chunks it
    /// stops if the client went away, or the server drains (then with UNAVAILABLE);
    /// a panic in `run` ends the stream with INTERNAL, never with OK and episodes
    /// missing. No slot is held while a chunk's episodes wait for the client to
    /// read; after `stall` of waiting the Evaluate is cancelled.
    async fn stream<F>(self, tx: mpsc::Sender<Result<pb::EvaluateEpisode, Status>>, seeds: Vec<u64>, run: Arc<F>)
    where
        F: Fn(&[u64]) -> Vec<pb::EvaluateEpisode> + Send + Sync + 'static,
    {
        let mut parts = seeds.chunks(self.chunk.max(1)).map(<[u64]>::to_vec);
        let mut running: VecDeque<tokio::task::JoinHandle<Option<Vec<pb::EvaluateEpisode>>>> = VecDeque::new();
        loop {
            while running.len() < self.state.compute_slots {
                if tx.is_closed() {
                    return;
                }
                if self.state.draining() {
                    let _ = tx.try_send(Err(Status::unavailable("the server is shutting down: Evaluate cancelled")));
                    return;
                }
                let Some(part) = parts.next() else { break };
                let Some(permit) = self.state.background_slot().await else {
                    let _ = tx.try_send(Err(Status::unavailable("the server is shutting down: Evaluate cancelled")));
                    return;
                };
                let (run, nice) = (run.clone(), self.state.compute_nice);
                running.push_back(tokio::task::spawn_blocking(move || {
                    let _permit = permit;
                    crate::priority::lower_this_thread(nice);
                    catch_unwind(AssertUnwindSafe(|| run(&part))).ok()
                }));
            }
            let Some(front) = running.pop_front() else { return };
            let Ok(Some(episodes)) = front.await else {
                let _ = tx.try_send(Err(Status::internal("an evaluation worker failed internally; the remaining episodes were not run")));
                return;
            };
            for e in episodes {
                match tokio::time::timeout(self.stall, tx.send(Ok(e))).await {
                    Ok(Ok(())) => {}
                    Ok(Err(_)) => return, // The client went away.
                    Err(_) => {
                        tracing::warn!(stall_s = self.stall.as_secs_f64(), "Evaluate cancelled: its client read nothing");
                        return;
                    }
                }
            }
        }
    }
}

/// Books a running Evaluate and its episodes; released when the work ends.
struct EvaluateGuard {
    state: Arc<ServerState>,
    episodes: u64,
    principal: Principal,
}

impl Drop for EvaluateGuard {
    fn drop(&mut self) {
        self.state.evaluates.fetch_sub(1, Ordering::SeqCst);
        self.state.count_stream(&self.principal, false, -1);
        self.state.evaluate_episodes.fetch_sub(self.episodes, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::sync::watch;

    fn chunks(slots: usize, stall: Duration) -> (Chunks, Arc<ServerState>, watch::Sender<bool>) {
        let (dtx, drx) = watch::channel(false);
        let state = Arc::new(ServerState::new(drx.clone(), slots));
        (Chunks { state: state.clone(), chunk: 4, stall }, state, dtx)
    }

    fn seeds_of(part: &[u64]) -> Vec<pb::EvaluateEpisode> {
        part.iter().map(|&seed| pb::EvaluateEpisode { seed, ..Default::default() }).collect()
    }

    async fn collect(panic_at: Option<u64>, drain: bool) -> Vec<Result<u64, tonic::Code>> {
        let (work, _, dtx) = chunks(1, Duration::from_secs(10));
        let (tx, mut rx) = mpsc::channel(64);
        let run = move |part: &[u64]| {
            if panic_at.is_some_and(|p| part.contains(&p)) {
                panic!("injected");
            }
            if drain {
                let _ = dtx.send(true);
            }
            seeds_of(part)
        };
        tokio::spawn(work.stream(tx, (0..12).collect(), Arc::new(run)));
        let mut out = Vec::new();
        while let Some(x) = rx.recv().await {
            out.push(x.map(|e| e.seed).map_err(|s| s.code()));
        }
        out
    }

    #[tokio::test]
    async fn a_panicking_evaluate_worker_ends_the_stream_with_internal_and_a_drain_with_unavailable() {
        assert_eq!(collect(None, false).await, (0..12).map(Ok).collect::<Vec<_>>());
        assert_eq!(collect(Some(5), false).await, vec![Ok(0), Ok(1), Ok(2), Ok(3), Err(tonic::Code::Internal)]);
        assert_eq!(collect(None, true).await, vec![Ok(0), Ok(1), Ok(2), Ok(3), Err(tonic::Code::Unavailable)]);
    }

    #[tokio::test]
    async fn an_unread_evaluate_holds_no_slot_and_is_cancelled_after_its_stall_limit() {
        let (work, state, _dtx) = chunks(2, Duration::from_millis(300));
        let (tx, rx) = mpsc::channel(2);
        let ran = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let counted = ran.clone();
        let run = move |part: &[u64]| {
            counted.fetch_add(part.len(), Ordering::SeqCst);
            seeds_of(part)
        };
        let task = tokio::spawn(work.stream(tx, (0..1000).collect(), Arc::new(run)));
        // The client reads nothing: the channel fills, the chunks in flight finish.
        tokio::time::sleep(Duration::from_millis(100)).await;
        assert_eq!(state.compute.available_permits(), 2, "a stalled Evaluate holds a compute slot");
        let before = ran.load(Ordering::SeqCst);
        assert!(before <= 16, "it ran on while nobody read: {before} episodes");
        tokio::time::timeout(Duration::from_secs(5), task).await.expect("the stalled Evaluate was not cancelled").unwrap();
        assert_eq!(ran.load(Ordering::SeqCst), before, "no more work after the stall");
        drop(rx);
    }

    #[tokio::test]
    async fn chunks_take_their_slots_from_the_same_queue_as_other_work() {
        // One slot, held by other work: the Evaluate waits for it, then streams.
        let (work, state, _dtx) = chunks(1, Duration::from_secs(10));
        let held = state.compute.clone().acquire_owned().await.unwrap();
        let (tx, mut rx) = mpsc::channel(64);
        tokio::spawn(work.stream(tx, (0..8).collect(), Arc::new(seeds_of)));
        assert!(tokio::time::timeout(Duration::from_millis(100), rx.recv()).await.is_err(), "ran without a slot");
        drop(held);
        let mut got = Vec::new();
        while let Some(Ok(e)) = rx.recv().await {
            got.push(e.seed);
        }
        assert_eq!(got, (0..8).collect::<Vec<_>>());
    }
}
