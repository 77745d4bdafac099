//! The loader-gym server crate: the `loader-gym` command line and the gRPC
//! environment server. The only crate that knows gRPC.

pub mod cli;
mod convert;
pub mod gym;
pub mod pb;
pub mod registry;
mod serve;
mod service;

pub use registry::Limits;
pub use serve::{run, shutdown_signal};
pub use service::PROTOCOL_VERSION;
