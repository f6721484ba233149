//! Where a world's parallel work runs: on the world's own rayon pool, or, for
//! `thread_count = 1`, inline on the calling thread (docs/API.md: "1: the calling thread
//! runs the step"), except faer's dense kernels ([`DenseKernels`]).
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
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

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
            crate::panic::mark_library_thread();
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
        builder
            .spawn(move || {
                crate::panic::mark_library_thread();
                thread.run()
            })
            .map(Worker)
    }

    fn join(self) {
        // A worker that panicked has exited too; its payload is not ours to report.
        let _ = self.0.join();
    }

    fn detach(self) {}
}

/// A world's executor: its own pool, or none (one thread: the caller's), and where the
/// world's dense kernels run ([`DenseKernels`]).
#[derive(Clone)]
pub struct Executor(Option<Arc<Pool>>, DenseKernels);

impl Executor {
    /// `threads` >= 1; one thread makes no pool (a dense-kernel thread is started at its
    /// first use, see [`DenseKernels`]). On an error every thread that was started has
    /// exited when this returns.
    pub fn new(threads: usize) -> Result<Executor, rayon::ThreadPoolBuildError> {
        if threads == 1 {
            return Ok(Executor(None, DenseKernels(Some(Arc::new(KernelSite::Own(OnceLock::new()))))));
        }
        let pool = Arc::new(Pool::start(threads)?);
        Ok(Executor(Some(Arc::clone(&pool)), DenseKernels(Some(Arc::new(KernelSite::World(pool))))))
    }

    /// Where this world's dense kernels run (a handle: clones share the site).
    pub fn dense_kernels(&self) -> DenseKernels {
        self.1.clone()
    }
    pub fn threads(&self) -> usize {
        self.0.as_ref().and_then(|p| p.pool.as_ref()).map_or(1, |p| p.current_num_threads())
    }

    /// Runs `f` on the pool, or inline on this thread with [`inline`] set for its duration
    /// (restored also when `f` panics).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match self.0.as_deref() {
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

impl Pool {
    /// Starts a pool of `threads` threads of our own. On an error every thread that was
    /// started has exited when this returns.
    fn start(threads: usize) -> Result<Pool, rayon::ThreadPoolBuildError> {
        let handles: Arc<Mutex<Vec<Worker>>> = Arc::new(Mutex::new(Vec::with_capacity(threads)));
        let record = Arc::clone(&handles);
        let built = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("smoothcontact-{i}"))
            .spawn_handler(move |thread| {
                let worker = Worker::spawn(thread)?;
                record.lock().unwrap_or_else(PoisonError::into_inner).push(worker);
                Ok(())
            })
            .build();
        // The builder (and the closure's handle list clone) is gone once `build` returns.
        let threads = std::mem::take(&mut *handles.lock().unwrap_or_else(PoisonError::into_inner));
        match built {
            Ok(pool) => Ok(Pool { pool: Some(pool), threads }),
            Err(e) => {
                // rayon stops the threads it started before the failure; wait for them.
                join_all(threads);
                Err(e)
            }
        }
    }

    /// Runs `f` on this pool (directly when called from one of its threads).
    fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.pool {
            Some(pool) => pool.install(f),
            None => f(),
        }
    }
}

/// Where a world runs faer's dense kernels: the supernodal Cholesky factorisation and
/// solves, and the dense products of the Delassus operator.
///
/// Why not simply on the stepping thread: faer's matrix products (`gemm-common`,
/// `private-gemm-x86`) keep thread-local packing buffers with destructors, and glibc does
/// not unmap a shared library at `dlclose` while any thread has such a destructor pending.
/// A world with a pool runs them on its own pool threads (joined at `sc_world_destroy`, so
/// the destructors run then). A 1-thread world, whose steps run on the host's thread,
/// starts one thread of its own at the first dense kernel and hands each kernel call to it
/// while the calling thread waits (so there is still one thread at work at a time); the
/// thread is joined when the world is destroyed. Small scenes (simplicial factors) never
/// start it. If it cannot be started, the kernels run on the calling thread (correct, but
/// the library then stays mapped after `dlclose` until that thread exits).
///
/// The results do not depend on the thread: faer's kernels run sequentially either way,
/// and the tiled factorisation (`crate::solver::tiled`), which spreads its tasks over the
/// pool it runs on, computes the same bits on any pool size.
/// `Default` runs every kernel on the calling thread (tests, and solves outside a world).
#[derive(Clone, Default)]
pub struct DenseKernels(Option<Arc<KernelSite>>);

enum KernelSite {
    /// The world's pool.
    World(Arc<Pool>),
    /// A 1-thread pool of the world's own, started at the first kernel (`None`: could not).
    Own(OnceLock<Option<Pool>>),
}

impl DenseKernels {
    /// Runs `f` where this world's dense kernels run, and returns its result (a panic in
    /// `f` is resumed on the calling thread).
    pub fn run<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        let site = match self.0.as_deref() {
            Some(KernelSite::World(pool)) => Some(&**pool),
            Some(KernelSite::Own(cell)) => cell.get_or_init(|| Pool::start(1).ok()).as_ref(),
            None => None,
        };
        match site {
            Some(pool) => pool.install(f),
            None => f(),
        }
    }

    /// Whether the dense-kernel thread of a 1-thread world has been started (for tests).
    pub fn own_thread_started(&self) -> bool {
        matches!(self.0.as_deref(), Some(KernelSite::Own(cell)) if matches!(cell.get(), Some(Some(_))))
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    /// Whether the thread `tid` of this process has exited (polled: the kernel removes its
    /// entry just after the join returns).
    fn thread_gone(tid: libc::pid_t) -> bool {
        let path = format!("/proc/self/task/{tid}");
        (0..200).any(|_| {
            let gone = !std::path::Path::new(&path).exists();
            if !gone {
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            gone
        })
    }

    fn tid() -> libc::pid_t {
        // SAFETY: no arguments, no memory touched.
        unsafe { libc::gettid() }
    }

    #[test]
    fn a_one_thread_world_runs_dense_kernels_on_a_thread_of_its_own_and_joins_it() {
        let executor = Executor::new(1).unwrap();
        let kernels = executor.dense_kernels();
        assert!(!kernels.own_thread_started(), "started before the first kernel");
        let caller = tid();
        let (on, again) = (kernels.run(tid), kernels.run(tid));
        assert!(on != caller && on == again, "kernels ran on {on} and {again}, the caller is {caller}");
        assert!(kernels.own_thread_started());
        // a panic comes back to the caller, with where it happened (the thread is the library's)
        let line = line!() + 1;
        let e = crate::panic::catch(|| kernels.run(|| -> u32 { panic!("in a kernel") })).unwrap_err();
        assert!(e.starts_with(&format!("panic at src/parallel.rs:{line}:")) && e.ends_with("in a kernel"), "{e}");
        assert_eq!(kernels.run(tid), on, "the thread survives a panicking kernel");
        drop(kernels);
        assert_eq!(executor.dense_kernels().run(tid), on, "the executor still holds the thread");
        drop(executor);
        assert!(thread_gone(on), "the dense-kernel thread {on} is still alive after the last handle went");
    }

    #[test]
    fn a_pooled_world_runs_dense_kernels_on_its_pool() {
        let executor = Executor::new(2).unwrap();
        let kernels = executor.dense_kernels();
        let caller = tid();
        let on = kernels.run(tid);
        assert_ne!(on, caller);
        // from inside the pool (a step), a kernel runs right there
        assert!(executor.install(|| kernels.run(tid) == tid()));
        let line = line!() + 1;
        let e = crate::panic::catch(|| executor.install(|| -> u32 { panic!("in the pool") })).unwrap_err();
        assert!(e.starts_with(&format!("panic at src/parallel.rs:{line}:")) && e.ends_with("in the pool"), "{e}");
        assert!(!kernels.own_thread_started());
        drop((kernels, executor));
        assert!(thread_gone(on));
    }
}
