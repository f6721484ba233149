//! Where a world's parallel work runs: on the world's own rayon pool, or, for
//! `thread_count = 1`, inline on the calling thread (docs/API.md: "1: the calling thread only";
//! never rayon's global pool).
//!
//! The parallel loops of a step ask [`inline`] and take their sequential form when it is
//! set; both forms compute each result the same way, so the output is bitwise the same.

use std::cell::Cell;
use std::sync::Arc;

use rayon::ThreadPool;

thread_local! {
    static INLINE: Cell<bool> = const { Cell::new(false) };
}

/// True while a world with one thread runs work on this thread: loops must not use rayon.
pub fn inline() -> bool {
    INLINE.with(|c| c.get())
}

/// A world's executor: its own pool, or none (one thread: the caller's).
#[derive(Clone)]
pub struct Executor(Option<Arc<ThreadPool>>);

impl Executor {
    /// `threads` >= 1; one thread makes no pool.
    pub fn new(threads: usize) -> Result<Executor, rayon::ThreadPoolBuildError> {
        if threads == 1 {
            return Ok(Executor(None));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("smoothcontact-{i}"))
            .build()?;
        Ok(Executor(Some(Arc::new(pool))))
    }

    pub fn threads(&self) -> usize {
        self.0.as_ref().map_or(1, |p| p.current_num_threads())
    }

    /// Runs `f` on the pool, or inline on this thread with [`inline`] set for its duration
    /// (restored also when `f` panics).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.0 {
            Some(pool) => pool.install(f),
            None => {
                struct Restore(bool);
                impl Drop for Restore {
                    fn drop(&mut self) {
                        INLINE.with(|c| c.set(self.0));
                    }
                }
                let _restore = Restore(INLINE.with(|c| c.replace(true)));
                f()
            }
        }
    }
}
