//! The files of an output directory and who owns them: their names, the atomic write of a
//! results file ([`write_atomically`]), and merging shards' directories into one ([`merge`]).
//!
//! One directory may hold the results of several experiments (`cargo xtask demo` puts all of
//! its plans in `out/`): each plan has its `<plan>.metrics.json`, its journal
//! `<plan>.runs.jsonl` and the MCAP files its `log` pattern names ([`dipc_plan::Plan::mcap_file_name`],
//! by default after the plan). [`check_claim`] runs before an execution writes anything and
//! refuses to let it replace what belongs to other results, instead of overwriting them silently:
//! an MCAP file another plan wrote (its `dipc.origin` record, [`RunOrigin`], or another plan's
//! results naming it), or the results of another shard of the same plan.

use std::path::{Path, PathBuf};

use dipc_plan::results::Results;
use dipc_plan::shard::Shard;
use dipc_plan::Plan;

use dipc_runfiles::RunOrigin;

pub mod merge;

/// A file of an output directory could not be read or written, or results do not fit together
/// (the message names the file and the way out).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct OutDirError(pub String);

/// Write via a temporary file and a rename, so that a kill leaves the old file or the new one
/// (`--resume` after a kill must find one or the other, never half).
pub fn write_atomically(path: &Path, text: &str) -> Result<(), OutDirError> {
    let tmp = path.with_file_name(format!(
        ".{}.tmp",
        path.file_name().unwrap_or_default().to_string_lossy()
    ));
    std::fs::write(&tmp, text)
        .map_err(|e| OutDirError(format!("cannot write `{}`: {e}", tmp.display())))?;
    std::fs::rename(&tmp, path)
        .map_err(|e| OutDirError(format!("cannot write `{}`: {e}", path.display())))
}

/// `<plan>.metrics.json` in `dir`.
pub fn results_path(plan: &Plan, dir: &Path) -> PathBuf {
    dir.join(format!("{}.metrics.json", plan.name))
}

/// One line of the journal: a finished run's result, with the hash of the plan it belongs to.
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct JournalLine {
    pub plan_hash: String,
    pub run: dipc_plan::results::RunResult,
}

/// The journal of finished runs, `<plan>.runs.jsonl` in `dir`: one JSON line per run.
pub fn journal_path(plan: &Plan, dir: &Path) -> PathBuf {
    dir.join(format!("{}.runs.jsonl", plan.name))
}

/// How a shard reads in a message: `shard 1/4`, or `the whole plan`.
fn shard_text(shard: Option<(usize, usize)>) -> String {
    match shard {
        Some((index, count)) if count > 1 => format!("shard {index}/{count}"),
        _ => "the whole plan".into(),
    }
}

/// `Err` with the reason and the way out when executing runs `selected` of `plan` (content hash
/// `plan_hash`, slice `shard`) into `dir` would replace files that belong to other results.
/// Results of an earlier execution of the same plan and slice are not in the way: they are
/// resumed (`--resume`) or replaced by this execution, which is what running again means.
pub fn check_claim(
    plan: &Plan,
    dir: &Path,
    plan_hash: &str,
    shard: Option<Shard>,
    selected: &[usize],
) -> Result<(), String> {
    let ours = shard.filter(|s| s.count > 1).map(|s| (s.index, s.count));
    let own_dir =
        "run (or --resume) each shard into its own directory, the --out it first ran with";
    // Another shard of this plan recorded here: its results would be replaced.
    let results_file = results_path(plan, dir);
    if let Some(r) = read_results(&results_file) {
        let theirs = r.shard.filter(|s| s.count > 1).map(|s| (s.index, s.count));
        if r.plan_hash == plan_hash && theirs != ours {
            return Err(format!(
                "`{}` holds the results of {} of this plan, and this is {}: they would be \
                 replaced; {own_dir}",
                results_file.display(),
                shard_text(theirs),
                shard_text(ours)
            ));
        }
    }
    // The journal tells the same of a shard killed before it wrote its results.
    let journal = journal_path(plan, dir);
    if let Ok(text) = std::fs::read_to_string(&journal) {
        let mine: Vec<&str> = selected
            .iter()
            .map(|&i| plan.runs[i].name.as_str())
            .collect();
        let foreign: Vec<String> = text
            .lines()
            .filter_map(|l| serde_json::from_str::<JournalLine>(l).ok())
            .filter(|l| l.plan_hash == plan_hash && !mine.contains(&l.run.name.as_str()))
            .map(|l| l.run.name)
            .collect();
        if let Some(first) = foreign.first() {
            return Err(format!(
                "`{}` records {} run(s) that {} does not execute (`{first}`, …): another shard \
                 of this plan ran here, and its record would be lost; {own_dir}",
                journal.display(),
                foreign.len(),
                shard_text(ours)
            ));
        }
    }
    // MCAP files of other plans at the paths this execution writes.
    let named_by_others = other_plans_files(plan, dir);
    for &i in selected {
        let name = plan.mcap_file_name(&plan.runs[i]);
        let path = dir.join(&name);
        if !plan.logging.writes_file() || !path.exists() {
            continue;
        }
        let owner = match RunOrigin::read_file(&path) {
            Some(o) if o.plan != plan.name => Some(format!("run `{}` of plan `{}`", o.run, o.plan)),
            Some(_) => None,
            None => named_by_others
                .iter()
                .find(|(_, file)| *file == Path::new(&name))
                .map(|(other, _)| format!("a run of plan `{other}`")),
        };
        if let Some(owner) = owner {
            return Err(format!(
                "`{}` holds {owner}, and plan `{}` would overwrite it: give this experiment \
                 its own --out, or its own file names (`log to \"{}-{{run}}.mcap\"`; without \
                 `log to`, files are named after the plan)",
                path.display(),
                plan.name,
                plan.name
            ));
        }
    }
    Ok(())
}

/// The results file at `path`, if there is one that parses.
fn read_results(path: &Path) -> Option<Results> {
    let text = std::fs::read_to_string(path).ok()?;
    Results::from_json(&text).ok()
}

/// (plan, MCAP path relative to `dir`) of every run that the other plans' results in `dir` name.
fn other_plans_files(plan: &Plan, dir: &Path) -> Vec<(String, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for path in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        let is_results = path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.ends_with(".metrics.json"));
        let Some(r) = is_results.then(|| read_results(&path)).flatten() else {
            continue;
        };
        if r.plan == plan.name {
            continue;
        }
        for m in r.runs.iter().filter_map(|run| run.mcap.as_deref()) {
            let m = Path::new(m);
            // Older results name their files as typed (`out/x.mcap`): compare within `dir`.
            let relative = m.strip_prefix(dir).unwrap_or(m);
            let relative = if relative.is_absolute() {
                relative.file_name().map(PathBuf::from)
            } else {
                Some(relative.to_path_buf())
            };
            out.extend(relative.map(|f| (r.plan.clone(), f)));
        }
    }
    out
}
