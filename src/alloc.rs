//! Fallible allocation for buffers whose size the caller chooses (vertex and element
//! counts, and what is derived from them).
//!
//! Rust's `Vec::with_capacity`, `vec![x; n]`, `collect` and `clone` abort the process when
//! the allocator refuses; a library inside a host application must report that instead
//! (`ErrorKind::OutOfMemory`, `SC_ERROR_OUT_OF_MEMORY`) and leave the world as it was. The
//! helpers here reserve first with `try_reserve_exact` and fill the reserved room, so a
//! refusal is an error value naming what was being allocated and how many bytes.
//!
//! Only the allocations that grow with the caller's counts go through here (they dominate
//! and are the ones a huge count makes fail); small fixed-size ones (a handful of bytes per
//! call, per body or per contact pair: ids, slot lists, parameter structs, the 3-entry
//! Jacobian of a guard row) and the messages stay infallible, as do the buffers still
//! listed under `SC_ERROR_OUT_OF_MEMORY` in docs/known-issues.md.
//!
//! Two patterns: a builder that allocates returns `Result` (`try_new`; the infallible `new`
//! beside it aborts like any `Vec`, for callers that do not care), and a buffer filled again
//! and again (a surface's grids and trees, the solvers' vectors) gets its worst-case room
//! reserved fallibly once, at construction or when the world grows ([`reserve`]), so the
//! hot loops that refill it allocate nothing.

use crate::error::{Error, Result};

/// The `OutOfMemory` error for `count` elements of `T` for `what` ("positions", "the
/// Cholesky factor"): names the element count and the bytes.
pub fn out_of_memory<T>(what: &str, count: usize) -> Error {
    let bytes = (count as u128) * (std::mem::size_of::<T>() as u128);
    Error::out_of_memory(format!(
        "out of memory: {what} needs {count} elements of {} bytes ({bytes} bytes, {:.3} GiB); the world is unchanged",
        std::mem::size_of::<T>(),
        bytes as f64 / (1u64 << 30) as f64
    ))
}

/// An empty vector with room for exactly `count` elements.
pub fn vec_with_capacity<T>(count: usize, what: &str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(count).map_err(|_| out_of_memory::<T>(what, count))?;
    Ok(v)
}

/// An empty hash map with room for at least `count` entries (`HashMap::with_capacity`,
/// fallibly).
pub fn hash_map<K: Eq + std::hash::Hash, V>(count: usize, what: &str) -> Result<std::collections::HashMap<K, V>> {
    let mut m = std::collections::HashMap::new();
    m.try_reserve(count).map_err(|_| out_of_memory::<(K, V)>(what, count))?;
    Ok(m)
}

/// Room for `total` elements in all (`Vec::reserve`, fallibly): pushes and resizes up to
/// that length then allocate nothing.
pub fn reserve<T>(v: &mut Vec<T>, total: usize, what: &str) -> Result<()> {
    let more = total.saturating_sub(v.len());
    v.try_reserve(more).map_err(|_| out_of_memory::<T>(what, total))
}

/// `count` copies of `value` (`vec![value; count]`, fallibly).
pub fn filled<T: Clone>(count: usize, value: T, what: &str) -> Result<Vec<T>> {
    let mut v = vec_with_capacity(count, what)?;
    v.resize(count, value);
    Ok(v)
}

/// A copy of `items` (`items.to_vec()`, fallibly).
pub fn copy<T: Clone>(items: &[T], what: &str) -> Result<Vec<T>> {
    let mut v = vec_with_capacity(items.len(), what)?;
    v.extend_from_slice(items);
    Ok(v)
}

/// The items of an iterator of known length (`collect`, fallibly). The length is the
/// iterator's lower size bound; any items past it are still collected (they may
/// allocate infallibly), so pass iterators whose length is exact.
pub fn collect<T>(items: impl Iterator<Item = T>, what: &str) -> Result<Vec<T>> {
    let mut v = vec_with_capacity(items.size_hint().0, what)?;
    v.extend(items);
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;

    #[test]
    fn a_request_no_allocator_can_meet_is_an_error_naming_it() {
        // 2^61 f64 are 2^64 bytes: more than any address space (capacity overflow)
        let e = vec_with_capacity::<f64>(1 << 61, "positions").unwrap_err();
        assert_eq!(e.kind, ErrorKind::OutOfMemory);
        assert!(e.message().contains("positions needs 2305843009213693952 elements of 8 bytes"), "{}", e.message());
        // just below isize::MAX bytes: a valid layout that no 64-bit machine can map
        let e = filled(isize::MAX as usize / 16, 0.0f64, "velocities").unwrap_err();
        assert_eq!(e.kind, ErrorKind::OutOfMemory, "{e:?}");
    }

    #[test]
    fn the_helpers_build_what_their_infallible_twins_build() {
        assert_eq!(filled(3, 7u32, "a").unwrap(), vec![7u32; 3]);
        assert_eq!(copy(&[1, 2, 3], "b").unwrap(), vec![1, 2, 3]);
        assert_eq!(collect((0..4).map(|i| i * i), "c").unwrap(), vec![0, 1, 4, 9]);
    }
}
