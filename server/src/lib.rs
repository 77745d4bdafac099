//! The loader-gym server crate: the `loader-gym` command line, and the only crate
//! that will know gRPC (the environment server lands with its own issue).

pub mod cli;
