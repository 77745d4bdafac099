//! What the server shares between calls: the drain signal, the live counts of
//! Sessions and Evaluates, the compute slots; and `compute`, which runs env work
//! inline when light, else on a blocking thread or the env step pool within the
//! slots, at the compute threads' niceness, a panic becoming INTERNAL.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use tokio::sync::{Semaphore, watch};

use crate::gym::GymError;

/// What the server shares between calls: the drain signal and the live counts.
pub struct ServerState {
    pub(crate) draining: watch::Receiver<bool>,
    pub(crate) sessions: AtomicUsize,
    pub(crate) evaluates: AtomicUsize,
    pub(crate) evaluate_episodes: AtomicU64,
    pub(crate) compute: Arc<Semaphore>,
    pub(crate) compute_slots: usize,
    pub(crate) compute_nice: i32,
    connections: std::sync::OnceLock<Arc<AtomicUsize>>,
    pub(crate) requires_token: bool,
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

    /// Whether the server is shutting down.
    pub fn draining(&self) -> bool {
        *self.draining.borrow()
    }
}

/// Where env work runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// On the calling async worker: small, bounded work (a reduced-pile step of a
    /// few envs takes microseconds).
    Inline,
    /// On a blocking thread within the compute slots: heavy work that runs on one
    /// thread (creating many envs, one rock-pile env).
    Blocking,
    /// Handed to the env step pool within the compute slots: heavy work whose envs
    /// the pool steps in parallel. The pool's worker runs the whole call (and the
    /// response's conversion), so no blocking thread stands between the async
    /// worker and the pool: two thread wake-ups fewer a call than `Blocking`.
    Pool,
}

/// Runs env work where `place` says, heavy work within the compute slots and at the
/// compute threads' niceness; a panic becomes INTERNAL.
pub async fn compute<T: Send + 'static>(
    state: &ServerState,
    place: Place,
    f: impl FnOnce() -> Result<T, GymError> + Send + 'static,
) -> Result<T, GymError> {
    let guarded = |f: Box<dyn FnOnce() -> Result<T, GymError> + Send>| {
        catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| Err(GymError::Internal("env work failed internally".into())))
    };
    if place == Place::Inline {
        return guarded(Box::new(f));
    }
    let permit = state.compute.clone().acquire_owned().await.map_err(|_| GymError::Unavailable("the server is shutting down".into()))?;
    let nice = state.compute_nice;
    let lost = |e: &dyn std::fmt::Display| Err(GymError::Internal(format!("env work failed internally: {e}")));
    if place == Place::Pool {
        let (tx, rx) = tokio::sync::oneshot::channel();
        crate::gym::pool::spawn(move || {
            crate::priority::lower_this_thread(nice);
            let result = guarded(Box::new(f));
            // The slot is free before the answer arrives, as on a blocking thread.
            drop(permit);
            // The caller may have gone (its call cancelled); the work is done anyway.
            let _ = tx.send(result);
        });
        return rx.await.unwrap_or_else(|e| lost(&e));
    }
    tokio::task::spawn_blocking(move || {
        let _permit = permit;
        crate::priority::lower_this_thread(nice);
        guarded(Box::new(f))
    })
    .await
    .unwrap_or_else(|e| lost(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state() -> ServerState {
        let (_tx, rx) = watch::channel(false);
        ServerState::new(rx, 2)
    }

    fn thread_name() -> Result<String, GymError> {
        Ok(std::thread::current().name().unwrap_or("").to_string())
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 1)]
    async fn each_place_runs_its_work_where_it_says() {
        let s = state();
        let here = std::thread::current().name().unwrap_or("").to_string();
        assert_eq!(compute(&s, Place::Inline, thread_name).await.unwrap(), here);
        let blocking = compute(&s, Place::Blocking, thread_name).await.unwrap();
        assert!(blocking != here && !blocking.starts_with("env-step-"), "{blocking}");
        let pooled = compute(&s, Place::Pool, thread_name).await.unwrap();
        assert!(pooled.starts_with("env-step-"), "{pooled}");
        // Heavy work holds a compute slot while it runs, and gives it back.
        assert_eq!(s.compute.available_permits(), 2);
        let held = compute(&s, Place::Pool, {
            let sem = s.compute.clone();
            move || Ok(sem.available_permits())
        })
        .await
        .unwrap();
        assert_eq!(held, 1);
        assert_eq!(s.compute.available_permits(), 2);
    }

    #[tokio::test]
    async fn a_panic_on_the_pool_is_internal_and_the_pool_goes_on() {
        let s = state();
        let err = compute::<()>(&s, Place::Pool, || panic!("injected")).await.unwrap_err();
        assert!(matches!(err, GymError::Internal(_)), "{err:?}");
        assert_eq!(compute(&s, Place::Pool, || Ok(7)).await.unwrap(), 7);
    }
}
