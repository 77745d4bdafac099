//! Errors of env operations; a bad field's error carries its path as data beside
//! the message (which names it and the allowed range), and the server maps them to
//! gRPC status codes in one place. User input quoted in a message is cut to
//! `ECHO_CHARS` characters (`echo`), so a huge value cannot make the error itself
//! too large to send.

use loader_gym_plant::ParamError;

/// What went wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GymError {
    /// A request field is malformed or out of range: its path (`config.machine`,
    /// `actions[3]`) where one field is at fault, and the message.
    #[error("{message}")]
    InvalidArgument {
        /// The field's path in the request.
        field: Option<String>,
        /// What is wrong and what is allowed, naming the field.
        message: String,
    },
    /// The handle does not exist (never created, closed, expired, or another's).
    #[error("{0}")]
    NotFound(String),
    /// The request is valid but not now (step before reset, step on an ended env).
    #[error("{0}")]
    FailedPrecondition(String),
    /// A limit would be exceeded.
    #[error("{0}")]
    ResourceExhausted(String),
    /// The server is shutting down or cannot take the work now.
    #[error("{0}")]
    Unavailable(String),
    /// A bug: the env failed and is unusable.
    #[error("{0}")]
    Internal(String),
}

/// Characters of user input quoted in an error message.
pub const ECHO_CHARS: usize = 64;

/// `s` as quoted in an error: itself (Debug-quoted), or its first `ECHO_CHARS`
/// characters and its length.
pub fn echo(s: &str) -> String {
    let n = s.chars().count();
    if n <= ECHO_CHARS {
        format!("{s:?}")
    } else {
        let head: String = s.chars().take(ECHO_CHARS).collect();
        format!("{head:?}... ({n} characters)")
    }
}

/// Text cut to its first `n` characters (a list of allowed names can be long).
pub fn cut(s: &str, n: usize) -> String {
    match s.char_indices().nth(n) {
        None => s.to_string(),
        Some((i, _)) => format!("{}...", &s[..i]),
    }
}

impl GymError {
    /// A bad value of the request field at `field`.
    pub fn invalid(field: &str, message: impl Into<String>) -> Self {
        GymError::InvalidArgument { field: Some(field.to_string()), message: message.into() }
    }

    /// A bad request that no single field is at fault for.
    pub fn invalid_request(message: impl Into<String>) -> Self {
        GymError::InvalidArgument { field: None, message: message.into() }
    }

    /// A plant or controller parameter's error, its path under the request's `prefix`.
    pub fn param(prefix: &str, e: &ParamError) -> Self {
        let field = if prefix.is_empty() { e.field.clone() } else { format!("{prefix}.{}", e.field) };
        let message = cut(&format!("{field} = {}: allowed {}", e.value, e.allowed), 600);
        GymError::InvalidArgument { field: Some(field), message }
    }

    /// The field at fault, for an InvalidArgument that has one.
    pub fn field(&self) -> Option<&str> {
        match self {
            GymError::InvalidArgument { field, .. } => field.as_deref(),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_input_is_cut_and_a_parameter_error_keeps_its_path() {
        assert_eq!(echo("st14"), "\"st14\"");
        let long = "x".repeat(100_000);
        let e = echo(&long);
        assert!(e.len() < 120 && e.ends_with("(100000 characters)"), "{e}");
        let p = ParamError { field: "law.kp".into(), value: "-1".into(), allowed: "a finite number in [0, 1]".into() };
        let e = GymError::param("params", &p);
        assert_eq!(e.field(), Some("params.law.kp"));
        assert_eq!(e.to_string(), "params.law.kp = -1: allowed a finite number in [0, 1]");
        assert_eq!(GymError::invalid_request("no field here").field(), None);
        assert_eq!(cut("abcdef", 3), "abc...");
        assert_eq!(cut("abc", 3), "abc");
    }
}
