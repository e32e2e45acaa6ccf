//! In-order look-ahead: jobs prepared in parallel, ahead of a sequential stage that takes
//! their results one at a time in order. At most `window` jobs are in flight (prepared or
//! being prepared, and the one the stage holds), and their bytes stay within a budget; the
//! stage's own job is admitted whatever its size. A result is handed on as soon as it and
//! every earlier one are taken, so there is no barrier between groups of jobs.

use std::any::Any;
use std::collections::VecDeque;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};

/// Where one job is.
enum Slot<J, T> {
    /// Not planned yet.
    Unplanned,
    /// Planned; waiting for a thread.
    Queued(J),
    /// Being prepared.
    Running,
    /// Prepared; waiting for the stage.
    Done(T),
    /// Its preparation panicked (the panic goes on to the stage's thread).
    Panicked(Box<dyn Any + Send>),
    /// Handed to the stage.
    Taken,
}

/// The jobs' slots, and the signal that one of them is done.
struct Slots<J, T> {
    slots: Mutex<Vec<Slot<J, T>>>,
    done: Condvar,
}

impl<J, T> Slots<J, T> {
    fn lock(&self) -> MutexGuard<'_, Vec<Slot<J, T>>> {
        // Nothing panics while the lock is held, so a poisoned lock holds consistent slots.
        self.slots.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Prepares job `j` on this thread if no thread has taken it yet.
    fn run(&self, j: usize, prepare: &(impl Fn(usize, J) -> T + Sync)) {
        let Some(job) = claim(&mut self.lock()[j]) else {
            return;
        };
        let slot = match catch_unwind(AssertUnwindSafe(|| prepare(j, job))) {
            Ok(t) => Slot::Done(t),
            Err(panic) => Slot::Panicked(panic),
        };
        self.lock()[j] = slot;
        self.done.notify_all();
    }

    /// The result of job `i`, planned already, with `planned` jobs planned in all. While
    /// another thread prepares it, this thread prepares the next queued job.
    fn take(&self, i: usize, planned: usize, prepare: &impl Fn(usize, J) -> T) -> T {
        let mut slots = self.lock();
        loop {
            match std::mem::replace(&mut slots[i], Slot::Taken) {
                Slot::Done(t) => return t,
                Slot::Panicked(panic) => {
                    drop(slots);
                    resume_unwind(panic)
                }
                Slot::Queued(job) => {
                    drop(slots);
                    return prepare(i, job);
                }
                running => slots[i] = running,
            }
            debug_assert!(matches!(slots[i], Slot::Running));
            let next = (i + 1..planned).find_map(|j| claim(&mut slots[j]).map(|job| (j, job)));
            match next {
                Some((j, job)) => {
                    drop(slots);
                    let t = prepare(j, job);
                    slots = self.lock();
                    slots[j] = Slot::Done(t);
                }
                None => {
                    slots = self
                        .done
                        .wait(slots)
                        .unwrap_or_else(PoisonError::into_inner)
                }
            }
        }
    }
}

/// A queued job, marked as running; None if the slot holds no queued job.
fn claim<J, T>(slot: &mut Slot<J, T>) -> Option<J> {
    match std::mem::replace(slot, Slot::Running) {
        Slot::Queued(job) => Some(job),
        other => {
            *slot = other;
            None
        }
    }
}

/// Runs `consume(i, prepare(i, job_i))` for i = 0..count in order, on this thread, while
/// the pool's other threads prepare the jobs ahead. `plan(i)` gives job i and the bytes its
/// result holds until it is consumed; it is called once per job, in order, on this thread.
/// Up to `window` jobs are in flight, within `budget` bytes together (a job alone may
/// exceed it). Must run inside the rayon pool whose threads should prepare the jobs.
pub(super) fn in_order<J: Send, T: Send>(
    count: usize,
    window: usize,
    budget: u64,
    mut plan: impl FnMut(usize) -> (J, u64) + Send,
    prepare: impl Fn(usize, J) -> T + Sync,
    mut consume: impl FnMut(usize, T) + Send,
) {
    let slots = Slots {
        slots: Mutex::new((0..count).map(|_| Slot::Unplanned).collect()),
        done: Condvar::new(),
    };
    let (slots, prepare) = (&slots, &prepare);
    rayon::scope_fifo(|scope| {
        let mut planned = 0;
        let mut held = 0u64;
        let mut sizes = VecDeque::new();
        let mut waiting: Option<(J, u64)> = None;
        for i in 0..count {
            while planned < count && planned < i + window.max(1) {
                let (job, bytes) = waiting.take().unwrap_or_else(|| plan(planned));
                if planned > i && held.saturating_add(bytes) > budget {
                    waiting = Some((job, bytes));
                    break;
                }
                held = held.saturating_add(bytes);
                sizes.push_back(bytes);
                slots.lock()[planned] = Slot::Queued(job);
                let j = planned;
                scope.spawn_fifo(move |_| slots.run(j, prepare));
                planned += 1;
            }
            let result = slots.take(i, planned, prepare);
            consume(i, result);
            held = held.saturating_sub(sizes.pop_front().unwrap_or(0));
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU64, Ordering};

    /// Results come in order and whole on any number of threads, and the bytes in flight
    /// never exceed the budget (but for a job larger than it, alone).
    #[test]
    fn results_come_in_order_within_the_window_and_budget() {
        for threads in [1, 2, 5] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let sizes: Vec<u64> = (0..40).map(|i| [3, 1, 7, 2, 12][i % 5]).collect();
            let live = AtomicU64::new(0);
            let mut seen = Vec::new();
            pool.install(|| {
                in_order(
                    sizes.len(),
                    4,
                    10,
                    |i| (i, sizes[i]),
                    |i, job| {
                        assert_eq!(i, job);
                        let now = live.fetch_add(sizes[i], Ordering::SeqCst) + sizes[i];
                        // At most 10 bytes in flight, unless a larger job is alone.
                        assert!(now <= 10 || now == sizes[i], "{now} bytes in flight");
                        (0..1000u64).fold(i as u64, |a, b| a.wrapping_mul(31).wrapping_add(b))
                    },
                    |i, t| {
                        // A slow stage, so that the threads ahead fill the window.
                        std::thread::sleep(std::time::Duration::from_millis(1));
                        live.fetch_sub(sizes[i], Ordering::SeqCst);
                        seen.push((i, t));
                    },
                )
            });
            let expected: Vec<(usize, u64)> = (0..40)
                .map(|i| {
                    (
                        i,
                        (0..1000u64).fold(i as u64, |a, b| a.wrapping_mul(31).wrapping_add(b)),
                    )
                })
                .collect();
            assert_eq!(seen, expected, "{threads} threads");
        }
    }

    /// A preparation that panics reaches the stage's thread instead of leaving it waiting.
    #[test]
    fn a_panic_in_a_preparation_reaches_the_caller() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| {
            pool.install(|| {
                in_order(
                    8,
                    4,
                    u64::MAX,
                    |i| (i, 1),
                    |i, _| {
                        if i == 5 {
                            panic!("job 5");
                        }
                        i
                    },
                    |_, _| {},
                )
            })
        }));
        assert!(outcome.is_err());
    }
}
