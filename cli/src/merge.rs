//! `dipc merge DIR... --out DIR`: the shard results of one plan put back together
//! (`dipc_runner::out_dir::merge`); this prints what was merged and sets the exit code.

use std::path::{Path, PathBuf};

use anyhow::Result;

pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<std::process::ExitCode> {
    let m = dipc_runner::out_dir::merge::merge(dirs, out)?;
    println!(
        "merged {} runs of plan `{}` into {} ({} MCAP file(s) linked, {} copied)",
        m.runs,
        m.plan,
        m.results.display(),
        m.linked,
        m.copied
    );
    Ok(if m.success {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::from(1)
    })
}
