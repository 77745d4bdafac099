//! The generated types of the vendored `proto/dm_env_rpc/v1/dm_env_rpc.proto`
//! (google-deepmind/dm_env_rpc, Apache License 2.0); `google.rpc.Status` is
//! tonic-types' type.

#![allow(missing_docs, clippy::all, clippy::pedantic)]

tonic::include_proto!("dm_env_rpc.v1");

/// The encoded descriptor set, for gRPC server reflection.
pub const FILE_DESCRIPTOR_SET: &[u8] = tonic::include_file_descriptor_set!("dm_env_rpc_descriptor");
