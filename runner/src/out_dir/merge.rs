//! `dipc merge`'s work: the shard results of one plan (`dipc run --shard K/N`) put back
//! together into the `<plan>.metrics.json` the unsharded run writes (`dipc_plan::shard::merge`
//! checks that they belong together), with the runs' MCAP files hard-linked into the output
//! directory (copied when linking fails, e.g. across file systems), so that `dipc report` works
//! on it and the merged directory stays valid when the shard directories are deleted.

use std::path::{Path, PathBuf};

use dipc_plan::results::{Results, RunOutcome};

use super::{write_atomically, OutDirError};

type Result<T> = std::result::Result<T, OutDirError>;

macro_rules! bail {
    ($($arg:tt)*) => { return Err(OutDirError(format!($($arg)*))) };
}

/// What [`merge`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// The merged results file.
    pub results: PathBuf,
    pub plan: String,
    pub runs: usize,
    /// MCAP files hard-linked (or already the same file), and copied.
    pub linked: usize,
    pub copied: usize,
    /// Every run ended well and every expectation holds (`dipc merge` exits 0).
    pub success: bool,
}

/// `context` for the [`OutDirError`] of an I/O error.
fn io<T>(r: std::io::Result<T>, what: impl FnOnce() -> String) -> Result<T> {
    r.map_err(|e| OutDirError(format!("{}: {e}", what())))
}

/// Every `*.metrics.json` in `dir` (not recursive).
fn results_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = io(std::fs::read_dir(dir), || {
        format!("cannot read the directory `{}`", dir.display())
    })?
    .filter_map(|e| e.ok().map(|e| e.path()))
    .filter(|p| {
        p.file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.ends_with(".metrics.json"))
    })
    .collect();
    files.sort();
    Ok(files)
}

/// Merge the results files found in `dirs` (directories or files) into `out`, linking the runs'
/// MCAP files beside the merged results.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Merged> {
    let mut inputs = Vec::new();
    for d in dirs {
        let files = if d.is_file() {
            vec![d.clone()]
        } else {
            results_files(d)?
        };
        if files.is_empty() {
            bail!("`{}` holds no <plan>.metrics.json", d.display());
        }
        for f in files {
            let text = io(std::fs::read_to_string(&f), || {
                format!("cannot read `{}`", f.display())
            })?;
            let r = Results::from_json(&text).map_err(|e| {
                OutDirError(format!(
                    "`{}` is not a results file (schemas/results.schema.json): {e}",
                    f.display()
                ))
            })?;
            inputs.push((f, r));
        }
    }
    // A shard stopped by Ctrl-C or a kill is not finished: merged, its runs would count as
    // results. It is resumed first, in its own directory.
    for (f, r) in &inputs {
        let interrupted: Vec<&str> = r
            .runs
            .iter()
            .filter(|run| run.status == RunOutcome::Interrupted)
            .map(|run| run.name.as_str())
            .collect();
        if let Some(first) = interrupted.first() {
            let dir = f.parent().unwrap_or(Path::new("."));
            let shard = r
                .shard
                .map(|s| format!(" --shard {}/{}", s.index, s.count))
                .unwrap_or_default();
            bail!(
                "`{}` holds {} interrupted run(s) (`{first}`, …): that shard has not finished. \
                 Finish it in its own directory — `dipc run {}.dipc{shard} --resume --out {}` — \
                 then merge again",
                f.display(),
                interrupted.len(),
                r.plan,
                dir.display()
            );
        }
    }
    // Where each run's MCAP is now: relative to its results file's directory (older results
    // named it as typed: then the file name there).
    let mut sources = std::collections::BTreeMap::new();
    for (f, r) in &inputs {
        let dir = f.parent().unwrap_or(Path::new("."));
        for run in &r.runs {
            if let Some(m) = &run.mcap {
                let m = Path::new(m);
                let here = dir.join(m);
                let here = if m.is_relative() && here.is_file() {
                    here
                } else {
                    dir.join(m.file_name().unwrap_or(m.as_os_str()))
                };
                sources.insert(run.name.clone(), here);
            }
        }
    }
    let named = inputs
        .into_iter()
        .map(|(f, r)| (f.display().to_string(), r))
        .collect();
    let mut merged = dipc_plan::shard::merge(named).map_err(|e| OutDirError(e.to_string()))?;
    io(std::fs::create_dir_all(out), || {
        format!("cannot create `{}`", out.display())
    })?;
    let (mut linked, mut copied) = (0, 0);
    for run in &mut merged.runs {
        let Some(src) = sources.get(&run.name) else {
            continue;
        };
        let Some(name) = src.file_name() else {
            bail!("`{}`: an MCAP path without a file name", src.display());
        };
        let dst = out.join(name);
        // The merged results name the file beside them, as the runner does.
        let recorded = Path::new(name).display().to_string();
        if dst.exists() && same_file(src, &dst) {
            linked += 1;
        } else {
            let _ = std::fs::remove_file(&dst);
            if std::fs::hard_link(src, &dst).is_ok() {
                linked += 1;
            } else {
                io(std::fs::copy(src, &dst), || {
                    format!("cannot copy `{}` to `{}`", src.display(), dst.display())
                })?;
                copied += 1;
            }
        }
        run.mcap = Some(recorded);
    }
    let json = out.join(format!("{}.metrics.json", merged.plan));
    write_atomically(&json, &merged.to_json())?;
    Ok(Merged {
        results: json,
        plan: merged.plan.clone(),
        runs: merged.runs.len(),
        linked,
        copied,
        success: merged.success,
    })
}

#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &Path, _: &Path) -> bool {
    false
}
