//! Evaluate: a built-in policy on many seeds, server-side. The request is checked
//! up front (machine, pile, policy, every parameter by the controllers' own
//! validation), admitted by cost, then run in chunks on the compute pool, streaming
//! as it goes and stopping when the client goes away or the server drains.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::Ordering;

use loader_gym_controllers::{Alc, alc_preset, policies_for};
use loader_gym_episode::{EpisodeOptions, StudySetup, run_batch};
use loader_gym_plant::{MACHINE_PRESETS, PILE_PRESETS, PlantConfig};
use tokio::sync::{mpsc, watch};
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
    let threads = state.compute_slots;
    let nice = state.compute_nice;
    let draining = state.draining.clone();
    let permit = state.compute.clone().acquire_owned().await.map_err(|_| Status::unavailable("the server is shutting down"))?;
    tokio::task::spawn_blocking(move || {
        let (_guard, _permit) = (guard, permit);
        crate::priority::lower_this_thread(nice);
        let alc = Alc::new(policy);
        let seeds: Vec<u64> = (0..r.episodes as u64).map(|i| r.seed.wrapping_add(i)).collect();
        stream_chunks(&tx, &seeds, threads * 8, &draining, |chunk| {
            run_batch(&params, &alc, chunk, threads, &opts).iter().map(|e| episode(&e.metrics, &e.trace)).collect()
        });
    });
    Ok(ReceiverStream::new(rx))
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
}
