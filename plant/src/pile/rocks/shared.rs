//! Piles built once per process and shared by every plant that digs one: the rock
//! pile's pours and the multiscale pile's builds, keyed by the debug form of what
//! they are built from (distinct spec types give distinct keys). Each is built by
//! whichever thread asks first; the others wait for it.

use std::any::Any;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// One cache entry.
type Slot = Arc<OnceLock<Arc<dyn Any + Send + Sync>>>;

/// The shared value for `key`, built by `build` on first use.
pub(crate) fn shared<T: Send + Sync + 'static>(key: String, build: impl FnOnce() -> T) -> Arc<T> {
    static CACHE: OnceLock<Mutex<HashMap<String, Slot>>> = OnceLock::new();
    let cell = {
        let mut map = CACHE.get_or_init(Default::default).lock().unwrap_or_else(|e| e.into_inner());
        map.entry(key).or_default().clone()
    };
    let value = cell.get_or_init(|| Arc::new(build()) as Arc<dyn Any + Send + Sync>).clone();
    value.downcast::<T>().expect("one spec type per key")
}
