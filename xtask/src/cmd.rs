//! Small helpers to run the project's own tools as child processes, echoing what runs.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace root (xtask lives one level below it).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask is inside the workspace")
        .to_path_buf()
}

pub fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

/// Run `cmd` in the workspace root with inherited stdio; fail with `what` if it exits non-zero.
pub fn run(what: &str, cmd: &mut Command) -> Result<()> {
    eprintln!("\n== xtask: {what}");
    let status = cmd
        .current_dir(workspace_root())
        .status()
        .with_context(|| format!("could not start: {what}"))?;
    if !status.success() {
        bail!("{what} failed ({status})");
    }
    Ok(())
}

/// The release `dipc` binary, built by [`build_tools`].
pub fn dipc_bin() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"));
    target.join("release").join("dipc")
}

/// Package the FMUs (release) and build the release `dipc`.
pub fn build_tools() -> Result<()> {
    run(
        "package the FMUs (cargo xtask fmu)",
        cargo().args(["run", "--quiet", "--package", "xtask", "--", "fmu"]),
    )?;
    run(
        "build the dipc CLI (release)",
        cargo().args([
            "build",
            "--release",
            "--package",
            "dipc-runner",
            "--bin",
            "dipc",
        ]),
    )
}

/// Every `.dipc` script under `examples/`, sorted.
pub fn example_scripts() -> Result<Vec<PathBuf>> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
        for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
            let path = entry?.path();
            if path.is_dir() {
                walk(&path, out)?;
            } else if path.extension().is_some_and(|e| e == "dipc") {
                out.push(path);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(&workspace_root().join("examples"), &mut out)?;
    out.sort();
    Ok(out)
}
