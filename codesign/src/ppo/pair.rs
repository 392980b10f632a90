//! A second thread for a whole optimisation phase: it computes one half of every minibatch
//! while the caller computes the other.
//!
//! Why not `rayon::join` per minibatch: a phase is hundreds of minibatches of a few hundred
//! microseconds with a short sequential step between them (adding the halves, clipping, Adam).
//! Rayon's idle worker falls asleep within that gap, so every join paid a futex wake-up: a third
//! of a two-environment Catch run was spent in the kernel's scheduler (BENCHMARKS.md, "Training
//! throughput"). Here both threads wait by spinning for a moment (longer than that gap) before
//! they park, so on an idle machine neither falls asleep between minibatches, and on a busy one
//! neither holds a core for long. (Spinning and then yielding was tried: beside a compilation
//! every yield gave the core away for a whole time slice, and a 6 s run took 64 s.)
//!
//! The work is a function of the job alone, so what the helper returns is what the caller would
//! have computed itself: with one thread ([`Pair::new`]'s `threads < 2`) the job runs inline at
//! [`Pair::finish`], and the results are the same bits either way.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::{Scope, ScopedJoinHandle, Thread};
use std::time::{Duration, Instant};

/// The slots the two threads hand a job and its result through.
struct Shared<J, O> {
    job: Mutex<Option<J>>,
    out: Mutex<Option<O>>,
    posted: AtomicBool,
    done: AtomicBool,
    stop: AtomicBool,
}

/// How long a waiting thread spins before it parks: longer than the sequential step between two
/// minibatches on an idle machine, short enough not to hold a core someone else needs.
const SPIN: Duration = Duration::from_micros(100);

/// Waits until `ready()`: spins for [`SPIN`], then parks (woken by the other thread's
/// `unpark`, or every millisecond to look at `abort()`).
fn wait_until(ready: impl Fn() -> bool, abort: impl Fn() -> bool) {
    let start = Instant::now();
    let mut spins = 0u32;
    while !ready() {
        if abort() {
            return;
        }
        spins = spins.wrapping_add(1);
        if !spins.is_multiple_of(64) || start.elapsed() < SPIN {
            std::hint::spin_loop();
        } else {
            std::thread::park_timeout(Duration::from_millis(1));
        }
    }
}

/// One job at a time handed to a helper thread (or run inline).
pub struct Pair<'scope, 'env, J, O, W> {
    shared: &'env Shared<J, O>,
    helper: Option<ScopedJoinHandle<'scope, ()>>,
    work: &'env W,
    inline: Option<J>,
}

/// The state [`Pair`] borrows; made by the caller so that it outlives the scope's threads.
pub struct Slots<J, O>(Shared<J, O>);

impl<J, O> Default for Slots<J, O> {
    fn default() -> Self {
        Slots(Shared {
            job: Mutex::new(None),
            out: Mutex::new(None),
            posted: AtomicBool::new(false),
            done: AtomicBool::new(false),
            stop: AtomicBool::new(false),
        })
    }
}

impl<'scope, 'env, J, O, W> Pair<'scope, 'env, J, O, W>
where
    J: Send + 'env,
    O: Send + 'env,
    W: Fn(J) -> O + Sync + 'env,
{
    /// A pair on `scope`: with `threads >= 2` a helper thread runs `work` on every job
    /// [`Self::start`] hands it; otherwise jobs run inline in [`Self::finish`].
    pub fn new(
        scope: &'scope Scope<'scope, 'env>,
        slots: &'env Slots<J, O>,
        work: &'env W,
        threads: usize,
    ) -> Self {
        let shared = &slots.0;
        let caller: Thread = std::thread::current();
        let helper = (threads >= 2).then(|| {
            scope.spawn(move || {
                loop {
                    wait_until(
                        || shared.posted.load(Ordering::Acquire),
                        || shared.stop.load(Ordering::Acquire),
                    );
                    if shared.stop.load(Ordering::Acquire) {
                        return;
                    }
                    shared.posted.store(false, Ordering::Relaxed);
                    let job = shared.job.lock().expect("job slot").take();
                    let out = work(job.expect("a posted job"));
                    *shared.out.lock().expect("result slot") = Some(out);
                    shared.done.store(true, Ordering::Release);
                    caller.unpark();
                }
            })
        });
        Pair {
            shared,
            helper,
            work,
            inline: None,
        }
    }

    /// Hands `job` over; [`Self::finish`] returns its result. One job at a time.
    pub fn start(&mut self, job: J) {
        match &self.helper {
            Some(helper) => {
                *self.shared.job.lock().expect("job slot") = Some(job);
                self.shared.posted.store(true, Ordering::Release);
                helper.thread().unpark();
            }
            None => self.inline = Some(job),
        }
    }

    /// The result of the job last started.
    ///
    /// # Panics
    /// If no job was started, or the helper thread panicked (its panic is re-raised when the
    /// scope ends).
    pub fn finish(&mut self) -> O {
        let Some(helper) = &self.helper else {
            let job = self.inline.take().expect("a job was started");
            return (self.work)(job);
        };
        wait_until(
            || self.shared.done.load(Ordering::Acquire),
            || helper.is_finished(),
        );
        assert!(
            self.shared.done.load(Ordering::Acquire),
            "the minibatch helper thread stopped"
        );
        self.shared.done.store(false, Ordering::Relaxed);
        self.shared
            .out
            .lock()
            .expect("result slot")
            .take()
            .expect("a finished job's result")
    }
}

impl<J, O, W> Drop for Pair<'_, '_, J, O, W> {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(helper) = &self.helper {
            helper.thread().unpark();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(threads: usize) -> Vec<u64> {
        let slots = Slots::default();
        let base = 7u64;
        let work = |j: u64| j.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ base;
        std::thread::scope(|s| {
            let mut pair = Pair::new(s, &slots, &work, threads);
            (0..1000u64)
                .map(|j| {
                    pair.start(j);
                    let mine = j * 3;
                    pair.finish() ^ mine
                })
                .collect()
        })
    }

    #[test]
    fn a_helper_gives_what_running_inline_gives() {
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one[5], (5u64.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 7) ^ 15);
    }

    #[test]
    #[should_panic]
    fn a_panicking_helper_does_not_hang_the_caller() {
        let slots = Slots::default();
        let work = |j: u32| -> u32 {
            assert!(j < 3, "job {j}");
            j
        };
        std::thread::scope(|s| {
            let mut pair = Pair::new(s, &slots, &work, 2);
            for j in 0..10 {
                pair.start(j);
                pair.finish();
            }
        });
    }
}
