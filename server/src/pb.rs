//! The generated protobuf and gRPC types of `proto/loadergym/v2/loadergym.proto`.

#![allow(missing_docs, clippy::all, clippy::pedantic)]

tonic::include_proto!("loadergym.v2");

/// The encoded descriptor set, for gRPC server reflection.
pub const FILE_DESCRIPTOR_SET: &[u8] = tonic::include_file_descriptor_set!("loadergym_descriptor");
