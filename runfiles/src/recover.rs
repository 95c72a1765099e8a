//! `dipc recover FILE`: rebuild a valid, indexed MCAP file from one whose writer was killed
//! (SIGKILL, preemption, power loss).
//!
//! Such a file holds the header, the chunks completed before the kill (each followed by its
//! message indexes), and perhaps a record cut short (the runner's writer writes a chunk whole;
//! other writers, the `mcap` crate's among them, leave a chunk whose record length is still a
//! placeholder); no data-end record, summary or footer, so indexed readers refuse it. The
//! runner writes `/log`, the metadata and the summary only when a run ends, so these are missing
//! too. [`recover`] walks the top-level records by their framing (opcode, u64 length, body),
//! keeps every record that is whole — schemas, channels and messages out of each complete chunk
//! (whose decompression must succeed), metadata and attachments outside chunks — stops at the
//! first record that is cut short or does not parse, and writes everything kept, in order, with
//! the same schema and channel ids, into a new file with chunks, message indexes and a summary
//! (`mcap::Writer`). A `dipc.recovered` metadata record says where the file was cut and what was
//! lost, so that `dipc run --resume` never takes a recovered file for a finished run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Record};

use crate::layout::{RECOVERED_METADATA, RUN_METADATA};

/// What a recovery kept and lost.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovery {
    /// The input was already a finalized MCAP file (footer and summary): nothing was written.
    pub already_complete: bool,
    pub messages: u64,
    pub chunks: u64,
    pub channels: usize,
    pub metadata: Vec<String>,
    /// `log_time` of the last message kept, ns.
    pub last_log_time: Option<u64>,
    /// Bytes at the end of the input that were dropped (an unfinished chunk or record).
    pub lost_bytes: u64,
    /// Offset of the first record that was not kept (the input's length when none was lost).
    pub cut_at: u64,
    /// Why reading stopped there.
    pub stop_reason: String,
}

impl Recovery {
    /// What people are told.
    pub fn describe(&self, input: &Path, output: &Path) -> String {
        if self.already_complete {
            return format!(
                "{}: already a finalized MCAP file (footer and summary), nothing to do\n",
                input.display()
            );
        }
        let t = self
            .last_log_time
            .map(|t| format!("{} s", t as f64 / 1e9))
            .unwrap_or_else(|| "-".into());
        let mut s = format!(
            "{}: kept {} messages on {} channels from {} complete chunks (last at t = {t}) and {} \
             metadata record(s); wrote {}\n",
            input.display(),
            self.messages,
            self.channels,
            self.chunks,
            self.metadata.len(),
            output.display()
        );
        s.push_str(&format!(
            "lost: {} bytes from offset {} ({}), and whatever the run would have written at its \
             end",
            self.lost_bytes, self.cut_at, self.stop_reason
        ));
        if !self.metadata.iter().any(|m| m == RUN_METADATA) {
            s.push_str(
                " (the /log messages and the dipc.run, dipc.experiment and dipc.fmu.* metadata)",
            );
        }
        s.push('\n');
        s
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RecoverError {
    #[error("cannot read `{}`", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("`{}` is not an MCAP file (no magic bytes at its start)", path.display())]
    NotMcap { path: PathBuf },
    #[error("cannot write `{}`", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("writing `{}`", path.display())]
    Mcap {
        path: PathBuf,
        source: mcap::McapError,
    },
}

/// One whole record kept from the input, in file order.
enum Kept {
    Schema(u16, String, String, Vec<u8>),
    Channel(mcap::records::Channel),
    Message(MessageHeader, Vec<u8>),
    Metadata(mcap::records::Metadata),
    Attachment(mcap::records::AttachmentHeader, Vec<u8>),
}

/// Rebuild `input` into `output` (which may be the same path: the new file is written beside it
/// and renamed over it). A finalized input is left alone.
pub fn recover(input: &Path, output: &Path) -> Result<Recovery, RecoverError> {
    let bytes = std::fs::read(input).map_err(|e| RecoverError::Read {
        path: input.to_path_buf(),
        source: e,
    })?;
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(RecoverError::NotMcap {
            path: input.to_path_buf(),
        });
    }
    if finalized_summary(&bytes) {
        return Ok(Recovery {
            already_complete: true,
            messages: 0,
            chunks: 0,
            channels: 0,
            metadata: vec![],
            last_log_time: None,
            lost_bytes: 0,
            cut_at: bytes.len() as u64,
            stop_reason: String::new(),
        });
    }
    let (kept, chunks, cut_at, stop_reason) = scan(&bytes);
    let mut r = Recovery {
        already_complete: false,
        messages: 0,
        chunks,
        channels: 0,
        metadata: vec![],
        last_log_time: None,
        lost_bytes: bytes.len() as u64 - cut_at,
        cut_at,
        stop_reason,
    };
    let tmp = output.with_file_name(format!(
        ".{}.recovering",
        output.file_name().unwrap_or_default().to_string_lossy()
    ));
    let mcap_err = |e| RecoverError::Mcap {
        path: output.to_path_buf(),
        source: e,
    };
    let file = std::fs::File::create(&tmp).map_err(|e| RecoverError::Write {
        path: tmp.clone(),
        source: e,
    })?;
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(1)
        .create(std::io::BufWriter::new(file))
        .map_err(mcap_err)?;
    let mut channels = BTreeMap::new();
    for k in kept {
        match k {
            Kept::Schema(id, name, encoding, data) => {
                w.add_schema_with_id(id, &name, &encoding, &data)
                    .map_err(mcap_err)?;
            }
            Kept::Channel(c) => {
                w.add_channel_with_id(
                    c.id,
                    c.schema_id,
                    &c.topic,
                    &c.message_encoding,
                    &c.metadata,
                )
                .map_err(mcap_err)?;
                channels.insert(c.id, ());
            }
            Kept::Message(h, data) => {
                if !channels.contains_key(&h.channel_id) {
                    continue; // its channel record was lost: the message cannot be decoded
                }
                w.write_to_known_channel(&h, &data).map_err(mcap_err)?;
                r.messages += 1;
                r.last_log_time = Some(r.last_log_time.map_or(h.log_time, |t| t.max(h.log_time)));
            }
            Kept::Metadata(m) => {
                r.metadata.push(m.name.clone());
                w.write_metadata(&m).map_err(mcap_err)?;
            }
            Kept::Attachment(h, data) => {
                w.attach(&mcap::Attachment {
                    log_time: h.log_time,
                    create_time: h.create_time,
                    name: h.name,
                    media_type: h.media_type,
                    data: data.into(),
                })
                .map_err(mcap_err)?;
            }
        }
    }
    r.channels = channels.len();
    let mut note = BTreeMap::new();
    note.insert("source".into(), input.display().to_string());
    note.insert("cut_at".into(), r.cut_at.to_string());
    note.insert("lost_bytes".into(), r.lost_bytes.to_string());
    note.insert("reason".into(), r.stop_reason.clone());
    note.insert("messages_kept".into(), r.messages.to_string());
    note.insert(
        "recovered_by".into(),
        format!("dipc {}", env!("CARGO_PKG_VERSION")),
    );
    w.write_metadata(&mcap::records::Metadata {
        name: RECOVERED_METADATA.into(),
        metadata: note,
    })
    .map_err(mcap_err)?;
    w.finish().map_err(mcap_err)?;
    drop(w);
    std::fs::rename(&tmp, output).map_err(|e| RecoverError::Write {
        path: output.to_path_buf(),
        source: e,
    })?;
    Ok(r)
}

/// The whole records of a damaged file, the complete chunks counted, where reading stopped, why.
fn scan(bytes: &[u8]) -> (Vec<Kept>, u64, u64, String) {
    let mut kept = Vec::new();
    let mut chunks = 0;
    let mut pos = mcap::MAGIC.len();
    let reason = loop {
        if pos == bytes.len() {
            break "the file ends there".to_string();
        }
        if pos + 9 > bytes.len() {
            break "a record header cut short".into();
        }
        let op = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().expect("8 bytes"));
        let body_start = pos + 9;
        if len > (bytes.len() - body_start) as u64 {
            break format!(
                "a record (opcode {op:#04x}) of {len} bytes with only {} left: an unfinished \
                 chunk or record",
                bytes.len() - body_start
            );
        }
        let body = &bytes[body_start..body_start + len as usize];
        let record = match parse_record(op, body) {
            Ok(r) => r,
            Err(e) => break format!("a record (opcode {op:#04x}) that does not parse: {e}"),
        };
        match record {
            Record::Chunk { header, data } => match chunk_records(&header, &data) {
                Ok(inner) => {
                    kept.extend(inner);
                    chunks += 1;
                }
                Err(_) => break "a chunk that does not decompress or parse".into(),
            },
            Record::DataEnd(_) | Record::Footer(_) => {
                break "the data section ends there, but the summary is unreadable".into()
            }
            other => keep(other, &mut kept),
        }
        pos = body_start + len as usize;
    };
    (kept, chunks, pos as u64, reason)
}

/// The whole records of one chunk, or why it cannot be read. Decompressed here, into no more
/// than the header's `uncompressed_size` and only as far as the data really goes, and framed as
/// the top level is: the `mcap` crate's `ChunkReader` trusts each record's length field, so one
/// damaged length made it reserve 1 TiB (an abort) in a compressed chunk and overflow (a panic)
/// in an uncompressed one.
fn chunk_records(header: &mcap::records::ChunkHeader, data: &[u8]) -> Result<Vec<Kept>, String> {
    let size = header.uncompressed_size;
    let plain: std::borrow::Cow<[u8]> = match header.compression.as_str() {
        "" => data.into(),
        "zstd" => read_at_most(zstd::stream::read::Decoder::new(data), size)?.into(),
        "lz4" => read_at_most(lz4::Decoder::new(data), size)?.into(),
        other => return Err(format!("unknown compression `{other}`")),
    };
    if plain.len() as u64 != size {
        return Err(format!(
            "{} bytes uncompressed, the header says {size}",
            plain.len()
        ));
    }
    if header.uncompressed_crc != 0 && crc32fast::hash(&plain) != header.uncompressed_crc {
        return Err("the chunk's CRC does not match".into());
    }
    let (mut kept, mut rest) = (Vec::new(), &plain[..]);
    while !rest.is_empty() {
        let (op, body, tail) = split_record(rest).ok_or("a record runs past the chunk's end")?;
        keep(parse_record(op, body)?, &mut kept);
        rest = tail;
    }
    Ok(kept)
}

/// Whether `bytes` end in a footer whose summary section reads as whole records: a finalized file,
/// nothing to recover. Framed here, as the chunks are: `mcap::Summary::read` panics on a short
/// record in a damaged summary (found by the mcap_recover fuzz target).
fn finalized_summary(bytes: &[u8]) -> bool {
    // footer record: opcode, u64 length (20), summary start, summary offset start, crc
    const FOOTER: usize = 1 + 8 + 8 + 8 + 4;
    let magic = mcap::MAGIC.len();
    let Some(footer_at) = bytes.len().checked_sub(FOOTER + magic) else {
        return false;
    };
    if footer_at < magic
        || !bytes.ends_with(mcap::MAGIC)
        || bytes[footer_at] != mcap::records::op::FOOTER
    {
        return false;
    }
    let start = u64::from_le_bytes(
        bytes[footer_at + 9..footer_at + 17]
            .try_into()
            .expect("8 bytes"),
    );
    let Ok(start) = usize::try_from(start) else {
        return false;
    };
    if start < magic || start >= footer_at {
        return false;
    }
    let mut rest = &bytes[start..footer_at];
    while !rest.is_empty() {
        let Some((op, body, tail)) = split_record(rest) else {
            return false;
        };
        if parse_record(op, body).is_err() {
            return false;
        }
        rest = tail;
    }
    true
}

/// Opcode and body of the record at the front of `bytes`, and the bytes after it; `None` when
/// the record is cut short.
fn split_record(bytes: &[u8]) -> Option<(u8, &[u8], &[u8])> {
    let len = usize::try_from(u64::from_le_bytes(bytes.get(1..9)?.try_into().ok()?)).ok()?;
    let end = len.checked_add(9)?;
    Some((bytes[0], bytes.get(9..end)?, bytes.get(end..)?))
}

fn read_at_most(
    decoder: std::io::Result<impl std::io::Read>,
    limit: u64,
) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    std::io::Read::read_to_end(
        &mut decoder.map_err(|e| e.to_string())?.take(limit),
        &mut out,
    )
    .map_err(|e| e.to_string())?;
    Ok(out)
}

/// `mcap::parse_record`, except that an Attachment body too short for its header and CRC is an
/// error: mcap 0.26 slices it out of bounds (a panic) instead of reporting it.
pub(crate) fn parse_record(op: u8, body: &[u8]) -> Result<Record<'_>, String> {
    if op == mcap::records::op::ATTACHMENT && !attachment_fits(body) {
        return Err("an attachment record cut short".into());
    }
    mcap::parse_record(op, body).map_err(|e| e.to_string())
}

/// Whether an Attachment body holds its header (log time, create time, name, media type, data
/// length) and the CRC after the data.
fn attachment_fits(body: &[u8]) -> bool {
    let string_len = |at: usize| -> Option<usize> {
        Some(u32::from_le_bytes(body.get(at..at + 4)?.try_into().ok()?) as usize)
    };
    let Some(name) = string_len(16) else {
        return false;
    };
    let Some(media_type) = string_len(20 + name) else {
        return false;
    };
    body.len() >= 20 + name + 4 + media_type + 8 + 4
}

fn keep(rec: Record<'_>, out: &mut Vec<Kept>) {
    match rec {
        Record::Schema { header, data } => out.push(Kept::Schema(
            header.id,
            header.name,
            header.encoding,
            data.into_owned(),
        )),
        Record::Channel(c) => out.push(Kept::Channel(c)),
        Record::Message { header, data } => out.push(Kept::Message(header, data.into_owned())),
        Record::Metadata(m) => out.push(Kept::Metadata(m)),
        Record::Attachment { header, data, .. } => {
            out.push(Kept::Attachment(header, data.into_owned()))
        }
        // Indexes, statistics and the header are rebuilt by the writer.
        _ => {}
    }
}
