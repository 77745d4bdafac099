//! The generated protobuf and gRPC types of `proto/loadergym/v3/loadergym.proto`.

#![allow(missing_docs, clippy::all, clippy::pedantic)]

tonic::include_proto!("loadergym.v3");

/// The encoded descriptor set, for gRPC server reflection.
pub const FILE_DESCRIPTOR_SET: &[u8] = tonic::include_file_descriptor_set!("loadergym_descriptor");
