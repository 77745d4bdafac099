//! Live env batches by handle, with limits and idle expiry.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::gym::{EnvBatch, GymError};

/// Server limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Envs alive at once, over all handles.
    pub max_envs: usize,
    /// Envs per handle.
    pub max_batch: usize,
    /// Largest gRPC message [bytes].
    pub max_message_bytes: usize,
    /// A handle unused this long is freed.
    pub idle_timeout: Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { max_envs: 4096, max_batch: 1024, max_message_bytes: 64 << 20, idle_timeout: Duration::from_secs(600) }
    }
}

struct Entry {
    batch: Arc<Mutex<EnvBatch>>,
    envs: usize,
    last_used: Instant,
}

/// The handles.
pub struct Registry {
    limits: Limits,
    inner: Mutex<(u64, HashMap<u64, Entry>)>,
}

impl Registry {
    /// An empty registry.
    pub fn new(limits: Limits) -> Self {
        Registry { limits, inner: Mutex::new((0, HashMap::new())) }
    }

    /// The limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// Envs alive now.
    pub fn live_envs(&self) -> usize {
        self.inner.lock().expect("registry lock").1.values().map(|e| e.envs).sum()
    }

    /// Adds a batch; refuses it if a limit would be exceeded.
    pub fn insert(&self, make: impl FnOnce() -> EnvBatch, envs: usize) -> Result<(u64, Arc<Mutex<EnvBatch>>), GymError> {
        if envs == 0 || envs > self.limits.max_batch {
            let msg = format!("num_envs = {envs}: allowed 1 to {} per handle", self.limits.max_batch);
            return Err(if envs == 0 { GymError::InvalidArgument(msg) } else { GymError::ResourceExhausted(msg) });
        }
        let mut g = self.inner.lock().expect("registry lock");
        let live: usize = g.1.values().map(|e| e.envs).sum();
        if live + envs > self.limits.max_envs {
            return Err(GymError::ResourceExhausted(format!(
                "num_envs = {envs}: {live} envs are alive and the server allows {} in all (close handles first)",
                self.limits.max_envs
            )));
        }
        g.0 += 1;
        let handle = g.0;
        let batch = Arc::new(Mutex::new(make()));
        g.1.insert(handle, Entry { batch: batch.clone(), envs, last_used: Instant::now() });
        Ok((handle, batch))
    }

    /// The batch of a handle, marking it used.
    pub fn get(&self, handle: u64) -> Result<Arc<Mutex<EnvBatch>>, GymError> {
        let mut g = self.inner.lock().expect("registry lock");
        match g.1.get_mut(&handle) {
            Some(e) => {
                e.last_used = Instant::now();
                Ok(e.batch.clone())
            }
            None => {
                Err(GymError::NotFound(format!("handle = {handle}: no such env batch (never created, closed, or expired after idling)")))
            }
        }
    }

    /// Frees a handle; true if it existed.
    pub fn remove(&self, handle: u64) -> bool {
        self.inner.lock().expect("registry lock").1.remove(&handle).is_some()
    }

    /// Frees every handle idle longer than the timeout; returns how many.
    pub fn expire_idle(&self) -> usize {
        let mut g = self.inner.lock().expect("registry lock");
        let before = g.1.len();
        let timeout = self.limits.idle_timeout;
        g.1.retain(|_, e| e.last_used.elapsed() < timeout);
        before - g.1.len()
    }
}
