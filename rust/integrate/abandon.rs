//! A request to give up the run under way — and a step of it that crawls —
//! made from another thread (a signal) or falling due at a wall-clock instant.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Shared by the caller and the steppers (clones share the request).
#[derive(Debug, Clone)]
pub struct Abandon {
    flag: Arc<AtomicBool>,
    /// Nanoseconds after `origin` at which the request falls due; `u64::MAX`: never.
    due_ns: Arc<AtomicU64>,
    origin: Instant,
}

impl Default for Abandon {
    fn default() -> Self {
        Abandon { flag: Arc::default(), due_ns: Arc::new(AtomicU64::new(u64::MAX)), origin: Instant::now() }
    }
}

impl Abandon {
    /// Asks for the run to stop now (from any thread).
    pub fn request(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }

    /// Makes the request fall due by itself at `at` (`None`: never).
    pub fn due_at(&self, at: Option<Instant>) {
        let ns = at.map_or(u64::MAX, |a| a.saturating_duration_since(self.origin).as_nanos() as u64);
        self.due_ns.store(ns, Ordering::Relaxed);
    }

    /// Whether the run should stop: asked for, or due.
    #[inline]
    pub fn requested(&self) -> bool {
        if self.flag.load(Ordering::Relaxed) {
            return true;
        }
        let due = self.due_ns.load(Ordering::Relaxed);
        due != u64::MAX && self.origin.elapsed().as_nanos() as u64 >= due
    }

    /// Clears a request that has been met (not the due instant: its setter's).
    pub fn clear(&self) {
        self.flag.store(false, Ordering::Relaxed);
    }
}
