//! Errors of env operations, each with the field and the allowed range; the server
//! maps them to gRPC status codes in one place. User input quoted in a message is
//! cut to `ECHO_CHARS` characters (`echo`), so a huge value cannot make the error
//! itself too large to send.

/// What went wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GymError {
    /// A request field is malformed or out of range.
    #[error("{0}")]
    InvalidArgument(String),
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

/// The field an InvalidArgument message names: its text up to the first " = ",
/// ": " or " (" (messages read "config.machine = ...: allowed ...").
pub fn field_of(message: &str) -> Option<&str> {
    let end = [" = ", ": ", " ("].iter().filter_map(|sep| message.find(sep)).min()?;
    let field = &message[..end];
    (!field.is_empty() && !field.contains(' ')).then_some(field)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_input_is_cut_and_fields_are_found() {
        assert_eq!(echo("st14"), "\"st14\"");
        let long = "x".repeat(100_000);
        let e = echo(&long);
        assert!(e.len() < 120 && e.ends_with("(100000 characters)"), "{e}");
        assert_eq!(field_of("config.machine = \"cat\": allowed r520s, st14"), Some("config.machine"));
        assert_eq!(field_of("actions[1] (env 1, bucket_valve) = NaN: allowed"), Some("actions[1]"));
        assert_eq!(field_of("params[\"kp\"]: law.law.kp = -1 is invalid"), Some("params[\"kp\"]"));
        assert_eq!(field_of("no field here"), None);
        assert_eq!(cut("abcdef", 3), "abc...");
        assert_eq!(cut("abc", 3), "abc");
    }
}
