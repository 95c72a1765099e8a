//! `dipc recover FILE [--out FILE]`: rebuild an MCAP file whose writer was killed as a valid,
//! indexed file (`dipc_runner::recover`), and say what was kept and lost.

use std::path::{Path, PathBuf};

use anyhow::Result;

pub fn recover(file: &Path, out: Option<&PathBuf>) -> Result<std::process::ExitCode> {
    let output = out.map(PathBuf::as_path).unwrap_or(file);
    let r = dipc_runner::recover::recover(file, output)?;
    print!("{}", r.describe(file, output));
    Ok(std::process::ExitCode::SUCCESS)
}
