//! The `loader-gym` binary: parses the command line and hands over to the server crate.

fn main() -> anyhow::Result<()> {
    loader_gym_server::cli::main()
}
