// SPDX-License-Identifier: MIT OR Apache-2.0
//! Working memory kept per thread of a rayon pool, owned by whoever does the parallel work
//! (the tracker's particle loop, the correlation filter's channels), so a parallel loop reuses
//! the same buffers every frame instead of building a scratch per rayon job
//! (`for_each_init`/`map_init` do that on every split, a few dozen times a frame).
//!
//! Results must not depend on which slot a task gets: every user resets what it reads, so
//! the boxes stay the same for any thread count.

use std::sync::{Mutex, MutexGuard, PoisonError};

/// One `T` per thread of the pool the work runs on.
#[derive(Debug, Default)]
pub struct PerThread<T> {
    slots: Vec<Mutex<T>>,
}

/// A clone starts with no slots: they hold scratch, never state.
impl<T> Clone for PerThread<T> {
    fn clone(&self) -> Self {
        PerThread { slots: Vec::new() }
    }
}

impl<T: Send> PerThread<T> {
    pub fn new() -> Self {
        PerThread { slots: Vec::new() }
    }

    /// Makes sure there is a slot for every thread of the current pool (call it where the
    /// parallel work will run, i.e. inside the pool's `install`), building new ones with
    /// `make`.
    pub fn fit(&mut self, make: impl Fn() -> T) {
        let threads = rayon::current_num_threads().max(1);
        while self.slots.len() < threads {
            self.slots.push(Mutex::new(make()));
        }
    }

    /// The slot of the calling pool thread. Uncontended, as a thread runs one task at a time;
    /// the modulo and the lock only keep it correct if called from a larger pool than
    /// [`PerThread::fit`] saw. `None` before the first `fit`.
    pub fn get(&self) -> Option<MutexGuard<'_, T>> {
        if self.slots.is_empty() {
            return None;
        }
        let i = rayon::current_thread_index().unwrap_or(0) % self.slots.len();
        Some(self.slots[i].lock().unwrap_or_else(PoisonError::into_inner))
    }

    /// Runs `f` on the calling thread's slot, or on a fresh `make()` when there is none
    /// (before the first [`PerThread::fit`]: not reached by callers that fit first, but a
    /// slower frame instead of a panic if one forgets).
    pub fn with<R>(&self, make: impl FnOnce() -> T, f: impl FnOnce(&mut T) -> R) -> R {
        match self.get() {
            Some(mut slot) => f(&mut slot),
            None => f(&mut make()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn one_slot_per_pool_thread_and_reused() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let mut slots: PerThread<Vec<usize>> = PerThread::new();
        assert!(slots.get().is_none());
        // without slots, `with` works on a fresh value
        assert_eq!(slots.with(|| vec![7], |v| v.len()), 1);
        let made = std::sync::atomic::AtomicUsize::new(0);
        pool.install(|| {
            slots.fit(|| {
                made.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                Vec::new()
            })
        });
        assert_eq!(made.load(std::sync::atomic::Ordering::Relaxed), 3);
        pool.install(|| slots.fit(Vec::new));
        assert_eq!(slots.slots.len(), 3, "a second fit adds nothing");
        pool.install(|| {
            (0..1000).into_par_iter().for_each(|i| {
                let mut s = slots.get().unwrap();
                s.push(i);
            })
        });
        let mut all: Vec<usize> = slots
            .slots
            .iter()
            .flat_map(|m| m.lock().unwrap().clone())
            .collect();
        all.sort_unstable();
        assert_eq!(all, (0..1000).collect::<Vec<_>>());
    }
}
