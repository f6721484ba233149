//! Opaque C types (`ScWorld`, `ScImplicitSurface`): a Rust value boxed behind a pointer the
//! host holds. [`Opaque`] is the one way every exported function creates, borrows and frees
//! them, so the NULL check and its message are the same everywhere.

use super::args::require;
use super::status::FfiResult;

/// A C-visible opaque type wrapping one Rust value.
pub(crate) trait Opaque: Sized + 'static {
    type Inner: 'static;
    fn wrap(inner: Self::Inner) -> Self;
    fn inner(&self) -> &Self::Inner;
    fn inner_mut(&mut self) -> &mut Self::Inner;
}

/// Boxes `inner` for the host; freed by [`free`].
pub(crate) fn into_raw<T: Opaque>(inner: T::Inner) -> *mut T {
    Box::into_raw(Box::new(T::wrap(inner)))
}

/// The value behind a `const T*` argument named `name`; NULL is SC_ERROR_NULL_ARGUMENT.
///
/// # Safety
/// `p` is NULL or a live pointer from [`into_raw`], not mutated during `'a`.
pub(crate) unsafe fn get<'a, T: Opaque>(p: *const T, name: &str) -> FfiResult<&'a T::Inner> {
    require(p, name)?;
    Ok((*p).inner())
}

/// The value behind a `T*` argument named `name`; NULL is SC_ERROR_NULL_ARGUMENT.
///
/// # Safety
/// `p` is NULL or a live pointer from [`into_raw`], not used by anyone else during `'a`.
pub(crate) unsafe fn get_mut<'a, T: Opaque>(p: *mut T, name: &str) -> FfiResult<&'a mut T::Inner> {
    require(p, name)?;
    Ok((*p).inner_mut())
}

/// Frees a pointer from [`into_raw`]; NULL is a no-op.
///
/// # Safety
/// `p` is NULL or a live pointer from [`into_raw`], not used afterwards.
pub(crate) unsafe fn free<T: Opaque>(p: *mut T) {
    if !p.is_null() {
        drop(Box::from_raw(p));
    }
}
