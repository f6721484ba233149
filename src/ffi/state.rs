//! State save/restore: `sc_world_save_state`, `sc_world_restore_state` (the byte layout is
//! in `crate::state`).

use super::args::{clear, require, require_buffer};
use super::opaque;
use super::status::{guard, Failure, ScStatus};
use super::world::ScWorld;

/// Saves the state that steps and setters change (positions, velocities, contact impulses,
/// external forces, animated sets and targets, carried friction and solver warm starts,
/// step statistics, gravity) as bytes, for caching and timeline scrubbing. The buffer has a
/// versioned header (magic, library version, a fingerprint of the world's layout) and a
/// checksum; its size is proportional to the vertex and contact counts.
///
/// `out_size` is required; `*out_size` gets the size in bytes. With `out_bytes` NULL only
/// `*out_size` is written (`capacity` is ignored). Otherwise `capacity` (bytes) below the
/// size is SC_ERROR_INVALID_ARGUMENT and the message says the size needed. No buffer of
/// the state's size is allocated (the size is computed, the state written in place); only
/// room to order the largest contact memory, SC_ERROR_OUT_OF_MEMORY when that does not fit.
/// On failure `*out_size` is 0 and `out_bytes` is not written.
///
/// # Safety
/// `world` is NULL or a live world; `out_bytes` is NULL or valid for writing `capacity`
/// bytes; `out_size` is NULL or valid for a write.
#[no_mangle]
pub unsafe extern "C" fn sc_world_save_state(
    world: *const ScWorld,
    out_bytes: *mut u8,
    capacity: usize,
    out_size: *mut usize,
) -> ScStatus {
    clear(out_size, 0);
    guard("sc_world_save_state", || {
        let w = opaque::get(world, "world")?;
        require(out_size, "out_size")?;
        // the size is computed and the state written into the caller's buffer: no
        // buffer of the state's size is allocated here
        let size = w.state_size();
        if !out_bytes.is_null() {
            if capacity < size {
                return Err(Failure::invalid_argument(format!(
                    "capacity = {capacity} is below the state's size of {size} bytes (call with out_bytes NULL to get it)"
                )));
            }
            w.save_state_into(std::slice::from_raw_parts_mut(out_bytes, size))?;
        }
        out_size.write(size);
        Ok(())
    })
}

/// Restores a state saved by `sc_world_save_state` into the same world, or into one built
/// by the same calls in the same order (any thread_count); restore then step is bitwise
/// the step taken when the state was saved. A buffer of another world layout, of another
/// library version, truncated or corrupted (checksum) is SC_ERROR_INVALID_ARGUMENT, the
/// message says which, and the world is unchanged. `bytes` may be NULL only when `size` is
/// 0 (which is refused as truncated).
///
/// # Safety
/// `world` is NULL or a live world; `bytes` is NULL or valid for reading `size` bytes.
#[no_mangle]
pub unsafe extern "C" fn sc_world_restore_state(world: *mut ScWorld, bytes: *const u8, size: usize) -> ScStatus {
    guard("sc_world_restore_state", || {
        let w = opaque::get_mut(world, "world")?;
        require_buffer(bytes, size, "bytes", "size")?;
        if size > isize::MAX as usize {
            return Err(Failure::invalid_argument(format!("size = {size} is too large (no buffer is that long)")));
        }
        let slice = if size == 0 { &[][..] } else { std::slice::from_raw_parts(bytes, size) };
        w.restore_state(slice)?;
        Ok(())
    })
}
