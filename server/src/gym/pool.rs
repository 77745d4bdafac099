//! The env step pool: one worker thread per core, kept for the life of the process
//! and shared by every batch in it, that steps a large batch's envs in parallel.
//! Each env is a job that whichever worker is free takes next, so a batch whose envs
//! cost unevenly (a reset or a weighing takes a millisecond, most steps
//! microseconds) keeps every core busy to its end; results come back in the batch's
//! order. Jobs queue first in, first out across batches and no worker waits inside a
//! batch (a waiting worker would take up another client's queued batch). A batch
//! handed over while the pool is busy steps on its caller's thread instead, so the
//! operating system shares the cores between the two. A pool rather than threads
//! spawned per step: on 2-core virtual machines a woken thread lands on its waker's
//! core for milliseconds. A worker takes the niceness of the thread that hands it a
//! batch (lowering only). Measurements, and what was tried and not kept:
//! `docs/perf/2026-12-env-step-pool.md`.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::priority;

/// The process's step pool, built on first use with one worker per core.
fn pool() -> &'static rayon::ThreadPool {
    static POOL: OnceLock<rayon::ThreadPool> = OnceLock::new();
    POOL.get_or_init(|| {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        rayon::ThreadPoolBuilder::new()
            .num_threads(cores)
            .thread_name(|i| format!("env-step-{i}"))
            .build()
            .expect("the env step pool's threads start")
    })
}

/// Worker threads in the pool (one per core).
pub fn workers() -> usize {
    pool().current_num_threads()
}

/// Items handed to the pool and not yet finished, over every batch in the process.
static OUTSTANDING: AtomicUsize = AtomicUsize::new(0);

/// Counts an item finished when dropped, a panicking one too.
struct Finished;

impl Drop for Finished {
    fn drop(&mut self) {
        OUTSTANDING.fetch_sub(1, Ordering::Release);
    }
}

/// `f` applied to every item, the results in the items' order: on the pool's
/// workers when the pool is free, else on the calling thread. A batch handed to a
/// busy pool would queue behind every item handed over before it (a 32-env step
/// waited 79-108 ms behind another client's 256-env resets); stepping it here
/// instead, the operating system shares the cores between it and the pool's workers.
pub fn map_each<T: Send, R: Send>(items: &mut [T], f: impl Fn(&mut T) -> R + Sync) -> Vec<R> {
    if OUTSTANDING.load(Ordering::Acquire) > 0 {
        return items.iter_mut().map(f).collect();
    }
    on_pool(items, f)
}

/// `f` applied to every item on the pool's workers, one item at a time, the
/// results in the items' order. Each item is a job of its own, queued first in,
/// first out behind the jobs of batches handed over before; the calling thread
/// waits (it steps nothing itself, so it competes with no worker for a core). A
/// worker never waits inside a batch, so it never takes up another batch's jobs
/// while holding this one's: a batch finishes after its own items and at most the
/// items already running, whatever else is queued. A panic in `f` is raised again
/// on the calling thread, once the other items are done.
fn on_pool<T: Send, R: Send>(items: &mut [T], f: impl Fn(&mut T) -> R + Sync) -> Vec<R> {
    let nice = priority::this_thread_nice();
    let mut out: Vec<Option<R>> = std::iter::repeat_with(|| None).take(items.len()).collect();
    let f = &f;
    OUTSTANDING.fetch_add(items.len(), Ordering::AcqRel);
    pool().in_place_scope(|scope| {
        for (item, slot) in items.iter_mut().zip(out.iter_mut()) {
            scope.spawn(move |_| {
                let _finished = Finished;
                priority::lower_this_thread(nice);
                *slot = Some(f(item));
            });
        }
    });
    out.into_iter().map(|r| r.expect("every item ran: a panic would have been raised")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_the_items_order_each_item_once() {
        let mut items: Vec<(usize, u32)> = (0..300).map(|i| (i, 0)).collect();
        let out = on_pool(&mut items, |(i, seen)| {
            *seen += 1;
            // Uneven costs, so workers finish items out of order.
            let mut x = 0u64;
            for k in 0..(*i % 7) * 2_000 {
                x = std::hint::black_box(x.wrapping_add(k as u64));
            }
            *i * 3
        });
        assert_eq!(out, (0..300).map(|i| i * 3).collect::<Vec<_>>());
        assert!(items.iter().all(|&(_, seen)| seen == 1), "every item stepped exactly once");
    }

    #[test]
    fn a_batch_never_waits_for_a_job_handed_over_after_it() {
        use std::sync::Arc;
        use std::sync::atomic::{AtomicBool, Ordering};
        use std::sync::mpsc;
        use std::time::Duration;
        // A batch of short items, then, once it runs, another batch whose one item
        // blocks until the first batch has answered. If a worker holding the first
        // batch took up the second's item while it waited, the first could answer
        // only when that item gave up (here after 2 s): 20 rounds catch that.
        for round in 0..20 {
            let started = Arc::new(AtomicBool::new(false));
            let (done_tx, done_rx) = mpsc::channel::<()>();
            let first = {
                let started = started.clone();
                std::thread::spawn(move || {
                    let mut items = [0u64; 8];
                    on_pool(&mut items, |x| {
                        started.store(true, Ordering::SeqCst);
                        let t = std::time::Instant::now();
                        while t.elapsed() < Duration::from_millis(1) {
                            *x = std::hint::black_box(*x + 1);
                        }
                    });
                    // The second batch has given up if it timed out.
                    let _ = done_tx.send(());
                })
            };
            while !started.load(Ordering::SeqCst) {
                std::thread::yield_now();
            }
            let second = std::thread::spawn(move || on_pool(&mut [done_rx], |rx| rx.recv_timeout(Duration::from_secs(2)).is_ok()));
            first.join().expect("the first batch");
            assert_eq!(second.join().expect("the second batch"), vec![true], "round {round}: the first batch waited behind the second");
        }
    }

    #[test]
    fn a_batch_handed_over_while_the_pool_is_busy_steps_on_the_calling_thread() {
        use std::sync::mpsc;
        let (started_tx, started_rx) = mpsc::channel::<()>();
        let (release_tx, release_rx) = mpsc::channel::<()>();
        // Another batch holds a worker until released.
        let busy = std::thread::spawn(move || {
            on_pool(&mut [(started_tx, release_rx)], |(started, release)| {
                started.send(()).unwrap();
                release.recv().unwrap();
            })
        });
        started_rx.recv().unwrap();
        let here = std::thread::current().id();
        let mut items = [0u32; 40];
        let ran_on = map_each(&mut items, |x| {
            *x += 1;
            std::thread::current().id()
        });
        assert!(ran_on.iter().all(|&t| t == here), "a batch behind a busy pool steps on its caller's thread");
        assert!(items.iter().all(|&x| x == 1));
        release_tx.send(()).unwrap();
        busy.join().unwrap();
        // Free again (once the other tests' batches are done): the pool steps.
        let mut items = [(); 64];
        let on_workers = (0..2000).any(|_| {
            std::thread::sleep(std::time::Duration::from_millis(1));
            map_each(&mut items, |_| std::thread::current().name().unwrap_or("").starts_with("env-step-")).into_iter().all(|w| w)
        });
        assert!(on_workers, "a free pool steps the batch on its workers");
    }

    #[test]
    fn a_panic_reaches_the_caller_and_the_pool_still_works() {
        let mut items = vec![1, 2, 3, 4];
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            on_pool(&mut items, |x| {
                if *x == 3 {
                    panic!("injected");
                }
                *x
            })
        }));
        assert!(caught.is_err());
        assert_eq!(on_pool(&mut items, |x| *x + 1), vec![2, 3, 4, 5]);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn workers_take_the_callers_niceness() {
        let niceness = std::thread::spawn(|| {
            // The pool built first, from a thread at the usual niceness, so its
            // workers cannot have inherited the niceness set next.
            assert!(workers() >= 1);
            priority::lower_this_thread(1);
            let mut items = vec![(); 64];
            on_pool(&mut items, |_| {
                // SAFETY: gettid and getpriority take plain integers and touch no memory.
                unsafe {
                    let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
                    libc::getpriority(libc::PRIO_PROCESS, tid)
                }
            })
        })
        .join()
        .unwrap();
        assert!(niceness.iter().all(|&n| n >= 1), "worker niceness {niceness:?}, the caller's was 1");
    }
}
