//! `dipc merge DIR... --out DIR`: the shard results of one plan (`dipc run --shard K/N`) put back
//! together into the `<plan>.metrics.json` the unsharded run writes (`dipc_plan::shard::merge`
//! checks that they belong together), with the runs' MCAP files hard-linked into the output
//! directory (copied when linking fails, e.g. across file systems), so that `dipc report` works
//! on it and the merged directory stays valid when the shard directories are deleted.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use dipc_plan::results::{Results, RunOutcome};

/// Every `*.metrics.json` in `dir` (not recursive).
fn results_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read the directory `{}`", dir.display()))?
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

pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<std::process::ExitCode> {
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
            let text = std::fs::read_to_string(&f)
                .with_context(|| format!("cannot read `{}`", f.display()))?;
            let r = Results::from_json(&text).with_context(|| {
                format!(
                    "`{}` is not a results file (schemas/results.schema.json)",
                    f.display()
                )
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
    let mut merged = dipc_plan::shard::merge(named)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let (mut linked, mut copied) = (0, 0);
    for run in &mut merged.runs {
        let Some(src) = sources.get(&run.name) else {
            continue;
        };
        let name = src
            .file_name()
            .context("an MCAP path without a file name")?;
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
                std::fs::copy(src, &dst).with_context(|| {
                    format!("cannot copy `{}` to `{}`", src.display(), dst.display())
                })?;
                copied += 1;
            }
        }
        run.mcap = Some(recorded);
    }
    let json = out.join(format!("{}.metrics.json", merged.plan));
    write_atomically(&json, &merged.to_json())?;
    println!(
        "merged {} runs of plan `{}` into {} ({} MCAP file(s) linked, {} copied)",
        merged.runs.len(),
        merged.plan,
        json.display(),
        linked,
        copied
    );
    Ok(if merged.success {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::from(1)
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

/// Write via a temporary file and a rename, so that a kill leaves the old file or the new one.
pub fn write_atomically(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_file_name(format!(
        ".{}.tmp",
        path.file_name().unwrap_or_default().to_string_lossy()
    ));
    std::fs::write(&tmp, text).with_context(|| format!("cannot write `{}`", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write `{}`", path.display()))
}
