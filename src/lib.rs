//! # smoothcontact
//!
//! Frictional contact between elastic solids, cloth, rigid bodies and animated geometry,
//! after Larionov, Fan & Pai, "Frictional Contact on Smooth Elastic Solids" (ACM TOG 2021).
//!
//! One step runs these stages, each a module (see [`step`]):
//! mesh -> implicit surface -> contact -> solve -> friction -> commit.
//!
//! Units are SI throughout. Internal state is `f64`; the C API (module `ffi`) exchanges
//! `float` buffers.

mod alloc;
pub mod body;
pub mod contact;
pub mod energy;
pub mod error;
pub mod ffi;
pub mod friction;
pub mod implicit;
pub mod interrupt;
pub mod log;
pub mod math;
pub mod mesh;
mod panic;
pub mod parallel;
pub mod scenes;
pub mod solver;
pub mod state;
pub mod step;
pub mod system;
pub mod world;

pub use body::{BodyId, Kind, RigidParams, SolidParams};
pub use error::{Error, ErrorKind, Result};
pub use world::{StepStats, World, WorldSettings};
