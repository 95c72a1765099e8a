//! `dipc run --resume`: which runs of a plan an earlier execution into the same output directory
//! completed, so they are not executed again.
//!
//! The record of finished runs is `<plan>.metrics.json` (written when a whole execution ends) and
//! the journal `<plan>.runs.jsonl` (one line per run as it finishes, so a shard killed midway
//! still leaves the runs it completed); later entries win. A run counts as done when its recorded
//! status is `ok` or `terminated` (an FMU's termination request is deterministic: running again
//! gives the same) and, when it wrote an MCAP file, that file is finalized: it ends with a footer
//! pointing to a summary section whose metadata index leads to the run's `dipc.run` record with
//! the same run name and status, and no `dipc.recovered` record (a file rebuilt by `dipc recover`
//! misses the end of the run). Only the footer and the summary are read, not the data. A
//! recorded run with no MCAP file (`mcap: null`) is judged by its results alone: the runner
//! records no file only when none was asked for, since a run whose file failed is `failed`.
//! Records of another plan (content hash) are refused rather than mixed in.

use std::collections::BTreeMap;
use std::path::Path;

use dipc_plan::results::{Results, RunResult};
use dipc_plan::Plan;

use crate::out_dir::{journal_path, JournalLine};
use dipc_runfiles::mcap_finalized;

/// The runs recorded as done in `out_dir`, by name, their `mcap` set to the file checked.
pub fn completed_runs(
    plan: &Plan,
    out_dir: &Path,
    plan_hash: &str,
) -> Result<BTreeMap<String, RunResult>, String> {
    let mut recorded: BTreeMap<String, RunResult> = BTreeMap::new();
    let other_plan = |file: &Path, theirs: &str| {
        format!(
            "`{}` holds results of another plan (hash {theirs}, this plan {plan_hash}): use \
             another --out, or remove the old results to start over",
            file.display()
        )
    };
    let metrics = crate::out_dir::results_path(plan, out_dir);
    // A missing or unreadable results file (killed while writing it) only means that the
    // journal must tell.
    if let Ok(text) = std::fs::read_to_string(&metrics) {
        if let Ok(r) = Results::from_json(&text) {
            if r.plan_hash != plan_hash {
                return Err(other_plan(&metrics, &r.plan_hash));
            }
            for run in r.runs {
                recorded.insert(run.name.clone(), run);
            }
        }
    }
    let journal = journal_path(plan, out_dir);
    if let Ok(text) = std::fs::read_to_string(&journal) {
        // A line cut short by a kill does not parse and is skipped.
        for line in text.lines() {
            let Ok(l) = serde_json::from_str::<JournalLine>(line) else {
                continue;
            };
            if l.plan_hash != plan_hash {
                return Err(other_plan(&journal, &l.plan_hash));
            }
            recorded.insert(l.run.name.clone(), l.run);
        }
    }
    let mut done = BTreeMap::new();
    for run in &plan.runs {
        let Some(mut r) = recorded.remove(&run.name) else {
            continue;
        };
        if !r.status.ran_to_its_end() {
            continue;
        }
        if r.mcap.is_some() {
            let path = out_dir.join(plan.mcap_file_name(run));
            if mcap_finalized(&path, &run.name, r.status.label()).is_err() {
                continue;
            }
            r.mcap = Some(path.display().to_string());
        }
        done.insert(run.name.clone(), r);
    }
    Ok(done)
}
