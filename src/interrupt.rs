//! The host's interrupt callback: polled by the solvers once per Newton iteration; a `true`
//! ends the step with [`crate::ErrorKind::Interrupted`] and the world unchanged.

use std::fmt;
use std::sync::Arc;

/// A poll function: `true` asks the running step to stop. It is called on the thread that
/// runs the step's Newton iterations: the calling thread for a world with `thread_count`
/// 1, else a thread of the world's pool, so it must be `Send + Sync`.
pub type InterruptFn = dyn Fn() -> bool + Send + Sync;

/// An optional interrupt poll; the default polls nothing (never interrupted).
#[derive(Clone, Default)]
pub struct Interrupt(Option<Arc<InterruptFn>>);

impl Interrupt {
    /// No poll: steps always run to the end.
    pub fn none() -> Interrupt {
        Interrupt(None)
    }

    /// Polls `f`.
    pub fn new(f: Arc<InterruptFn>) -> Interrupt {
        Interrupt(Some(f))
    }

    /// Whether a poll function is installed.
    pub fn is_set(&self) -> bool {
        self.0.is_some()
    }

    /// Calls the poll function (false when there is none).
    #[inline]
    pub fn requested(&self) -> bool {
        self.0.as_ref().is_some_and(|f| f())
    }
}

impl fmt::Debug for Interrupt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.is_set() { "Interrupt(set)" } else { "Interrupt(none)" })
    }
}
