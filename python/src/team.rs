//! The threads that step a VectorSimulation's worlds: the calling thread and `helpers` threads
//! kept for the simulation's life. A step of a small world (planar2: about 2 µs) is far shorter
//! than waking a sleeping thread on this kind of machine (tens of µs, measured as a fixed
//! ~60 µs per rayon call for 64 planar2 worlds), so after each step a helper spins for
//! [`SPIN`] waiting for the next one before it sleeps, and the calling thread steps its own
//! share instead of waiting for the pool: in a stepping loop no thread is woken from sleep.

use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a helper waits for the next step, spinning, before it sleeps.
pub const SPIN: Duration = Duration::from_micros(300);

/// A job: call `f(i)` for every i in `start..end`. `f` is the caller's closure, whose borrows
/// outlive the job because the caller waits for it (see [`Team::run`]).
#[derive(Clone, Copy)]
struct Job {
    f: *const (dyn Fn(usize) + Sync),
    start: usize,
    end: usize,
}

struct Shared {
    /// Bumped by the caller for each job.
    posted: AtomicUsize,
    /// Set to `posted` by the helper once it has done that job.
    done: AtomicUsize,
    job: UnsafeCell<Option<Job>>,
    sleep: Mutex<()>,
    wake: Condvar,
    stop: AtomicBool,
}

// Safety: `job` is written by the caller only while the helper is idle (before `posted` is
// bumped, after `done` caught up) and read by the helper only between those two points; the
// closure it points to is `Sync`.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

struct Helper {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

/// The calling thread plus `helpers` threads.
pub struct Team {
    helpers: Vec<Helper>,
}

fn helper_loop(shared: Arc<Shared>) {
    let mut seen = 0;
    loop {
        let spin_from = Instant::now();
        loop {
            if shared.stop.load(Ordering::Acquire) {
                return;
            }
            if shared.posted.load(Ordering::Acquire) != seen {
                break;
            }
            if spin_from.elapsed() < SPIN {
                std::hint::spin_loop();
                continue;
            }
            let mut guard = shared.sleep.lock().unwrap_or_else(|p| p.into_inner());
            while shared.posted.load(Ordering::Acquire) == seen
                && !shared.stop.load(Ordering::Acquire)
            {
                guard = shared.wake.wait(guard).unwrap_or_else(|p| p.into_inner());
            }
        }
        seen = shared.posted.load(Ordering::Acquire);
        // Safety: see `Shared`; the caller keeps the closure alive until `done == seen`.
        if let Some(job) = unsafe { *shared.job.get() } {
            let f = unsafe { &*job.f };
            for i in job.start..job.end {
                f(i);
            }
        }
        shared.done.store(seen, Ordering::Release);
    }
}

impl Team {
    pub fn new(helpers: usize) -> std::io::Result<Team> {
        let mut out = Vec::with_capacity(helpers);
        for k in 0..helpers {
            let shared = Arc::new(Shared {
                posted: AtomicUsize::new(0),
                done: AtomicUsize::new(0),
                job: UnsafeCell::new(None),
                sleep: Mutex::new(()),
                wake: Condvar::new(),
                stop: AtomicBool::new(false),
            });
            let s = shared.clone();
            let thread = std::thread::Builder::new()
                .name(format!("armlab-vector-{k}"))
                .spawn(move || helper_loop(s))?;
            out.push(Helper {
                shared,
                thread: Some(thread),
            });
        }
        Ok(Team { helpers: out })
    }

    /// Threads in all, the caller's included.
    pub fn threads(&self) -> usize {
        self.helpers.len() + 1
    }

    /// Calls `f(i)` for every i in 0..n, each exactly once, split in contiguous shares over the
    /// threads; returns when all are done. `f` must not panic (the callers catch unwinding).
    pub fn run(&self, n: usize, f: &(dyn Fn(usize) + Sync)) {
        let threads = self.threads().min(n.max(1));
        let share = n.div_ceil(threads);
        // Safety: the pointer's lifetime is erased for the helpers; this function does not
        // return before every helper has finished with it.
        let erased: *const (dyn Fn(usize) + Sync) = unsafe {
            std::mem::transmute::<&(dyn Fn(usize) + Sync), &'static (dyn Fn(usize) + Sync)>(f)
        };
        let mut posted = Vec::with_capacity(threads);
        for (k, h) in self.helpers.iter().enumerate().take(threads - 1) {
            let start = (k + 1) * share;
            let end = ((k + 2) * share).min(n);
            // Safety: the helper is idle (its previous job is done, see below).
            unsafe {
                *h.shared.job.get() = Some(Job {
                    f: erased,
                    start: start.min(n),
                    end,
                })
            };
            let e = h.shared.posted.fetch_add(1, Ordering::AcqRel) + 1;
            // Taking the lock orders this with a helper about to sleep: it re-checks `posted`
            // under the lock, so the wake-up cannot be lost.
            drop(h.shared.sleep.lock().unwrap_or_else(|p| p.into_inner()));
            h.shared.wake.notify_one();
            posted.push((h, e));
        }
        for i in 0..share.min(n) {
            f(i);
        }
        for (h, e) in posted {
            let mut spins = 0u32;
            while h.shared.done.load(Ordering::Acquire) != e {
                spins += 1;
                if spins < 10_000 {
                    std::hint::spin_loop();
                } else {
                    std::thread::yield_now();
                }
            }
            // Safety: the helper is done with the job.
            unsafe { *h.shared.job.get() = None };
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        for h in &self.helpers {
            h.shared.stop.store(true, Ordering::Release);
            drop(h.shared.sleep.lock().unwrap_or_else(|p| p.into_inner()));
            h.shared.wake.notify_one();
        }
        for h in &mut self.helpers {
            if let Some(t) = h.thread.take() {
                let _ = t.join();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_index_once_whatever_the_split() {
        for helpers in 0..3 {
            let team = Team::new(helpers).unwrap();
            for n in [0, 1, 2, 3, 7, 64] {
                for _ in 0..50 {
                    let hits: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
                    team.run(n, &|i| {
                        hits[i].fetch_add(1, Ordering::Relaxed);
                    });
                    assert!(hits.iter().all(|h| h.load(Ordering::Relaxed) == 1));
                }
            }
        }
    }
}
