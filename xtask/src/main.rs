//! `cargo xtask <command>`: project automation that would otherwise be shell scripts.
//!
//! Each subcommand lives in its own module with an `Args` struct and a `run` function; `main`
//! only parses and dispatches. Planned: `test`, `demo`, `bench` (added by their owners).

use clap::{Parser, Subcommand};

mod fmu;

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "Project automation for the DIPC toolchain"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build the FMU cdylibs and package them as target/fmu/<modelIdentifier>.fmu
    Fmu(fmu::Args),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Fmu(args) => fmu::run(args),
    }
}
