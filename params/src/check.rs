//! Range checks used by every parameter struct's `validate`, producing errors that name the field.

use crate::ParamError;

/// Checks `lo <= value <= hi` and finiteness; `field` is the dotted path.
pub fn range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError { field: field.to_string(), value: format!("{value}"), allowed: format!("a finite number in [{lo}, {hi}]") })
    }
}

/// Checks `lo < value <= hi` (strictly positive lower bound).
pub fn positive(field: &str, value: f64, hi: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 && value <= hi {
        Ok(())
    } else {
        Err(ParamError { field: field.to_string(), value: format!("{value}"), allowed: format!("a finite number in (0, {hi}]") })
    }
}

/// Checks an ordering relation between two parameters.
pub fn less(field: &str, value: f64, other_field: &str, other: f64) -> Result<(), ParamError> {
    if value < other {
        Ok(())
    } else {
        Err(ParamError { field: field.to_string(), value: format!("{value}"), allowed: format!("less than {other_field} = {other}") })
    }
}

/// Joins a prefix and a field name into a dotted path.
pub fn path(prefix: &str, field: &str) -> String {
    if prefix.is_empty() { field.to_string() } else { format!("{prefix}.{field}") }
}
