//! Where a world's parallel work runs: on the world's own rayon pool, or, for
//! `thread_count = 1`, inline on the calling thread (docs/API.md: "1: the calling thread only").
//!
//! Nothing here ever uses rayon's global pool: its threads would never exit, and a host
//! could then not unload the library. Outside a world's pool (a host thread calling a
//! function that is not a step) [`inline`] is set as well, so every parallel loop runs
//! sequentially there instead of starting the global pool.
//!
//! The parallel loops of a step ask [`inline`] and take their sequential form when it is
//! set; both forms compute each result the same way, so the output is bitwise the same.
//!
//! A pool's threads are started by us (rayon's `spawn_handler`) so that dropping the last
//! [`Executor`] joins them: rayon's own `ThreadPool` drop only asks them to stop, and a
//! world destroyed by a host must not leave threads behind that still run library code.
//! On Unix they are started with `pthread_create` rather than `std::thread`: std's spawn
//! touches thread-locals of the *calling* (host) thread that have destructors, and glibc keeps
//! a shared library loaded while any thread has such a destructor registered, so after one
//! `sc_world_create` with a pool the host could never `dlclose` the library.

use std::cell::Cell;
use std::sync::{Arc, Mutex, PoisonError};

use rayon::{ThreadBuilder, ThreadPool};

thread_local! {
    // `const`, and `bool` has no destructor: no TLS destructor is registered (a registered
    // one pins the shared library in glibc, so `dlclose` would not unload it).
    static INLINE: Cell<bool> = const { Cell::new(false) };
}

/// True while parallel loops must run sequentially on this thread: a world with one thread
/// runs work here, or this thread is no rayon worker at all (parallel iterators would then
/// start rayon's global pool).
pub fn inline() -> bool {
    INLINE.with(|c| c.get()) || rayon::current_thread_index().is_none()
}

/// A pool and the threads it runs on. Dropping it stops the pool and joins every thread.
struct Pool {
    pool: Option<ThreadPool>,
    threads: Vec<Worker>,
}

impl Drop for Pool {
    fn drop(&mut self) {
        let pool = self.pool.take();
        // Joining from one of the pool's own threads would wait for itself forever; a world is
        // never dropped there (steps borrow it), but if it were, the threads are left to exit
        // on their own.
        let on_own_thread = pool.as_ref().is_some_and(|p| p.current_thread_index().is_some());
        // Tells the threads to stop once they are idle (they are: nothing runs on the pool).
        drop(pool);
        for worker in std::mem::take(&mut self.threads) {
            if on_own_thread {
                worker.detach();
            } else {
                worker.join();
            }
        }
    }
}

fn join_all(threads: Vec<Worker>) {
    for worker in threads {
        worker.join();
    }
}

/// One pool thread, started by [`Worker::spawn`]; joined or detached exactly once.
#[cfg(unix)]
struct Worker(libc::pthread_t);

#[cfg(unix)]
impl Worker {
    /// Starts a thread that runs `thread` (rayon's worker loop) and exits when the pool stops.
    fn spawn(thread: ThreadBuilder) -> std::io::Result<Worker> {
        extern "C" fn start(arg: *mut libc::c_void) -> *mut libc::c_void {
            // SAFETY: `arg` is the Box made below, handed to exactly this thread.
            let thread = unsafe { Box::from_raw(arg.cast::<ThreadBuilder>()) };
            #[cfg(target_os = "linux")]
            if let Some(name) = thread.name() {
                // Linux keeps 15 bytes of a thread's name; a name with a NUL is left unset.
                let short: Vec<u8> = name.bytes().take(15).collect();
                if let Ok(name) = std::ffi::CString::new(short) {
                    // SAFETY: a valid NUL-terminated string for this thread.
                    unsafe { libc::pthread_setname_np(libc::pthread_self(), name.as_ptr()) };
                }
            }
            // rayon's worker loop does not panic (job panics are caught and handed to the
            // caller), but no unwind may cross this C frame.
            let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || thread.run()));
            if let Err(payload) = outcome {
                let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || drop(payload)));
            }
            std::ptr::null_mut()
        }

        let stack_size = thread.stack_size();
        let arg = Box::into_raw(Box::new(thread));
        // SAFETY: attr is initialised before use and destroyed after; on success the new
        // thread owns `arg`, on failure it is taken back here.
        unsafe {
            let mut attr: libc::pthread_attr_t = std::mem::zeroed();
            let mut rc = libc::pthread_attr_init(&mut attr);
            if rc == 0 {
                if let Some(size) = stack_size {
                    rc = libc::pthread_attr_setstacksize(&mut attr, size.max(libc::PTHREAD_STACK_MIN));
                }
                let mut id: libc::pthread_t = std::mem::zeroed();
                if rc == 0 {
                    rc = libc::pthread_create(&mut id, &attr, start, arg.cast());
                }
                libc::pthread_attr_destroy(&mut attr);
                if rc == 0 {
                    return Ok(Worker(id));
                }
            }
            drop(Box::from_raw(arg));
            Err(std::io::Error::from_raw_os_error(rc))
        }
    }

    fn join(self) {
        // SAFETY: a thread we started and have neither joined nor detached.
        unsafe { libc::pthread_join(self.0, std::ptr::null_mut()) };
    }

    fn detach(self) {
        // SAFETY: as for join.
        unsafe { libc::pthread_detach(self.0) };
    }
}

/// One pool thread (std threads where there are no pthreads).
#[cfg(not(unix))]
struct Worker(std::thread::JoinHandle<()>);

#[cfg(not(unix))]
impl Worker {
    fn spawn(thread: ThreadBuilder) -> std::io::Result<Worker> {
        let mut builder = std::thread::Builder::new();
        if let Some(name) = thread.name() {
            builder = builder.name(name.to_owned());
        }
        if let Some(size) = thread.stack_size() {
            builder = builder.stack_size(size);
        }
        builder.spawn(move || thread.run()).map(Worker)
    }

    fn join(self) {
        // A worker that panicked has exited too; its payload is not ours to report.
        let _ = self.0.join();
    }

    fn detach(self) {}
}

/// A world's executor: its own pool, or none (one thread: the caller's).
#[derive(Clone)]
pub struct Executor(Option<Arc<Pool>>);

impl Executor {
    /// `threads` >= 1; one thread makes no pool. On an error every thread that was
    /// started has exited when this returns.
    pub fn new(threads: usize) -> Result<Executor, rayon::ThreadPoolBuildError> {
        if threads == 1 {
            return Ok(Executor(None));
        }
        let handles: Arc<Mutex<Vec<Worker>>> = Arc::new(Mutex::new(Vec::with_capacity(threads)));
        let record = Arc::clone(&handles);
        let built = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("smoothcontact{i}"))
            .spawn_handler(move |thread| {
                let worker = Worker::spawn(thread)?;
                record.lock().unwrap_or_else(PoisonError::into_inner).push(worker);
                Ok(())
            })
            .build();
        // The builder (and the closure's handle list clone) is gone once `build` returns.
        let threads = std::mem::take(&mut *handles.lock().unwrap_or_else(PoisonError::into_inner));
        match built {
            Ok(pool) => Ok(Executor(Some(Arc::new(Pool { pool: Some(pool), threads })))),
            Err(e) => {
                // rayon stops the threads it started before the failure; wait for them.
                join_all(threads);
                Err(e)
            }
        }
    }

    pub fn threads(&self) -> usize {
        self.0.as_ref().and_then(|p| p.pool.as_ref()).map_or(1, |p| p.current_num_threads())
    }

    /// Runs `f` on the pool, or inline on this thread with [`inline`] set for its duration
    /// (restored also when `f` panics).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match self.0.as_deref() {
            Some(Pool { pool: Some(pool), .. }) => pool.install(f),
            _ => {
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
