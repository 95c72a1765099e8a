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
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use dipc_plan::results::{Results, RunResult};
use dipc_plan::Plan;

use crate::exec::{journal_path, mcap_file_name, JournalLine};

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
            let path = out_dir.join(mcap_file_name(plan, run));
            if mcap_finalized(&path, &run.name, r.status.label()).is_err() {
                continue;
            }
            r.mcap = Some(path.display().to_string());
        }
        done.insert(run.name.clone(), r);
    }
    Ok(done)
}

/// `Ok` when `path` is a finalized MCAP file of run `run_name` that ended with `status`; else why
/// not. Reads the footer, the summary section and the `dipc.run` metadata record only.
pub fn mcap_finalized(path: &Path, run_name: &str, status: &str) -> Result<(), String> {
    let mut f = std::fs::File::open(path).map_err(|e| format!("cannot open: {e}"))?;
    let len = f.metadata().map_err(|e| e.to_string())?.len();
    let magic = mcap::MAGIC;
    // footer record: opcode, u64 length (20), summary start, summary offset start, crc
    const FOOTER_RECORD: u64 = 1 + 8 + 8 + 8 + 4;
    let tail_len = FOOTER_RECORD + magic.len() as u64;
    if len < magic.len() as u64 + tail_len {
        return Err("too short to hold a footer".into());
    }
    let mut head = [0u8; 8];
    f.read_exact(&mut head).map_err(|e| e.to_string())?;
    if head != magic {
        return Err("not an MCAP file".into());
    }
    let mut tail = vec![0u8; tail_len as usize];
    f.seek(SeekFrom::Start(len - tail_len))
        .and_then(|_| f.read_exact(&mut tail))
        .map_err(|e| e.to_string())?;
    if &tail[FOOTER_RECORD as usize..] != magic || tail[0] != 0x02 {
        return Err("no footer: the file was not finalized".into());
    }
    let u64_at = |b: &[u8], i: usize| u64::from_le_bytes(b[i..i + 8].try_into().expect("8 bytes"));
    let summary_start = u64_at(&tail, 9);
    let footer_start = len - tail_len;
    if summary_start == 0 || summary_start >= footer_start {
        return Err("no summary section".into());
    }
    let mut summary = vec![0u8; (footer_start - summary_start) as usize];
    f.seek(SeekFrom::Start(summary_start))
        .and_then(|_| f.read_exact(&mut summary))
        .map_err(|e| e.to_string())?;
    let mut run_index = None;
    for rec in mcap::read::LinearReader::sans_magic(&summary) {
        match rec.map_err(|e| format!("bad summary: {e}"))? {
            mcap::records::Record::MetadataIndex(i) if i.name == "dipc.recovered" => {
                return Err("rebuilt by `dipc recover`: the end of the run is missing".into())
            }
            mcap::records::Record::MetadataIndex(i) if i.name == "dipc.run" => run_index = Some(i),
            _ => {}
        }
    }
    let idx = run_index.ok_or("no dipc.run metadata")?;
    if idx.offset.saturating_add(idx.length) > summary_start || idx.length < 9 {
        return Err("the dipc.run metadata index points outside the data".into());
    }
    let mut rec = vec![0u8; idx.length as usize];
    f.seek(SeekFrom::Start(idx.offset))
        .and_then(|_| f.read_exact(&mut rec))
        .map_err(|e| e.to_string())?;
    let md = match mcap::parse_record(rec[0], &rec[9..]) {
        Ok(mcap::records::Record::Metadata(m)) => m,
        _ => return Err("the dipc.run metadata record does not parse".into()),
    };
    let field = |k: &str| md.metadata.get(k).map(String::as_str).unwrap_or("");
    if field("run_name") != run_name {
        return Err(format!("the file is of run `{}`", field("run_name")));
    }
    if field("status") != status {
        return Err(format!("the file says status `{}`", field("status")));
    }
    Ok(())
}
