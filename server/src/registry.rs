//! Live env batches by handle. A handle is 128 random bits (hex), bound to the
//! principal that created it; others get NOT_FOUND, as for a handle that does not
//! exist. Creation reserves its envs and memory under the lock and builds them
//! outside it, so a slow build holds up nobody. Handles expire when idle, or a grace
//! period after the connection that last used them closed (a crashed or frozen
//! client), unless their principal comes back for them on another connection.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};

use std::time::Instant;
use tokio::sync::Mutex as AsyncMutex;

use crate::gym::{EnvBatch, GymError};
use crate::limits::Limits;
use crate::principal::{Caller, ConnId, Principal};

struct Entry {
    batch: Arc<AsyncMutex<EnvBatch>>,
    envs: usize,
    bytes: u64,
    owner: Principal,
    /// The connection that used the handle last.
    conn: Option<ConnId>,
    last_used: Instant,
    /// When the last connection to use it closed.
    orphaned_at: Option<Instant>,
}

#[derive(Default)]
struct Inner {
    handles: HashMap<String, Entry>,
    /// Envs and bytes reserved by creations in progress, in all and by principal.
    reserved_envs: usize,
    reserved_bytes: u64,
    reserved_by: HashMap<Principal, usize>,
}

impl Inner {
    fn envs(&self) -> usize {
        self.handles.values().map(|e| e.envs).sum::<usize>() + self.reserved_envs
    }
    fn bytes(&self) -> u64 {
        self.handles.values().map(|e| e.bytes).sum::<u64>() + self.reserved_bytes
    }
    /// Principals other than `p` that hold or are reserving envs.
    fn others_than(&self, p: &Principal) -> usize {
        let mut others: Vec<&Principal> =
            self.handles.values().map(|e| &e.owner).chain(self.reserved_by.keys()).filter(|o| *o != p).collect();
        others.sort();
        others.dedup();
        others.len()
    }
    fn envs_of(&self, p: &Principal) -> usize {
        self.handles.values().filter(|e| &e.owner == p).map(|e| e.envs).sum::<usize>() + self.reserved_by.get(p).copied().unwrap_or(0)
    }
}

/// The handles.
pub struct Registry {
    limits: Limits,
    inner: Mutex<Inner>,
}

/// Envs and memory held for a creation in progress; released unless inserted.
pub struct Reservation<'a> {
    registry: &'a Registry,
    owner: Principal,
    envs: usize,
    bytes: u64,
    taken: bool,
}

impl Drop for Reservation<'_> {
    fn drop(&mut self) {
        if !self.taken {
            self.registry.release(&self.owner, self.envs, self.bytes);
        }
    }
}

/// Live counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Load {
    /// Envs alive (and reserved).
    pub envs: usize,
    /// Handles.
    pub handles: usize,
    /// Estimated bytes of the envs alive (and reserved).
    pub bytes: u64,
}

fn new_handle() -> String {
    let mut b = [0u8; 16];
    // The OS's generator; without one the server cannot hand out safe handles.
    getrandom::fill(&mut b).expect("the operating system's random number generator");
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn not_found(handle: &str) -> GymError {
    GymError::NotFound(format!(
        "handle = {}: no such env batch (never created, closed, expired, or another client's)",
        crate::gym::echo(handle)
    ))
}

impl Registry {
    /// An empty registry.
    pub fn new(limits: Limits) -> Self {
        Registry { limits, inner: Mutex::new(Inner::default()) }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic while holding this lock cannot leave the map half-changed (every
        // change is one insert or remove), so a poisoned lock is still consistent.
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// Live counts now.
    pub fn load(&self) -> Load {
        let g = self.lock();
        Load { envs: g.envs(), handles: g.handles.len(), bytes: g.bytes() }
    }

    /// Live counts of what `owner` holds now.
    pub fn load_of(&self, owner: &Principal) -> Load {
        let g = self.lock();
        let mine = g.handles.values().filter(|e| &e.owner == owner);
        Load { envs: g.envs_of(owner), handles: mine.clone().count(), bytes: mine.map(|e| e.bytes).sum() }
    }

    /// Holds `envs` envs of `bytes_per_env` each for `owner`, or says which limit
    /// refuses them.
    pub fn reserve(&self, owner: &Principal, envs: usize, bytes_per_env: u64) -> Result<Reservation<'_>, GymError> {
        let l = &self.limits;
        if envs == 0 || envs > l.max_batch {
            let msg = format!("num_envs = {envs}: allowed 1 to {} per handle", l.max_batch);
            return Err(if envs == 0 { GymError::invalid("num_envs", msg) } else { GymError::ResourceExhausted(msg) });
        }
        let bytes = envs as u64 * bytes_per_env;
        let mut g = self.lock();
        let live = g.envs();
        if live + envs > l.max_envs {
            return Err(GymError::ResourceExhausted(format!(
                "num_envs = {envs}: {live} envs are alive and the server allows {} in all (close handles first)",
                l.max_envs
            )));
        }
        let mine = g.envs_of(owner);
        if mine + envs > l.max_envs_per_client {
            return Err(GymError::ResourceExhausted(format!(
                "num_envs = {envs}: this client holds {mine} envs and may hold {} (close handles first)",
                l.max_envs_per_client
            )));
        }
        // With other principals about, a share that leaves room for one more: no one
        // takes what the next principal to come would need.
        let others = g.others_than(owner);
        if others > 0 {
            let share = l.max_envs / (others + 2);
            if mine + envs > share {
                return Err(GymError::ResourceExhausted(format!(
                    "num_envs = {envs}: this client holds {mine} envs and, beside {others} other client(s), may hold {share} \
                     (the server's {} envs shared so that one more client finds room)",
                    l.max_envs
                )));
            }
        }
        let used = g.bytes();
        if used + bytes > l.memory_budget_bytes {
            return Err(GymError::ResourceExhausted(format!(
                "num_envs = {envs}: {envs} envs of this kind take about {} MB; {} MB of the server's {} MB memory budget are in use",
                bytes >> 20,
                used >> 20,
                l.memory_budget_bytes >> 20
            )));
        }
        g.reserved_envs += envs;
        g.reserved_bytes += bytes;
        *g.reserved_by.entry(owner.clone()).or_default() += envs;
        Ok(Reservation { registry: self, owner: owner.clone(), envs, bytes, taken: false })
    }

    fn release(&self, owner: &Principal, envs: usize, bytes: u64) {
        let mut g = self.lock();
        g.reserved_envs -= envs;
        g.reserved_bytes -= bytes;
        if let Some(n) = g.reserved_by.get_mut(owner) {
            *n -= envs;
            if *n == 0 {
                g.reserved_by.remove(owner);
            }
        }
    }

    /// Turns a reservation into a live handle; returns the handle.
    pub fn insert(&self, mut r: Reservation<'_>, batch: EnvBatch, caller: &Caller) -> String {
        r.taken = true;
        let handle = new_handle();
        let mut g = self.lock();
        g.reserved_envs -= r.envs;
        g.reserved_bytes -= r.bytes;
        if let Some(n) = g.reserved_by.get_mut(&r.owner) {
            *n -= r.envs;
            if *n == 0 {
                g.reserved_by.remove(&r.owner);
            }
        }
        let entry = Entry {
            batch: Arc::new(AsyncMutex::new(batch)),
            envs: r.envs,
            bytes: r.bytes,
            owner: r.owner.clone(),
            conn: caller.conn.clone(),
            last_used: Instant::now(),
            orphaned_at: None,
        };
        g.handles.insert(handle.clone(), entry);
        handle
    }

    /// The batch of a handle the caller owns, marking it used on the caller's connection.
    pub fn get(&self, handle: &str, caller: &Caller) -> Result<Arc<AsyncMutex<EnvBatch>>, GymError> {
        let mut g = self.lock();
        match g.handles.get_mut(handle) {
            Some(e) if e.owner == caller.principal => {
                e.last_used = Instant::now();
                if caller.conn.is_some() {
                    e.conn = caller.conn.clone();
                }
                e.orphaned_at = None;
                Ok(e.batch.clone())
            }
            _ => Err(not_found(handle)),
        }
    }

    /// Frees a handle the caller owns; NOT_FOUND otherwise.
    pub fn remove(&self, handle: &str, caller: &Caller) -> Result<(), GymError> {
        let mut g = self.lock();
        let entry = match g.handles.get(handle) {
            Some(e) if e.owner == caller.principal => g.handles.remove(handle),
            _ => return Err(not_found(handle)),
        };
        // A rock pile's worlds take a while to free: not under the lock.
        drop(g);
        drop(entry);
        Ok(())
    }

    /// Frees a handle whoever owns it (a failed env, the end of its session).
    pub fn discard(&self, handle: &str) -> bool {
        let entry = self.lock().handles.remove(handle);
        entry.is_some()
    }

    /// A connection closed: the handles it used last start their grace period.
    pub fn connection_closed(&self, conn: &ConnId) {
        let now = Instant::now();
        for e in self.lock().handles.values_mut() {
            if e.conn.as_ref() == Some(conn) {
                e.orphaned_at = Some(now);
            }
        }
    }

    /// Frees every handle idle longer than the timeout or orphaned longer than the
    /// grace period; returns how many.
    pub fn expire(&self) -> usize {
        let (idle, grace) = (self.limits.idle_timeout, self.limits.orphan_grace);
        let mut g = self.lock();
        let gone: Vec<String> = g
            .handles
            .iter()
            .filter(|(_, e)| e.last_used.elapsed() >= idle || e.orphaned_at.is_some_and(|t| t.elapsed() >= grace))
            .map(|(h, _)| h.clone())
            .collect();
        let freed: Vec<Entry> = gone.iter().filter_map(|h| g.handles.remove(h)).collect();
        drop(g);
        freed.len()
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;
    use crate::gym::{GymConfig, GymConfigInput};

    fn batch() -> EnvBatch {
        let cfg = GymConfig::from_input(GymConfigInput { machine: "st14".into(), ..Default::default() }).unwrap();
        EnvBatch::new(Arc::new(cfg), 1)
    }

    fn caller(who: &str, conn: &str) -> Caller {
        Caller { principal: Principal(who.into()), conn: Some(ConnId(conn.into())) }
    }

    #[test]
    fn handles_are_unguessable_and_their_owners_alone_find_them() {
        let r = Registry::new(Limits::default());
        let (a, b) = (caller("a", "1"), caller("b", "2"));
        let h1 = r.insert(r.reserve(&a.principal, 1, 1).unwrap(), batch(), &a);
        let h2 = r.insert(r.reserve(&a.principal, 1, 1).unwrap(), batch(), &a);
        assert_eq!(h1.len(), 32);
        assert!(h1.chars().all(|c| c.is_ascii_hexdigit()) && h1 != h2);
        assert!(r.get(&h1, &a).is_ok());
        let e = r.get(&h1, &b).err().unwrap();
        assert!(matches!(e, GymError::NotFound(_)), "{e:?}");
        assert!(matches!(r.remove(&h1, &b), Err(GymError::NotFound(_))));
        assert!(r.remove(&h1, &a).is_ok());
    }

    #[test]
    fn quotas_budget_and_reservations_are_enforced_and_released() {
        let limits = Limits { max_envs: 10, max_envs_per_client: 6, memory_budget_bytes: 1000, ..Limits::default() };
        let r = Registry::new(limits);
        let (a, b) = (Principal("a".into()), Principal("b".into()));
        let held = r.reserve(&a, 6, 10).unwrap();
        assert!(matches!(r.reserve(&a, 1, 10), Err(GymError::ResourceExhausted(m)) if m.contains("may hold 6")));
        assert!(matches!(r.reserve(&b, 5, 10), Err(GymError::ResourceExhausted(m)) if m.contains("allows 10")));
        // Beside a, b's share leaves room for a third: 10 / 3 = 3.
        assert!(matches!(r.reserve(&b, 4, 10), Err(GymError::ResourceExhausted(m)) if m.contains("may hold 3")));
        assert!(matches!(r.reserve(&b, 3, 400), Err(GymError::ResourceExhausted(m)) if m.contains("memory budget")));
        drop(held);
        assert_eq!(r.load(), Load::default(), "a dropped reservation is released");
        assert!(r.reserve(&b, 4, 10).is_ok());
    }

    #[test]
    fn a_closed_connections_handles_go_after_the_grace_unless_reclaimed() {
        let r = Registry::new(Limits { orphan_grace: Duration::from_millis(50), ..Limits::default() });
        let (a1, a2) = (caller("a", "1"), caller("a", "2"));
        let kept = r.insert(r.reserve(&a1.principal, 1, 1).unwrap(), batch(), &a1);
        let lost = r.insert(r.reserve(&a1.principal, 1, 1).unwrap(), batch(), &a1);
        r.connection_closed(&ConnId("1".into()));
        assert_eq!(r.expire(), 0, "within the grace");
        r.get(&kept, &a2).unwrap();
        std::thread::sleep(Duration::from_millis(80));
        assert_eq!(r.expire(), 1);
        assert!(r.get(&kept, &a2).is_ok() && r.get(&lost, &a2).is_err());
    }
}
