//! A parameter outside its allowed range, named by its path in the configuration.

/// A parameter outside its allowed range, named by its path in the configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field} = {value} is invalid: allowed {allowed}")]
pub struct ParamError {
    /// Dotted path of the parameter, e.g. `machine.boom_cylinder.bore_m`.
    pub field: String,
    /// The offending value, as text.
    pub value: String,
    /// The allowed range or set, as text.
    pub allowed: String,
}
