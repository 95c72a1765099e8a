//! `cargo xtask <command>`: project automation that would otherwise be shell scripts.
//!
//! Each subcommand lives in its own module with an `Args` struct and a `run` function; `main`
//! only parses and dispatches: `fmu` packages the FMUs (linux64, and win64 when `win64` finds
//! the cross toolchain), `test` runs every check CI runs, `demo` runs the paper's experiments
//! and writes the report, `robustness` runs the robustness study, `bench` runs the benchmarks, `wine` tests the win64 binaries under
//! wine, `docs` regenerates the numbers the docs quote, `fuzz` runs the fuzz targets, `tidy`
//! checks the code's shape (module cycles, file sizes). `cmd` holds the process and directory helpers every module uses; it uses none of them.

use clap::{Parser, Subcommand};

mod arch;
mod bench;
mod cmd;
mod demo;
mod docs;
mod fmu;
mod fuzz;
#[cfg(test)]
mod links;
mod robustness;
mod test;
mod tidy;
mod win64;
mod wine;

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
    /// Run every check CI runs: fmt, clippy, Rust tests, `dipc check` on examples, the fmpy suite
    Test(test::Args),
    /// Build everything, run the paper's experiments into out/ and write out/report.md
    Demo(demo::Args),
    /// Run the benchmarks (release) and print ratios against baselines measured in the same run
    Bench(bench::Args),
    /// Run the robustness study (docs/robustness.md) into out/robustness/ and write its report
    Robustness(robustness::Args),
    /// Test the win64 DLLs under wine: their C-ABI suites, and a closed loop equal to linux64's
    Wine(wine::Args),
    /// Rewrite the generated blocks of docs/*.md from fresh results (`--check`: fail when stale)
    Docs(docs::Args),
    /// Run the fuzz targets (fuzz/, cargo-fuzz on nightly) for a fixed time budget each
    Fuzz(fuzz::Args),
    /// The code-shape checks of `cargo xtask test`: crate dependencies against ARCHITECTURE.md,
    /// no module cycles, no oversized file
    Tidy,
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Fmu(args) => fmu::run(args),
        Command::Test(args) => test::run_all(args),
        Command::Demo(args) => demo::run_demo(args),
        Command::Bench(args) => bench::run_bench(args),
        Command::Robustness(args) => robustness::run_robustness(args),
        Command::Wine(args) => wine::run_wine(args),
        Command::Docs(args) => docs::run_docs(args),
        Command::Fuzz(args) => fuzz::run_fuzz(args),
        Command::Tidy => arch::check().and_then(|()| tidy::run()),
    }
}
