//! `cargo xtask test`: every check CI runs, in order of cost — formatting, lints, the crate
//! dependencies against `ARCHITECTURE.md` (`arch.rs`), the FMUs, the Rust tests, the win64
//! binaries under wine (`cargo xtask wine`), `dipc check` over every example, the generated
//! blocks of docs/*.md against fresh runs (`cargo xtask docs --check`), the fuzz targets for a
//! fixed budget each (`cargo xtask fuzz`; required when `CI=true`), the Slurm
//! scale-out test on a private single-node cluster (tests/slurm/run.sh; required when `CI=true`),
//! then the fmpy validation suite (tests/run_python.sh).

use crate::cmd::{self, cargo, run};
use anyhow::Result;
use std::process::Command;

#[derive(clap::Args)]
pub struct Args {
    /// Skip the Python (fmpy) suite
    #[arg(long)]
    no_python: bool,
    /// Package linux64-only FMUs and skip the wine suite (for machines without the mingw-w64
    /// toolchain and wine; CI never passes it)
    #[arg(long)]
    no_win64: bool,
    /// Skip the Slurm job-array test (tests/slurm/run.sh); CI never passes it
    #[arg(long)]
    no_slurm: bool,
    /// Skip the fuzz targets (cargo xtask fuzz); CI never passes it
    #[arg(long)]
    no_fuzz: bool,
    /// Extra arguments passed to pytest (e.g. `-k plant -x`)
    #[arg(last = true)]
    pytest_args: Vec<String>,
}

pub fn run_all(args: Args) -> Result<()> {
    run(
        "cargo fmt --check",
        cargo().args(["fmt", "--all", "--", "--check"]),
    )?;
    run(
        "cargo clippy -D warnings",
        cargo().args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ]),
    )?;
    // Crate dependencies against the "must never depend on" column of ARCHITECTURE.md.
    crate::arch::check()?;
    // Module cycles and oversized files (xtask/src/tidy.rs).
    crate::tidy::run()?;
    // The runner's and the plant's integration tests load the packaged FMUs: build them first.
    // win64 is required unless opted out: CI must never pass with linux-only archives.
    let win64 = if args.no_win64 {
        eprintln!("\n!! xtask test: --no-win64: linux64-only FMUs, the wine suite is SKIPPED");
        crate::win64::Win64::Skip
    } else {
        crate::win64::Win64::Require
    };
    crate::fmu::build_tools(win64)?;
    // Release profile: shares the artifacts just built for the FMUs and dipc.
    run(
        "cargo test --workspace (release)",
        cargo().args(["test", "--workspace", "--release"]),
    )?;
    if !args.no_win64 {
        crate::wine::run_wine(crate::wine::Args::default())?;
    }
    fuzz(args.no_fuzz)?;
    let dipc = cmd::dipc_bin()?;
    // The examples name ../../target/fmu/*.fmu relative to themselves; the search path makes them
    // find the FMUs just built when the target directory is elsewhere (CARGO_TARGET_DIR, …).
    let fmu_dir = cmd::fmu_dir()?;
    let scripts = cmd::example_scripts()?;
    for script in &scripts {
        run(
            &format!("dipc check {}", script.display()),
            Command::new(&dipc)
                .arg("check")
                .arg(script)
                .arg("--fmu-path")
                .arg(&fmu_dir),
        )?;
    }
    eprintln!("\n== xtask: {} example scripts check", scripts.len());
    // The numbers docs/*.md quote, regenerated from fresh runs; fails when a doc is stale.
    crate::docs::run_docs(crate::docs::Args::ci_check())?;
    if args.no_slurm {
        eprintln!("\n!! xtask test: --no-slurm: the Slurm scale-out test is SKIPPED");
    } else {
        slurm(&dipc, &fmu_dir)?;
    }
    if !args.no_python {
        run(
            "fmpy validation suite (tests/run_python.sh)",
            Command::new("bash")
                .arg("tests/run_python.sh")
                .args(&args.pytest_args)
                .env("DIPC_BIN", &dipc)
                .env("DIPC_FMU_DIR", &fmu_dir),
        )?;
    }
    eprintln!("\n== xtask test: all checks passed");
    Ok(())
}

/// The fuzz targets (fuzz/, `cargo xtask fuzz`) for [`FUZZ_SECONDS`] each. They need nightly
/// and cargo-fuzz: without them a skip on a developer's machine, an error on CI (`CI=true`),
/// where `.ci/run` installs both.
fn fuzz(skip: bool) -> Result<()> {
    if skip {
        eprintln!("\n!! xtask test: --no-fuzz: the fuzz targets are SKIPPED");
        return Ok(());
    }
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    if let Err(e) = crate::fuzz::check_tools() {
        if ci {
            return Err(e.context("the fuzz targets are required on CI (CI=true)"));
        }
        eprintln!("\n!! xtask test: the fuzz targets are SKIPPED: {e:#}");
        return Ok(());
    }
    crate::fuzz::run_fuzz(crate::fuzz::Args {
        seconds: FUZZ_SECONDS,
        seed: Some(FUZZ_SEED),
        ..Default::default()
    })
}

/// Seconds per fuzz target in `cargo xtask test`: CI's budget (five targets; `cargo xtask fuzz`
/// alone defaults to longer runs).
const FUZZ_SECONDS: u64 = 30;

/// libFuzzer's seed in `cargo xtask test` (`cargo xtask fuzz --seed 1` starts the same way).
const FUZZ_SEED: u64 = 1;

/// tests/slurm/run.sh: a real single-node Slurm cluster runs a sharded sweep. It exits 77 when it
/// cannot run here (no slurm-wlm/munge, not root): a skip on a developer's machine, an error on
/// CI (`CI=true`), where `.ci/run` installs them.
fn slurm(dipc: &std::path::Path, fmu_dir: &std::path::Path) -> Result<()> {
    eprintln!("\n== xtask: Slurm job-array test (tests/slurm/run.sh)");
    let status = Command::new("bash")
        .arg("tests/slurm/run.sh")
        .current_dir(cmd::workspace_root())
        .env("DIPC", dipc)
        .env("DIPC_FMU_DIR", fmu_dir)
        .status()?;
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    match status.code() {
        Some(0) => Ok(()),
        Some(77) if !ci => {
            eprintln!(
                "!! xtask test: the Slurm test is SKIPPED (see above; `apt-get install slurm-wlm \
                 munge` and run as root to include it, or pass --no-slurm to silence this)"
            );
            Ok(())
        }
        Some(77) => anyhow::bail!(
            "the Slurm test could not run, but it is required on CI (CI=true): .ci/run installs \
             slurm-wlm and munge and runs as root"
        ),
        _ => anyhow::bail!("the Slurm test failed ({status})"),
    }
}
