//! `dipc recover FILE [--out FILE]`: rebuild an MCAP file whose writer was killed as a valid,
//! indexed file (`dipc_runfiles::recover`), and say what was kept and lost.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

pub fn recover(file: &Path, out: Option<&PathBuf>) -> Result<std::process::ExitCode> {
    let output = out.map(PathBuf::as_path).unwrap_or(file);
    let r = dipc_runfiles::recover::recover(file, output)?;
    print!("{}", r.describe(file, output));
    if r.already_complete && !same_file(file, output) {
        copy_intact(file, output)?;
    }
    Ok(std::process::ExitCode::SUCCESS)
}

/// `--out` names the file the next step reads: an intact input is copied there as it is, so that
/// the step finds it (the runner leaves a finalized file alone and writes nothing).
fn copy_intact(file: &Path, output: &Path) -> Result<()> {
    std::fs::copy(file, output)
        .with_context(|| format!("cannot copy `{}` to `{}`", file.display(), output.display()))?;
    println!(
        "copied it unchanged to {} (--out), as there was nothing to rebuild",
        output.display()
    );
    Ok(())
}

/// `x.mcap` and `./x.mcap` are one file: copying a file onto itself would truncate it.
fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}
