//! What the server shares between calls: the drain signal, the live counts of
//! Sessions and Evaluates (in all and by principal), the compute slots; and
//! `compute`, which runs env work
//! inline when light, else on the blocking pool within the slots, at the compute
//! threads' niceness, a panic becoming INTERNAL.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tokio::sync::{OwnedSemaphorePermit, Semaphore, watch};

use crate::gym::GymError;
use crate::principal::Principal;

/// A principal's open Sessions (dm_env_rpc streams included) and running Evaluates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Streams {
    /// Sessions open.
    pub sessions: usize,
    /// Evaluates running.
    pub evaluates: usize,
}

/// What the server shares between calls: the drain signal and the live counts.
pub struct ServerState {
    pub(crate) draining: watch::Receiver<bool>,
    pub(crate) sessions: AtomicUsize,
    pub(crate) evaluates: AtomicUsize,
    pub(crate) evaluate_episodes: AtomicU64,
    streams_by: Mutex<HashMap<Principal, Streams>>,
    /// Evaluate chunks computing now.
    background: AtomicUsize,
    /// When env work other than an Evaluate's last asked for a slot [ms since `started`].
    last_interactive_ms: AtomicU64,
    started: Instant,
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
            streams_by: Mutex::new(HashMap::new()),
            background: AtomicUsize::new(0),
            last_interactive_ms: AtomicU64::new(0),
            started: Instant::now(),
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

    /// Counts a stream of `principal` opening (`by` 1) or ending (`by` -1): a Session
    /// when `session`, else an Evaluate.
    pub(crate) fn count_stream(&self, principal: &Principal, session: bool, by: isize) {
        let mut g = self.streams_by.lock().unwrap_or_else(|p| p.into_inner());
        let s = g.entry(principal.clone()).or_default();
        let n = if session { &mut s.sessions } else { &mut s.evaluates };
        *n = n.saturating_add_signed(by);
        if *s == Streams::default() {
            g.remove(principal);
        }
    }

    /// The Sessions and Evaluates `principal` has open now.
    pub fn streams_of(&self, principal: &Principal) -> Streams {
        self.streams_by.lock().unwrap_or_else(|p| p.into_inner()).get(principal).copied().unwrap_or_default()
    }

    /// Notes that env work other than an Evaluate's asks for a slot now.
    fn interactive_now(&self) {
        self.last_interactive_ms.store(self.started.elapsed().as_millis() as u64 + 1, Ordering::SeqCst);
    }

    /// Compute slots Evaluate chunks may hold in all now: every slot while no other
    /// env work has asked for one in the last `INTERACTIVE_WINDOW`, else all but one
    /// (at least one), so batch work always finds a slot free of Evaluates.
    fn background_cap(&self) -> usize {
        let last = self.last_interactive_ms.load(Ordering::SeqCst);
        let recent = last > 0 && self.started.elapsed().as_millis() as u64 + 1 - last < INTERACTIVE_WINDOW.as_millis() as u64;
        if recent { self.compute_slots.saturating_sub(1).max(1) } else { self.compute_slots }
    }

    /// A compute slot for one Evaluate chunk, within `background_cap`; released with
    /// the returned guard.
    pub(crate) async fn background_slot(self: &Arc<Self>) -> Option<BackgroundSlot> {
        loop {
            let running = self.background.load(Ordering::SeqCst);
            if running < self.background_cap()
                && self.background.compare_exchange(running, running + 1, Ordering::SeqCst, Ordering::SeqCst).is_ok()
            {
                break;
            }
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
        // Counted from here on (the guard gives the count back if the wait is dropped).
        let mut held = BackgroundSlot { state: self.clone(), _permit: None };
        held._permit = Some(self.compute.clone().acquire_owned().await.ok()?);
        Some(held)
    }

    /// Whether the server is shutting down.
    pub fn draining(&self) -> bool {
        *self.draining.borrow()
    }
}

/// How recently other env work must have asked for a slot for Evaluates to leave
/// one free.
const INTERACTIVE_WINDOW: Duration = Duration::from_millis(250);

/// An Evaluate chunk's compute slot, counted among the background ones.
pub(crate) struct BackgroundSlot {
    state: Arc<ServerState>,
    _permit: Option<OwnedSemaphorePermit>,
}

impl Drop for BackgroundSlot {
    fn drop(&mut self) {
        self.state.background.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Runs env work: inline when light, else on the blocking pool within the compute
/// slots; a panic becomes INTERNAL.
pub async fn compute<T: Send + 'static>(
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
    state.interactive_now();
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

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn evaluates_leave_a_slot_free_while_other_env_work_is_about() {
        let (_tx, rx) = watch::channel(false);
        let state = Arc::new(ServerState::new(rx, 2));
        assert_eq!(state.background_cap(), 2, "alone, Evaluates may use every slot");
        let a = state.background_slot().await.unwrap();
        let _b = state.background_slot().await.unwrap();
        assert_eq!(state.compute.available_permits(), 0);
        drop(a);
        state.interactive_now();
        assert_eq!(state.background_cap(), 1);
        // With one chunk running and batch work about, a second must wait.
        assert!(tokio::time::timeout(Duration::from_millis(100), state.background_slot()).await.is_err());
        assert_eq!(state.compute.available_permits(), 1, "the free slot is the batch work's");
        tokio::time::sleep(INTERACTIVE_WINDOW + Duration::from_millis(50)).await;
        assert_eq!(state.background_cap(), 2, "once the batch work is gone, every slot again");
        assert!(tokio::time::timeout(Duration::from_millis(100), state.background_slot()).await.is_ok());
    }
}
