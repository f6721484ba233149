//! Def cookies: a def struct is valid only if its `internal_cookie` was set by its
//! `sc_default_*_def()` function. Each def type has its own value, so a zeroed or
//! uninitialised struct, or a def of another kind, is refused with
//! `SC_ERROR_UNINITIALIZED_DEF`. A new def type implements [`Def`] in its own file.

use super::status::{Failure, FfiResult, SC_ERROR_UNINITIALIZED_DEF};

/// A def struct of the C API.
pub(crate) trait Def {
    /// The value `sc_default_*_def()` puts in `internal_cookie`.
    const COOKIE: u32;
    /// The C type name, e.g. "ScWorldDef".
    const TYPE_NAME: &'static str;
    /// The function that makes it, e.g. "sc_default_world_def".
    const MAKER: &'static str;
    fn cookie(&self) -> u32;
}

/// Checks the cookie of the def argument `name`.
pub(crate) fn check_def<D: Def>(def: &D, name: &str) -> FfiResult {
    let cookie = def.cookie();
    if cookie == D::COOKIE {
        Ok(())
    } else {
        Err(Failure::new(
            SC_ERROR_UNINITIALIZED_DEF,
            format!(
                "{name} is not an initialised {} (internal_cookie = {cookie:#x}): \
                 start from {}() and edit its fields",
                D::TYPE_NAME,
                D::MAKER
            ),
        ))
    }
}
