//! What the agent does in an episode.

/// The task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    /// The agent digs; the ALC enters, breaks out and weighs.
    Dig,
    /// The agent does everything from the start position.
    Full,
}
