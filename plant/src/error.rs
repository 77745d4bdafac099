//! Errors of the plant: invalid parameters, invalid commands, and why an episode ended.

use serde::Serialize;

pub use loader_gym_params::ParamError;

/// Errors loading a configuration file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The file holds more than the limit allows.
    #[error("{path}: larger than {limit} bytes; allowed at most {limit}")]
    TooLarge {
        /// File path.
        path: String,
        /// The limit [bytes].
        limit: u64,
    },
    /// The TOML did not parse or did not match the schema.
    #[error("invalid TOML: {0}")]
    Toml(#[from] toml::de::Error),
    /// A value parsed but is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A preset name that does not exist.
    #[error("unknown {kind} preset `{name}`: allowed {allowed}")]
    UnknownPreset {
        /// "machine" or "pile".
        kind: &'static str,
        /// The name given.
        name: String,
        /// The names that exist.
        allowed: String,
    },
}

/// A command the plant refuses; the plant's state is unchanged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("command.{field} = {value} is invalid: allowed {allowed}")]
pub struct CommandError {
    /// Command field name.
    pub field: &'static str,
    /// The offending value, as text.
    pub value: String,
    /// The allowed range.
    pub allowed: String,
}

/// Why the plant stopped simulating. Once ended, the plant refuses to step until reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum EndReason {
    /// A state variable became NaN or infinite; the episode cannot continue.
    NonFinite,
    /// A state variable left its physically possible range (e.g. the machine
    /// moved more than 100 m); this means the model diverged.
    Diverged,
}

impl std::fmt::Display for EndReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EndReason::NonFinite => write!(f, "the simulated state became non-finite"),
            EndReason::Diverged => write!(f, "the simulated state diverged out of its physical range"),
        }
    }
}

/// Stepping failed: the command was invalid, or the episode has already ended.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The command was rejected before anything was simulated.
    #[error(transparent)]
    Command(#[from] CommandError),
    /// The plant ended earlier and must be reset before stepping again.
    #[error("the episode has ended ({0}); reset the plant before stepping")]
    Ended(EndReason),
}
