//! Errors of env operations, each with the field and the allowed range; the server
//! maps them to gRPC status codes in one place.

/// What went wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GymError {
    /// A request field is malformed or out of range.
    #[error("{0}")]
    InvalidArgument(String),
    /// The handle does not exist (never created, closed, or expired).
    #[error("{0}")]
    NotFound(String),
    /// The request is valid but not now (step before reset, step on an ended env).
    #[error("{0}")]
    FailedPrecondition(String),
    /// A limit would be exceeded.
    #[error("{0}")]
    ResourceExhausted(String),
    /// A bug: the env failed and is unusable.
    #[error("{0}")]
    Internal(String),
}
