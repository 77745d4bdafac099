//! Parameter checks shared by every loader-gym crate that validates parameters (the
//! plant, the sphere solver, the controllers): `ParamError` names the parameter's
//! dotted path, the value and the allowed range, and `check` produces it.

pub mod check;
mod error;

pub use error::ParamError;
