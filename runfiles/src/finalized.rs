//! Is a run file finished? A run file is finalized when it ends with a footer pointing to a
//! summary section whose metadata index leads to its `dipc.run` record, and it was not rebuilt by
//! `dipc recover` (no `dipc.recovered` record). Only the footer, the summary and that one record
//! are read, not the data, so `dipc run --resume` can judge a large output directory quickly.

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use crate::layout::{RECOVERED_METADATA, RUN_METADATA};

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
    // Framed here, only the metadata indexes parsed: mcap 0.26's `parse_record`, which its
    // LinearReader calls on every record, panics on a short Attachment.
    let mut rest = &summary[..];
    while !rest.is_empty() {
        let body = rest
            .get(1..9)
            .and_then(|l| usize::try_from(u64::from_le_bytes(l.try_into().ok()?)).ok())
            .and_then(|len| rest.get(9..9usize.checked_add(len)?))
            .ok_or("bad summary: a record runs past its end")?;
        if rest[0] == mcap::records::op::METADATA_INDEX {
            match mcap::parse_record(rest[0], body) {
                Ok(mcap::records::Record::MetadataIndex(i)) if i.name == RECOVERED_METADATA => {
                    return Err("rebuilt by `dipc recover`: the end of the run is missing".into())
                }
                Ok(mcap::records::Record::MetadataIndex(i)) if i.name == RUN_METADATA => {
                    run_index = Some(i)
                }
                Ok(_) => {}
                Err(e) => return Err(format!("bad summary: {e}")),
            }
        }
        rest = &rest[9 + body.len()..];
    }
    let idx = run_index.ok_or("no dipc.run metadata")?;
    if idx.offset.saturating_add(idx.length) > summary_start || idx.length < 9 {
        return Err("the dipc.run metadata index points outside the data".into());
    }
    let mut rec = vec![0u8; idx.length as usize];
    f.seek(SeekFrom::Start(idx.offset))
        .and_then(|_| f.read_exact(&mut rec))
        .map_err(|e| e.to_string())?;
    if rec[0] != mcap::records::op::METADATA {
        return Err("the dipc.run metadata index does not point at a metadata record".into());
    }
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
