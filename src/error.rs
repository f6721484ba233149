//! Errors of the Rust API. The C layer maps each kind to one `ScStatus`.

use std::fmt;

/// What kind of failure an [`Error`] is; one-to-one with the C status codes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// A count, index list, value or enum out of range, or not finite.
    InvalidArgument,
    /// Element buffer contents: an index out of range, a repeated index, a degenerate element.
    InvalidMesh,
    /// An unknown, removed or foreign body.
    InvalidHandle,
    /// The step did not converge (after splitting); the world is unchanged.
    SolverFailed,
    /// A bug.
    Internal,
    /// The host's interrupt callback stopped the step; the world is unchanged.
    Interrupted,
}

/// An error with a message that names the argument, index and value at fault.
#[derive(Clone, Debug, PartialEq)]
pub struct Error {
    pub kind: ErrorKind,
    pub message: String,
}

impl Error {
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Error { kind, message: message.into() }
    }
    pub fn invalid_argument(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::InvalidArgument, message)
    }
    pub fn invalid_mesh(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::InvalidMesh, message)
    }
    pub fn invalid_handle(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::InvalidHandle, message)
    }
    pub fn solver_failed(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::SolverFailed, message)
    }
    pub fn internal(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Internal, message)
    }
    pub fn interrupted(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Interrupted, message)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}: {}", self.kind, self.message)
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;

/// Checks that every point is finite; the message names `what` and the first bad index.
pub fn check_finite_points(what: &str, points: &[crate::math::Vec3]) -> Result<()> {
    match points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        None => Ok(()),
        Some(i) => {
            let p = points[i];
            Err(Error::invalid_argument(format!("{what}[{i}] = ({}, {}, {}) is not finite", p.x, p.y, p.z)))
        }
    }
}

/// The message of a caught panic's payload.
pub fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(a panic without a message)".to_string()
    }
}
