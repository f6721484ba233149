//! Catching panics without printing them. The library's calls run their bodies through
//! [`catch`], which turns a panic into the text "panic at FILE:LINE:COL: MESSAGE" for the
//! error message. The default panic hook would print that text (and a backtrace) to the
//! host's stderr, so a process-wide hook is installed once, on the first call: it stays
//! silent for panics inside [`catch`] (on the calling thread, or on one of the library's
//! own threads, marked by `mark_library_thread`) and records where they happened; every
//! other panic goes to the hook that was installed before (the host's, or the default).
//! A host that installs its own hook later replaces this one; then panics are printed again
//! but still reported in the error message (without the location).
//!
//! The records are destructor-free (`Cell`s of plain bytes in thread-locals, a `Mutex` of
//! plain bytes in a static), so the library can be unloaded (`dlclose`) with threads alive.

use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe, PanicHookInfo};
use std::sync::{Mutex, Once};

/// Longest "file:line:col" kept (bytes); longer paths are cut at a character boundary.
const WHERE_CAP: usize = 192;

/// "file:line:col" of a panic, in a fixed buffer.
#[derive(Clone, Copy)]
struct Where {
    len: usize,
    bytes: [u8; WHERE_CAP],
}

impl Where {
    const NONE: Where = Where { len: 0, bytes: [0; WHERE_CAP] };

    fn of(info: &PanicHookInfo) -> Where {
        let Some(loc) = info.location() else { return Where::NONE };
        let mut w = Where::NONE;
        let mut push = |s: &str| {
            for ch in s.chars() {
                let mut buf = [0u8; 4];
                let b = ch.encode_utf8(&mut buf).as_bytes();
                if w.len + b.len() > WHERE_CAP {
                    return;
                }
                w.bytes[w.len..w.len + b.len()].copy_from_slice(b);
                w.len += b.len();
            }
        };
        push(loc.file());
        push(&format!(":{}:{}", loc.line(), loc.column()));
        w
    }

    fn text(&self) -> Option<String> {
        (self.len > 0).then(|| String::from_utf8_lossy(&self.bytes[..self.len]).into_owned())
    }
}

thread_local! {
    /// How many [`catch`] calls are running on this thread.
    static DEPTH: Cell<u32> = const { Cell::new(0) };
    /// Where the last silenced panic on this thread happened.
    static LAST_WHERE: Cell<Where> = const { Cell::new(Where::NONE) };
}

/// Where the last silenced panic on one of the library's worker threads happened (the
/// panic is caught on another thread, the one rayon resumes it on).
static WORKER_WHERE: Mutex<Where> = Mutex::new(Where::NONE);

thread_local! {
    /// Set on the threads the library starts (pool workers, the dense-kernel thread). A
    /// `const` plain flag: no destructor, nothing that pins the library (`std::thread::current`
    /// would not do: it knows no name for a thread std did not start).
    static LIBRARY_THREAD: Cell<bool> = const { Cell::new(false) };
}

/// Marks the calling thread as one of the library's own (called first thing on each).
pub(crate) fn mark_library_thread() {
    LIBRARY_THREAD.with(|f| f.set(true));
}

fn on_worker_thread() -> bool {
    LIBRARY_THREAD.try_with(|f| f.get()).unwrap_or(false)
}

fn install_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            // `try_with`: during thread teardown the slots may be gone; then print as before
            let inside = DEPTH.try_with(|d| d.get() > 0).unwrap_or(false);
            if inside {
                let _ = LAST_WHERE.try_with(|w| w.set(Where::of(info)));
            } else if on_worker_thread() {
                if let Ok(mut w) = WORKER_WHERE.lock() {
                    *w = Where::of(info);
                }
            } else {
                previous(info);
            }
        }));
    });
}

/// Runs `f`, catching a panic without printing it: `Err("panic at FILE:LINE:COL: MESSAGE")`
/// (without the location when it is not known).
pub(crate) fn catch<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    install_hook();
    struct Leave;
    impl Drop for Leave {
        fn drop(&mut self) {
            let _ = DEPTH.try_with(|d| d.set(d.get().saturating_sub(1)));
        }
    }
    let _ = LAST_WHERE.try_with(|w| w.set(Where::NONE));
    let _ = DEPTH.try_with(|d| d.set(d.get() + 1));
    let leave = Leave;
    let result = catch_unwind(AssertUnwindSafe(f));
    drop(leave);
    result.map_err(|payload| {
        let text = crate::error::panic_text(&*payload);
        // dropping the payload runs foreign code; a second panic there must not escape
        let _ = catch_unwind(AssertUnwindSafe(move || drop(payload)));
        let here = LAST_WHERE.try_with(|w| w.replace(Where::NONE)).ok().and_then(|w| w.text());
        let worker = || WORKER_WHERE.lock().ok().and_then(|mut w| std::mem::replace(&mut *w, Where::NONE).text());
        match here.or_else(worker) {
            Some(at) => format!("panic at {at}: {text}"),
            None => format!("panic: {text}"),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_caught_panic_says_where() {
        let line = line!() + 1;
        let e = catch(|| -> u32 { panic!("boom {}", 7) }).unwrap_err();
        assert!(e.starts_with(&format!("panic at src/panic.rs:{line}:")) && e.ends_with(": boom 7"), "{e}");
        assert_eq!(catch(|| 5), Ok(5));
        // nested: the inner one is reported by the inner catch, the outer still works
        let outer = catch(|| catch(|| panic!("inner")).unwrap_err()).unwrap();
        assert!(outer.starts_with("panic at src/panic.rs:") && outer.ends_with(": inner"), "{outer}");
    }
}
