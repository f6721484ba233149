//! Callbacks to the host: the process-wide log callback and a world's interrupt callback.

use std::ffi::{c_char, c_int, c_void, CString};
use std::sync::Arc;

use super::opaque;
use super::status::{guard, guard_query, ScStatus};
use super::world::ScWorld;
use crate::log::Level;

/// Receives the library's messages: `level` 0 debug, 1 info, 2 warning, 3 error; `message`
/// is NUL-terminated UTF-8, one line, valid only during the call. Called on the thread that
/// called into the library, during that call.
pub type ScLogFn = Option<unsafe extern "C" fn(user: *mut c_void, level: u32, message: *const c_char)>;

/// Polled during a step; a non-zero return stops it.
pub type ScInterruptFn = Option<unsafe extern "C" fn(user: *mut c_void) -> c_int>;

/// The host's `user` pointer, passed back untouched. The host promises that its callback
/// may be called with it from the threads the contract names.
#[derive(Clone, Copy)]
struct UserPtr(*mut c_void);
// SAFETY: the library never dereferences it; it only hands it back to the host's callback,
// which the host made callable from those threads.
unsafe impl Send for UserPtr {}
unsafe impl Sync for UserPtr {}

/// Installs the process-wide log callback (NULL: none, the default), replacing the
/// previous one. Messages: substep splits (warning), refused or failed steps and restores
/// (error), interrupted steps (info), a summary of each step (debug). Called on the thread
/// that called into the library, during that call (a step's messages are delivered before
/// sc_world_step returns). The library writes nothing to stdout or stderr itself. Does not
/// change the last error message.
///
/// # Safety
/// `callback` is NULL or a function that may be called with `user` from any thread that
/// calls into the library, until it is replaced.
#[no_mangle]
pub unsafe extern "C" fn sc_set_log_callback(callback: ScLogFn, user: *mut c_void) {
    guard_query("sc_set_log_callback", (), || {
        let sink = callback.map(|f| {
            let user = UserPtr(user);
            Arc::new(move |level: Level, message: &str| {
                let user = user;
                let text = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
                // SAFETY: the host's promise above.
                unsafe { f(user.0, level as u32, text.as_ptr()) };
            }) as Arc<crate::log::LogSink>
        });
        crate::log::set_sink(sink);
    })
}

/// Installs the world's interrupt callback (NULL removes it). It is polled at the start of
/// every Newton iteration of a step (so at least once per iteration); a non-zero return
/// ends the step with SC_INTERRUPTED and the world unchanged. It runs on the thread that
/// runs the step's Newton iterations: the caller of sc_world_step with thread_count 1, else
/// one of the world's pool threads (so make it thread-safe, e.g. read an atomic flag).
///
/// # Safety
/// `world` is NULL or a live world; `callback` is NULL or a function that may be called
/// with `user` from the threads above while the world lives or until it is replaced.
#[no_mangle]
pub unsafe extern "C" fn sc_world_set_interrupt_callback(
    world: *mut ScWorld,
    callback: ScInterruptFn,
    user: *mut c_void,
) -> ScStatus {
    guard("sc_world_set_interrupt_callback", || {
        let w = opaque::get_mut(world, "world")?;
        let poll = callback.map(|f| {
            let user = UserPtr(user);
            Arc::new(move || {
                let user = user;
                // SAFETY: the host's promise above.
                unsafe { f(user.0) != 0 }
            }) as Arc<crate::interrupt::InterruptFn>
        });
        w.set_interrupt(poll);
        Ok(())
    })
}
