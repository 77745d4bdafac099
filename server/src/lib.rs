//! The loader-gym gRPC environment server: Gymnasium semantics over the episode
//! layer (`gym`), the registry of env batches, thin tonic handlers, and
//! `run(listener, shutdown, limits)`. The only crate that knows gRPC; the command
//! line that starts it lives in the root binary.

mod async_steps;
mod conn;
mod convert;
pub mod dm;
mod evaluate;
mod gate;
pub mod gym;
mod limits;
mod packed;
pub mod pb;
mod principal;
mod priority;
pub mod registry;
mod serve;
mod service;
mod state;
mod stream;
mod tokens;

pub use limits::Limits;
pub use principal::{Caller, ConnId, Principal};
pub use serve::{DEFAULT_COMPUTE_NICE, ServeConfig, ServeError, TlsFiles, run, shutdown_signal};
pub use service::PROTOCOL_VERSION;
pub use tokens::Tokens;
