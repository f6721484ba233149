//! Messages to the host: one process-wide sink (`sc_set_log_callback`), none by default.
//! The library never writes to stdout or stderr itself.
//!
//! Messages are delivered on the thread that called into the library, during that call:
//! work that runs on a world's pool (a step) collects its messages in a [`LogBuffer`], and
//! the calling thread hands them to the sink when the pool returns.

use std::sync::{Arc, PoisonError, RwLock};

/// How important a message is (the C levels 0..3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u32)]
pub enum Level {
    /// Per-step detail (substeps, iterations).
    Debug = 0,
    /// Something the host may want to know (e.g. a step was interrupted).
    Info = 1,
    /// The solver had trouble but recovered (a substep split).
    Warning = 2,
    /// A step or call was refused or failed.
    Error = 3,
}

/// A sink: called with a level and a message (one line, no trailing newline).
pub type LogSink = dyn Fn(Level, &str) + Send + Sync;

/// The process-wide sink. A static (not a thread-local): nothing with a destructor is
/// registered per thread, so a host can still unload the library.
static SINK: RwLock<Option<Arc<LogSink>>> = RwLock::new(None);

/// Installs `sink` for the whole process (`None`: no messages, the default). Replaces the
/// previous one; a message being delivered on another thread at the same time still goes
/// to the previous sink.
pub fn set_sink(sink: Option<Arc<LogSink>>) {
    *SINK.write().unwrap_or_else(PoisonError::into_inner) = sink;
}

fn current() -> Option<Arc<LogSink>> {
    SINK.read().unwrap_or_else(PoisonError::into_inner).clone()
}

/// Whether a sink is installed (so callers can skip formatting messages nobody reads).
pub fn enabled() -> bool {
    SINK.read().unwrap_or_else(PoisonError::into_inner).is_some()
}

/// Sends one message to the sink, if any, on this thread.
pub fn emit(level: Level, message: &str) {
    // cloned out of the lock: a sink that installs another sink must not deadlock
    if let Some(sink) = current() {
        sink(level, message);
    }
}

/// Messages collected where they cannot be delivered yet (on a pool thread), in order.
#[derive(Clone, Debug, Default)]
pub struct LogBuffer {
    records: Vec<(Level, String)>,
}

impl LogBuffer {
    /// Records a message; `message` is only formatted when a sink is installed.
    pub fn push(&mut self, level: Level, message: impl FnOnce() -> String) {
        if enabled() {
            self.records.push((level, message()));
        }
    }

    /// Delivers every recorded message on this thread, oldest first, and empties the buffer.
    pub fn flush(&mut self) {
        for (level, message) in self.records.drain(..) {
            emit(level, &message);
        }
    }

    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }
}
