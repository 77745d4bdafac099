//! Compiles `proto/` with protox (pure Rust, no system protoc) into tonic code, and
//! keeps the encoded descriptor sets for gRPC server reflection: loader-gym's own
//! protocol, and the vendored dm_env_rpc v1 (whose `google.rpc.Status` is
//! tonic-types' generated type).

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let proto_dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../proto");
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR")?);
    let fds = protox::compile(["loadergym/v3/loadergym.proto"], [&proto_dir])?;
    std::fs::write(out.join("loadergym_descriptor.bin"), prost::Message::encode_to_vec(&fds))?;
    tonic_prost_build::configure().compile_fds(fds)?;
    let dm = protox::compile(["dm_env_rpc/v1/dm_env_rpc.proto"], [&proto_dir])?;
    std::fs::write(out.join("dm_env_rpc_descriptor.bin"), prost::Message::encode_to_vec(&dm))?;
    tonic_prost_build::configure().extern_path(".google.rpc", "::tonic_types::pb").build_client(true).compile_fds(dm)?;
    // The files themselves: a directory's own mtime misses an edit inside a subfolder.
    for f in ["loadergym/v3/loadergym.proto", "dm_env_rpc/v1/dm_env_rpc.proto"] {
        println!("cargo:rerun-if-changed={}", proto_dir.join(f).display());
    }
    println!("cargo:rerun-if-changed={}", proto_dir.display());
    Ok(())
}
