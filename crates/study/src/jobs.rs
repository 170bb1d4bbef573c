//! Running independent jobs on several threads with results in order.
//!
//! A study's trials each draw from their own seeded stream, so running them
//! on more threads changes nothing but the times measured: the results are
//! put back in the order of the jobs.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The most threads a command's `--jobs` may ask for.
pub const MAX_THREADS: usize = 1024;

/// The threads to use for `jobs`: `0` means one per core.
pub fn threads(jobs: usize) -> usize {
    if jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        jobs
    }
}

/// A command asked for more than [`MAX_THREADS`] threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("at most {MAX_THREADS} (0: one per core), not {asked}")]
pub struct TooManyThreads {
    /// The number asked for.
    pub asked: usize,
}

/// [`threads`] for a command's `--jobs`, at most [`MAX_THREADS`].
pub fn checked_threads(jobs: usize) -> Result<usize, TooManyThreads> {
    if jobs > MAX_THREADS {
        return Err(TooManyThreads { asked: jobs });
    }
    Ok(threads(jobs))
}

/// `items.iter().map(f)` on up to `threads` threads (each takes the next
/// item when it is free), the results in the items' order. With one thread,
/// or one item, everything runs on the calling thread.
pub fn map_in_order<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let threads = threads.clamp(1, items.len().max(1));
    if threads == 1 {
        return items.iter().map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = items.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(k) else { break };
                    let r = f(item);
                    *slots[k].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every job ran")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_order_on_any_number_of_threads() {
        let items: Vec<u64> = (0..257).collect();
        // Uneven work, so that the threads finish out of order.
        let work =
            |&k: &u64| (0..(k % 7) * 1000).fold(k, |a, b| a.wrapping_mul(31).wrapping_add(b));
        let one = map_in_order(&items, 1, work);
        for threads in [2, 3, 8, 1000] {
            assert_eq!(map_in_order(&items, threads, work), one);
        }
        assert!(map_in_order(&[] as &[u64], 4, work).is_empty());
        assert_eq!(threads(3), 3);
        assert!(threads(0) >= 1);
    }
}
