//! A component of an observation or action space: name, unit and bounds.

/// One component of a space.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Name.
    pub name: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
}
