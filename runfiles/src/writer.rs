//! A chunked MCAP writer that builds each chunk in memory and compresses it in one call.
//!
//! Why not the `mcap` crate's `Writer` (which the project still uses everywhere else: to read,
//! and in [`crate::recover`] to rewrite a damaged file): it streams every field of every record
//! into the compressor as it comes, seven small writes per message, and zstd's streaming entry
//! point costs a few hundred instructions per call whatever the size. On paper_realistic that was
//! 7.5k instructions per communication point, about as much as the compression itself, and it
//! made the writer thread, not the step loop, set the pace of a logged run (docs/performance.md).
//! Here a message is appended to a buffer, and a full chunk is compressed at once.
//!
//! What is written by hand is only the framing: each record's opcode and length, the order of the
//! records, and the offsets, counts and CRCs that tie them together. The record bodies are the
//! crate's own types ([`mcap::records`]) serialized by the crate's binrw implementations; a
//! message record, the one written per message, is the spec's fixed layout (opcode, length,
//! channel id, sequence, log time, publish time, data). The layout is the crate's too: records in
//! the same order, chunks closed by the same rule, the same summary section. With compression off
//! the file is byte for byte what `mcap::Writer` writes with the same options, and with zstd or lz4
//! it decodes to the same records (both tested in `runner/tests/mcap_writer.rs`); the Python
//! `mcap` package and Foxglove's readers read the runner's files in the Python suite.
//!
//! The writer needs `Write` only, not `Seek`: a chunk's header is written once its size is known.

use std::collections::BTreeMap;
use std::io::{Cursor, Write};

use binrw::BinWrite;
use mcap::records::{
    op, ChunkHeader, ChunkIndex, MessageHeader, MessageIndex, MessageIndexEntry, Metadata,
    MetadataIndex, SchemaHeader, Statistics, SummaryOffset,
};
use mcap::{McapError, McapResult, MAGIC};

use crate::layout::ChunkCompression;

/// How an [`McapWriter`] writes its file.
#[derive(Debug, Clone)]
pub struct WriterOptions {
    pub compression: ChunkCompression,
    /// zstd's level (negative: its fast mode).
    pub zstd_level: i32,
    /// lz4's level.
    pub lz4_level: u32,
    /// A chunk is closed before a message when its uncompressed records exceed this many bytes
    /// (the `mcap` crate's rule).
    pub chunk_size: u64,
    /// The Header record's fields.
    pub profile: String,
    pub library: String,
}

/// One schema as added: its id and the content that identifies it.
struct SchemaEntry {
    header: SchemaHeader,
    data: Vec<u8>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Open,
    Finished,
    /// A write failed: the file is abandoned, every later call fails.
    Failed,
}

/// An MCAP file being written to `W`: [`McapWriter::add_schema`], [`McapWriter::add_channel`],
/// then messages ([`McapWriter::write_to_known_channel`]) and metadata records in any order,
/// then [`McapWriter::finish`] (also run on drop, so an interrupted run still gets a summary and
/// footer).
pub struct McapWriter<W: Write> {
    out: W,
    options: WriterOptions,
    state: State,
    /// Bytes written to `out` so far: the file offset of the next byte.
    position: u64,
    /// CRC of the bytes written since the start of the current section (data, then summary).
    crc: crc32fast::Hasher,
    zstd: Option<zstd::bulk::Compressor<'static>>,

    /// The open chunk's records, uncompressed; empty when no chunk is open.
    chunk: Vec<u8>,
    /// Log time bounds of the open chunk's messages.
    chunk_bounds: Option<(u64, u64)>,
    /// The open chunk's message index, per channel id.
    chunk_index: Vec<Vec<MessageIndexEntry>>,
    /// The compressed chunk (reused).
    compressed: Vec<u8>,
    /// One record body being serialized (reused).
    body: Vec<u8>,

    schemas: Vec<SchemaEntry>,
    channels: Vec<mcap::records::Channel>,
    /// Messages written per channel id.
    message_counts: Vec<u64>,
    message_bounds: Option<(u64, u64)>,
    chunk_indexes: Vec<ChunkIndex>,
    metadata_indexes: Vec<MetadataIndex>,
}

/// Append `op`, the body's length and the body to `into`.
fn framed(into: &mut Vec<u8>, op: u8, body: &[u8]) {
    into.push(op);
    into.extend_from_slice(&(body.len() as u64).to_le_bytes());
    into.extend_from_slice(body);
}

/// Serialize a record body with the crate's binrw implementation into `body` (cleared first).
fn serialize<T>(body: &mut Vec<u8>, record: &T) -> McapResult<()>
where
    T: for<'a> BinWrite<Args<'a> = ()>,
{
    body.clear();
    record.write_le(&mut Cursor::new(&mut *body))?;
    Ok(())
}

/// The records of one summary group, framed, one after the other.
fn group<T>(
    items: &[T],
    op: u8,
    body: impl Fn(&mut Vec<u8>, &T) -> McapResult<()>,
) -> McapResult<Vec<u8>> {
    let mut out = Vec::new();
    let mut scratch = Vec::new();
    for item in items {
        body(&mut scratch, item)?;
        framed(&mut out, op, &scratch);
    }
    Ok(out)
}

/// The body of a Schema record: its header, then the data with a u32 length.
fn schema_body(body: &mut Vec<u8>, s: &SchemaEntry) -> McapResult<()> {
    serialize(body, &s.header)?;
    body.extend_from_slice(&(s.data.len() as u32).to_le_bytes());
    body.extend_from_slice(&s.data);
    Ok(())
}

impl<W: Write> McapWriter<W> {
    /// Start the file: magic and Header record.
    pub fn new(out: W, options: WriterOptions) -> McapResult<McapWriter<W>> {
        let zstd = match options.compression {
            ChunkCompression::Zstd => Some(zstd::bulk::Compressor::new(options.zstd_level)?),
            _ => None,
        };
        let mut w = McapWriter {
            out,
            state: State::Open,
            position: 0,
            crc: crc32fast::Hasher::new(),
            zstd,
            chunk: Vec::with_capacity(options.chunk_size as usize + 4096),
            chunk_bounds: None,
            chunk_index: Vec::new(),
            compressed: Vec::new(),
            body: Vec::new(),
            schemas: Vec::new(),
            channels: Vec::new(),
            message_counts: Vec::new(),
            message_bounds: None,
            chunk_indexes: Vec::new(),
            metadata_indexes: Vec::new(),
            options,
        };
        w.emit(MAGIC)?;
        let header = mcap::records::Header {
            profile: w.options.profile.clone(),
            library: w.options.library.clone(),
        };
        w.emit_record(op::HEADER, &header)?;
        Ok(w)
    }

    /// Add a schema; one with the same name, encoding and data gets the id it already has.
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> McapResult<u16> {
        self.check_open()?;
        if let Some(s) = self
            .schemas
            .iter()
            .find(|s| s.header.name == name && s.header.encoding == encoding && s.data == data)
        {
            return Ok(s.header.id);
        }
        let id = u16::try_from(self.schemas.len() + 1).map_err(|_| McapError::TooManySchemas)?;
        let entry = SchemaEntry {
            header: SchemaHeader {
                id,
                name: name.into(),
                encoding: encoding.into(),
            },
            data: data.to_vec(),
        };
        schema_body(&mut self.body, &entry)?;
        framed(&mut self.chunk, op::SCHEMA, &self.body);
        self.schemas.push(entry);
        Ok(id)
    }

    /// Add a channel (schema id 0: none); one with the same content gets the id it already has.
    pub fn add_channel(
        &mut self,
        schema_id: u16,
        topic: &str,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> McapResult<u16> {
        self.check_open()?;
        if let Some(c) = self.channels.iter().find(|c| {
            c.schema_id == schema_id
                && c.topic == topic
                && c.message_encoding == message_encoding
                && c.metadata == *metadata
        }) {
            return Ok(c.id);
        }
        if schema_id != 0 && usize::from(schema_id) > self.schemas.len() {
            return Err(McapError::UnknownSchema(topic.into(), schema_id));
        }
        let id = u16::try_from(self.channels.len() + 1).map_err(|_| McapError::TooManyChannels)?;
        let channel = mcap::records::Channel {
            id,
            schema_id,
            topic: topic.into(),
            message_encoding: message_encoding.into(),
            metadata: metadata.clone(),
        };
        serialize(&mut self.body, &channel)?;
        framed(&mut self.chunk, op::CHANNEL, &self.body);
        self.channels.push(channel);
        self.message_counts.push(0);
        self.chunk_index.push(Vec::new());
        Ok(id)
    }

    /// Write one message on a channel returned by [`McapWriter::add_channel`]. Allocates only
    /// while the buffers grow to their working size.
    pub fn write_to_known_channel(
        &mut self,
        header: &MessageHeader,
        data: &[u8],
    ) -> McapResult<()> {
        self.check_open()?;
        let slot = usize::from(header.channel_id).wrapping_sub(1);
        if slot >= self.channels.len() {
            return Err(McapError::UnknownChannel(
                header.sequence,
                header.channel_id,
            ));
        }
        let t = header.log_time;
        self.message_bounds = Some(
            self.message_bounds
                .map_or((t, t), |(a, b)| (a.min(t), b.max(t))),
        );
        self.message_counts[slot] += 1;
        if self.chunk.len() as u64 > self.options.chunk_size {
            self.finish_chunk()?;
        }
        self.chunk_bounds = Some(
            self.chunk_bounds
                .map_or((t, t), |(a, b)| (a.min(t), b.max(t))),
        );
        self.chunk_index[slot].push(MessageIndexEntry {
            log_time: t,
            offset: self.chunk.len() as u64,
        });
        let c = &mut self.chunk;
        c.push(op::MESSAGE);
        c.extend_from_slice(&(2 + 4 + 8 + 8 + data.len() as u64).to_le_bytes());
        c.extend_from_slice(&header.channel_id.to_le_bytes());
        c.extend_from_slice(&header.sequence.to_le_bytes());
        c.extend_from_slice(&header.log_time.to_le_bytes());
        c.extend_from_slice(&header.publish_time.to_le_bytes());
        c.extend_from_slice(data);
        Ok(())
    }

    /// Write a Metadata record (between chunks) and index it.
    pub fn write_metadata(&mut self, metadata: &Metadata) -> McapResult<()> {
        self.check_open()?;
        self.finish_chunk()?;
        let offset = self.position;
        self.emit_record(op::METADATA, metadata)?;
        self.metadata_indexes.push(MetadataIndex {
            offset,
            length: self.position - offset,
            name: metadata.name.clone(),
        });
        Ok(())
    }

    /// Close the open chunk, write the data end, the summary section and the footer, and flush.
    /// A second call does nothing.
    pub fn finish(&mut self) -> McapResult<()> {
        match self.state {
            State::Finished => return Ok(()),
            State::Failed => return Err(McapError::AttemptedWriteAfterFailure),
            State::Open => {}
        }
        self.finish_chunk()?;
        let data_section_crc = self.crc.clone().finalize();
        self.emit_record(op::DATA_END, &mcap::records::DataEnd { data_section_crc })?;
        self.write_summary()?;
        self.guard(|w| w.out.flush())?;
        self.state = State::Finished;
        Ok(())
    }

    /// The summary section (schemas, channels, statistics, chunk indexes, metadata indexes, the
    /// offsets of those groups), the footer and the closing magic.
    fn write_summary(&mut self) -> McapResult<()> {
        let summary_start = self.position;
        self.crc = crc32fast::Hasher::new();
        let (message_start_time, message_end_time) = self.message_bounds.unwrap_or((0, 0));
        let channel_message_counts: BTreeMap<u16, u64> = (1u16..)
            .zip(&self.message_counts)
            .filter(|(_, &n)| n > 0)
            .map(|(id, &n)| (id, n))
            .collect();
        let stats = Statistics {
            message_count: channel_message_counts.values().sum(),
            schema_count: self.schemas.len() as u16,
            channel_count: self.channels.len() as u32,
            attachment_count: 0,
            metadata_count: self.metadata_indexes.len() as u32,
            chunk_count: self.chunk_indexes.len() as u32,
            message_start_time,
            message_end_time,
            channel_message_counts,
        };
        let groups = [
            (op::SCHEMA, group(&self.schemas, op::SCHEMA, schema_body)?),
            (op::CHANNEL, group(&self.channels, op::CHANNEL, serialize)?),
            (op::STATISTICS, group(&[stats], op::STATISTICS, serialize)?),
            (
                op::CHUNK_INDEX,
                group(&self.chunk_indexes, op::CHUNK_INDEX, serialize)?,
            ),
            (
                op::METADATA_INDEX,
                group(&self.metadata_indexes, op::METADATA_INDEX, serialize)?,
            ),
        ];
        let mut offsets = Vec::new();
        for (group_opcode, bytes) in groups {
            if bytes.is_empty() {
                continue;
            }
            offsets.push(SummaryOffset {
                group_opcode,
                group_start: self.position,
                group_length: bytes.len() as u64,
            });
            self.emit(&bytes)?;
        }
        let summary_offset_start = self.position;
        self.emit(&group(&offsets, op::SUMMARY_OFFSET, serialize)?)?;
        // The footer's CRC covers the summary section and the footer up to the CRC itself.
        let mut footer = Vec::with_capacity(9 + 20);
        footer.push(op::FOOTER);
        footer.extend_from_slice(&20u64.to_le_bytes());
        footer.extend_from_slice(&summary_start.to_le_bytes());
        footer.extend_from_slice(&summary_offset_start.to_le_bytes());
        self.emit(&footer)?;
        let summary_crc = self.crc.clone().finalize();
        self.emit(&summary_crc.to_le_bytes())?;
        self.emit(MAGIC)
    }

    /// Compress and write the open chunk, then its message indexes; index the chunk.
    fn finish_chunk(&mut self) -> McapResult<()> {
        if self.chunk.is_empty() {
            return Ok(());
        }
        let uncompressed_size = self.chunk.len() as u64;
        let uncompressed_crc = crc32fast::hash(&self.chunk);
        let compression = match self.options.compression {
            ChunkCompression::Zstd => {
                let zstd = self.zstd.as_mut().expect("created with the writer");
                self.compressed.clear();
                self.compressed
                    .reserve(zstd::zstd_safe::compress_bound(self.chunk.len()));
                zstd.compress_to_buffer(&self.chunk, &mut self.compressed)?;
                "zstd"
            }
            ChunkCompression::Lz4 => {
                let mut enc = lz4::EncoderBuilder::new()
                    .level(self.options.lz4_level)
                    // As the mcap crate: no block checksums (the chunk has its own CRC), which
                    // some MCAP tools miscompute.
                    .block_checksum(lz4::liblz4::BlockChecksum::NoBlockChecksum)
                    .build(std::mem::take(&mut self.compressed))?;
                enc.write_all(&self.chunk)?;
                let (buf, result) = enc.finish();
                self.compressed = buf;
                result?;
                "lz4"
            }
            ChunkCompression::None => "",
        };
        let (message_start_time, message_end_time) = self.chunk_bounds.unwrap_or((0, 0));
        let data = match self.options.compression {
            ChunkCompression::None => std::mem::take(&mut self.chunk),
            _ => std::mem::take(&mut self.compressed),
        };
        let header = ChunkHeader {
            message_start_time,
            message_end_time,
            uncompressed_size,
            uncompressed_crc,
            compression: compression.into(),
            compressed_size: data.len() as u64,
        };
        let chunk_start_offset = self.position;
        serialize(&mut self.body, &header)?;
        // The record's body is the header and the (compressed) records after it.
        self.emit_head(op::CHUNK, self.body.len() + data.len())?;
        self.emit_body_bytes()?;
        self.emit(&data)?;
        let chunk_length = self.position - chunk_start_offset;
        // Give the buffer back for the next chunk.
        match self.options.compression {
            ChunkCompression::None => self.chunk = data,
            _ => self.compressed = data,
        }
        self.chunk.clear();
        self.compressed.clear();

        let index_start = self.position;
        let mut message_index_offsets = BTreeMap::new();
        for slot in 0..self.chunk_index.len() {
            if self.chunk_index[slot].is_empty() {
                continue;
            }
            let channel_id = (slot + 1) as u16;
            message_index_offsets.insert(channel_id, self.position);
            let index = MessageIndex {
                channel_id,
                records: std::mem::take(&mut self.chunk_index[slot]),
            };
            let serialized = serialize(&mut self.body, &index);
            let mut records = index.records;
            records.clear();
            self.chunk_index[slot] = records;
            serialized?;
            self.emit_body(op::MESSAGE_INDEX)?;
        }
        self.chunk_indexes.push(ChunkIndex {
            message_start_time,
            message_end_time,
            chunk_start_offset,
            chunk_length,
            message_index_offsets,
            message_index_length: self.position - index_start,
            compression: compression.into(),
            compressed_size: header.compressed_size,
            uncompressed_size,
        });
        self.chunk_bounds = None;
        Ok(())
    }

    fn check_open(&self) -> McapResult<()> {
        match self.state {
            State::Open => Ok(()),
            _ => Err(McapError::AttemptedWriteAfterFailure),
        }
    }

    /// Run an I/O step; a failure abandons the file.
    fn guard<T>(&mut self, f: impl FnOnce(&mut Self) -> std::io::Result<T>) -> McapResult<T> {
        f(self).map_err(|e| {
            self.state = State::Failed;
            McapError::Io(e)
        })
    }

    /// Write bytes to the file, counting and hashing them.
    fn emit(&mut self, bytes: &[u8]) -> McapResult<()> {
        self.guard(|w| w.out.write_all(bytes))?;
        self.crc.update(bytes);
        self.position += bytes.len() as u64;
        Ok(())
    }

    /// Write a record's opcode and body length.
    fn emit_head(&mut self, op: u8, body_len: usize) -> McapResult<()> {
        let mut head = [0u8; 9];
        head[0] = op;
        head[1..].copy_from_slice(&(body_len as u64).to_le_bytes());
        self.emit(&head)
    }

    /// Write the bytes in `self.body`.
    fn emit_body_bytes(&mut self) -> McapResult<()> {
        let body = std::mem::take(&mut self.body);
        let r = self.emit(&body);
        self.body = body;
        r
    }

    /// Write the record whose body is in `self.body`.
    fn emit_body(&mut self, op: u8) -> McapResult<()> {
        self.emit_head(op, self.body.len())?;
        self.emit_body_bytes()
    }

    /// Serialize and write a record outside a chunk.
    fn emit_record<T>(&mut self, op: u8, record: &T) -> McapResult<()>
    where
        T: for<'a> BinWrite<Args<'a> = ()>,
    {
        serialize(&mut self.body, record)?;
        self.emit_body(op)
    }
}

impl<W: Write> Drop for McapWriter<W> {
    /// Dropped unfinished (an error or an unwinding caller): finish the file anyway, so that what
    /// was written stays readable.
    fn drop(&mut self) {
        if self.state == State::Open {
            let _ = self.finish();
        }
    }
}
