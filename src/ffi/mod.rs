//! The C layer: everything `include/smoothcontact.h` declares, and nothing else.
//!
//! Each exported function null-checks its pointers, checks handles, def cookies and enum
//! values, converts the `float` buffers to `f64`, calls the Rust API ([`crate::world`]) and
//! maps its [`crate::ErrorKind`] to an [`ScStatus`]. The checks run in the order of the
//! contract: NULL pointers, handles, def cookies, argument values, mesh contents; arguments
//! left to right. A panic never crosses the boundary (see [`status`]).
//!
//! One file per exported type or concern. `build.rs` has cbindgen read this file and follow
//! its `mod` lines, so the header lists the modules in this order and a new file (contact,
//! implicit surface, rigid, shell, state, callbacks) slots in by adding its line here.

pub mod status;
mod defs;
mod args;
pub mod world;
pub mod body;
pub mod solid;
pub mod kinematic;

pub use body::*;
pub use kinematic::*;
pub use solid::*;
pub use status::*;
pub use world::*;

#[cfg(test)]
mod tests;
