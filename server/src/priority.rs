//! Env work runs at a lower CPU priority than the threads that answer calls, so a
//! core busy with one client's resets or Evaluate still answers another client's
//! light call at once: the kernel lets a woken async worker preempt a niced compute
//! thread. Threads the compute threads start (an Evaluate's workers) inherit the
//! niceness; the env step pool's workers take it from the thread that hands them a
//! batch (`gym::pool`). Linux only; elsewhere a no-op.

use std::cell::Cell;

thread_local! {
    static NICE: Cell<Option<i32>> = const { Cell::new(None) };
}

/// The niceness `lower_this_thread` set on this thread (0 when it set none).
pub fn this_thread_nice() -> i32 {
    NICE.with(|n| n.get()).unwrap_or(0)
}

/// Sets this thread's niceness to `nice` (0 = unchanged, up to 19 = lowest), once
/// per thread; a thread cannot raise its priority back, so a later smaller value is
/// ignored.
pub fn lower_this_thread(nice: i32) {
    if nice <= 0 || NICE.with(|n| n.get()).is_some_and(|n| n >= nice) {
        return;
    }
    #[cfg(target_os = "linux")]
    {
        // SAFETY: gettid and setpriority take plain integers and touch no memory.
        let ok = unsafe {
            let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
            libc::setpriority(libc::PRIO_PROCESS, tid, nice) == 0
        };
        if !ok {
            tracing::debug!(nice, "could not lower the compute thread's priority");
        }
    }
    NICE.with(|n| n.set(Some(nice)));
}
