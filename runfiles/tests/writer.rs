//! The run files' MCAP writer (`dipc_runfiles::writer`) against the reference, the `mcap`
//! crate's `Writer`: the same calls through both give the same bytes without compression, and the
//! same records with zstd or lz4; the CRCs check; an unfinished or failing writer loses nothing
//! already written and does not panic.

use std::collections::BTreeMap;
use std::io::{Cursor, Write};

use dipc_runfiles::writer::{McapWriter, WriterOptions};
use dipc_runfiles::ChunkCompression;
use mcap::records::{MessageHeader, Metadata, Record};

const CHUNK: u64 = 4096;

/// The calls a run's writer makes, for both writers.
trait Sink {
    fn schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> u16;
    fn channel(
        &mut self,
        schema: u16,
        topic: &str,
        enc: &str,
        meta: &BTreeMap<String, String>,
    ) -> u16;
    fn message(&mut self, h: &MessageHeader, data: &[u8]);
    fn metadata(&mut self, m: &Metadata);
}

/// Both writers have the same methods.
macro_rules! sink {
    ([$($generics:tt)*] $writer:ty) => {
        impl<$($generics)*> Sink for $writer {
            fn schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> u16 {
                self.add_schema(name, encoding, data).unwrap()
            }
            fn channel(&mut self, s: u16, t: &str, e: &str, m: &BTreeMap<String, String>) -> u16 {
                self.add_channel(s, t, e, m).unwrap()
            }
            fn message(&mut self, h: &MessageHeader, data: &[u8]) {
                self.write_to_known_channel(h, data).unwrap()
            }
            fn metadata(&mut self, m: &Metadata) {
                self.write_metadata(m).unwrap()
            }
        }
    };
}
sink!([W: Write] McapWriter<W>);
sink!([] mcap::Writer<Cursor<Vec<u8>>>);

fn meta(name: &str, pairs: &[(&str, &str)]) -> Metadata {
    Metadata {
        name: name.into(),
        metadata: pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    }
}

/// Messages of varying sizes on three channels over many chunks, metadata in the middle and at
/// the end, a schema and channel added late (as `/log` is), a duplicate schema and channel.
/// Returns the ids the writer handed out.
fn script(w: &mut impl Sink, points: u32) -> Vec<u16> {
    let mut ids = Vec::new();
    let a = w.schema("dipc/A", "ros1msg", b"float64 t\nfloat64 x\n");
    let b = w.schema("dipc/B", "jsonschema", b"{\"type\":\"object\"}");
    ids.extend([
        a,
        b,
        w.schema("dipc/A", "ros1msg", b"float64 t\nfloat64 x\n"),
    ]);
    let m: BTreeMap<String, String> = [("fmi_variables".to_string(), "[\"x\"]".to_string())].into();
    let c1 = w.channel(a, "/fmu/plant", "ros1", &m);
    let c2 = w.channel(b, "/stimulus/ctrl", "json", &BTreeMap::new());
    let c3 = w.channel(0, "/raw", "", &BTreeMap::new());
    ids.extend([c1, c2, c3, w.channel(a, "/fmu/plant", "ros1", &m)]);
    let mut state = 0x2545_f491_u64;
    let mut data = Vec::new();
    let mut send = |w: &mut dyn FnMut(&MessageHeader, &[u8]), k: u32, ch: u16| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        data.clear();
        data.extend((0..(state >> 57) as usize * 2).map(|i| (state >> (i % 56)) as u8));
        // Two messages per millisecond share a time stamp.
        let ns = u64::from(k / 2) * 1_000_000;
        w(
            &MessageHeader {
                channel_id: ch,
                sequence: k,
                log_time: ns,
                publish_time: ns,
            },
            &data,
        );
    };
    for k in 0..points {
        let mut put = |h: &MessageHeader, d: &[u8]| w.message(h, d);
        send(&mut put, k, c1);
        send(&mut put, k, c2);
        if k % 7 == 0 {
            send(&mut put, k, c3);
        }
        if k == points / 2 {
            w.metadata(&meta("dipc.mid", &[("k", "half")]));
        }
    }
    let l = w.schema("foxglove.Log", "jsonschema", b"{}");
    let cl = w.channel(l, "/log", "json", &BTreeMap::new());
    ids.extend([l, cl]);
    for k in 0..3 {
        let mut put = |h: &MessageHeader, d: &[u8]| w.message(h, d);
        send(&mut put, k, cl);
    }
    w.metadata(&meta("dipc.run", &[("status", "ok"), ("points", "many")]));
    w.metadata(&meta("dipc.experiment", &[]));
    ids
}

fn ours(compression: ChunkCompression, points: u32) -> (Vec<u8>, Vec<u16>) {
    let mut bytes = Vec::new();
    let mut w = McapWriter::new(&mut bytes, options(compression)).unwrap();
    let ids = script(&mut w, points);
    w.finish().unwrap();
    drop(w);
    (bytes, ids)
}

fn options(compression: ChunkCompression) -> WriterOptions {
    WriterOptions {
        compression,
        zstd_level: 1,
        lz4_level: 1,
        chunk_size: CHUNK,
        profile: String::new(),
        library: "dipc test".into(),
    }
}

fn reference(compression: Option<mcap::Compression>, points: u32) -> (Vec<u8>, Vec<u16>) {
    let mut w = mcap::WriteOptions::new()
        .compression(compression)
        .compression_level(1)
        .compression_threads(0)
        .chunk_size(Some(CHUNK))
        .profile("")
        .library("dipc test")
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let ids = script(&mut w, points);
    w.finish().unwrap();
    (w.into_inner().into_inner(), ids)
}

/// Every record of the file, chunks opened, as text; without the records that hold file offsets,
/// compressed sizes or CRCs of compressed bytes (which differ between two compressors).
fn records(bytes: &[u8]) -> Vec<String> {
    let mut out = Vec::new();
    for r in mcap::read::LinearReader::new(bytes).unwrap() {
        match r.unwrap() {
            Record::Chunk { header, data } => {
                out.push(format!(
                    "chunk {}..{} {} bytes {:?} crc {:08x}",
                    header.message_start_time,
                    header.message_end_time,
                    header.uncompressed_size,
                    header.compression,
                    header.uncompressed_crc
                ));
                for inner in mcap::read::ChunkReader::new(header, &data).unwrap() {
                    out.push(format!("  {:?}", inner.unwrap()));
                }
            }
            Record::ChunkIndex(i) => out.push(format!(
                "chunk index {}..{} {} bytes {:?} channels {:?}",
                i.message_start_time,
                i.message_end_time,
                i.uncompressed_size,
                i.compression,
                i.message_index_offsets.keys().collect::<Vec<_>>()
            )),
            Record::MessageIndex(i) => out.push(format!("message index {}", i.channel_id)),
            Record::MetadataIndex(i) => out.push(format!("metadata index {}", i.name)),
            Record::DataEnd(_) | Record::SummaryOffset(_) | Record::Footer(_) => {}
            other => out.push(format!("{other:?}")),
        }
    }
    out
}

#[test]
fn uncompressed_file_is_byte_identical_to_the_mcap_crates() {
    let (mine, my_ids) = ours(ChunkCompression::None, 3000);
    let (theirs, their_ids) = reference(None, 3000);
    assert_eq!(my_ids, their_ids);
    assert!(
        mcap::Summary::read(&theirs)
            .unwrap()
            .unwrap()
            .chunk_indexes
            .len()
            > 50,
        "the script spans many chunks"
    );
    assert_eq!(mine.len(), theirs.len());
    if let Some(at) = mine.iter().zip(&theirs).position(|(a, b)| a != b) {
        panic!("the files differ first at byte {at} of {}", mine.len());
    }
}

#[test]
fn compressed_files_hold_the_mcap_crates_records() {
    for (mine, reference_compression) in [
        (ChunkCompression::Zstd, mcap::Compression::Zstd),
        (ChunkCompression::Lz4, mcap::Compression::Lz4),
    ] {
        let (mine_bytes, _) = ours(mine, 3000);
        let (theirs, _) = reference(Some(reference_compression), 3000);
        let (a, b) = (records(&mine_bytes), records(&theirs));
        assert!(a.len() > 6000, "{mine:?}: {} records", a.len());
        assert_eq!(a.len(), b.len(), "{mine:?}");
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(x, y, "{mine:?}: record {i}");
        }
        // Read as a reader does: through the summary's indexes, chunk CRCs checked.
        let summary = mcap::Summary::read(&mine_bytes).unwrap().unwrap();
        let messages = mcap::MessageStream::new_with_options(
            &mine_bytes,
            mcap::read::Options::ValidateChunkCrcs.into(),
        )
        .unwrap()
        .count();
        assert_eq!(
            summary.stats.as_ref().unwrap().message_count,
            messages as u64,
            "{mine:?}"
        );
        let mut n = 0;
        for index in &summary.chunk_indexes {
            for m in summary.stream_chunk(&mine_bytes, index).unwrap() {
                m.unwrap();
                n += 1;
            }
        }
        assert_eq!(n, messages, "{mine:?}: messages through the chunk indexes");
    }
}

#[test]
fn data_section_and_summary_crcs_check() {
    let (bytes, _) = ours(ChunkCompression::Zstd, 1000);
    let n = bytes.len();
    let u64_at = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
    let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
    // Footer: opcode, length, summary start, summary offset start, CRC; then the magic.
    let footer = n - 8 - (1 + 8 + 20);
    let summary_start = u64_at(footer + 9) as usize;
    assert_eq!(
        u32_at(n - 8 - 4),
        crc32fast::hash(&bytes[summary_start..n - 12])
    );
    // The data end record (opcode, length, CRC) just before the summary.
    let data_end = summary_start - 13;
    assert_eq!(bytes[data_end], mcap::records::op::DATA_END);
    assert_eq!(u32_at(data_end + 9), crc32fast::hash(&bytes[..data_end]));
    assert_ne!(u32_at(data_end + 9), 0, "the CRC is computed, not left out");
}

#[test]
fn a_writer_dropped_unfinished_still_closes_the_file() {
    let mut bytes = Vec::new();
    {
        let mut w = McapWriter::new(&mut bytes, options(ChunkCompression::Zstd)).unwrap();
        let s = w.add_schema("dipc/A", "ros1msg", b"float64 t\n").unwrap();
        let c = w
            .add_channel(s, "/fmu/plant", "ros1", &BTreeMap::new())
            .unwrap();
        for k in 0..2000u32 {
            let ns = u64::from(k) * 1_000_000;
            let h = MessageHeader {
                channel_id: c,
                sequence: k,
                log_time: ns,
                publish_time: ns,
            };
            w.write_to_known_channel(&h, &f64::from(k).to_le_bytes())
                .unwrap();
        }
    }
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    assert_eq!(summary.stats.unwrap().message_count, 2000);
    let last = mcap::MessageStream::new(&bytes)
        .unwrap()
        .last()
        .unwrap()
        .unwrap();
    assert_eq!(last.data.as_ref(), 1999f64.to_le_bytes());
}

/// Accepts `room` bytes, then fails every write.
struct FailingSink {
    room: usize,
}

impl Write for FailingSink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if buf.len() > self.room {
            return Err(std::io::Error::other("disk full"));
        }
        self.room -= buf.len();
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_failing_file_gives_errors_not_panics() {
    let mut w =
        McapWriter::new(FailingSink { room: 2000 }, options(ChunkCompression::None)).unwrap();
    let s = w.add_schema("dipc/A", "ros1msg", b"float64 t\n").unwrap();
    let c = w.add_channel(s, "/x", "ros1", &BTreeMap::new()).unwrap();
    let h = MessageHeader {
        channel_id: c,
        sequence: 0,
        log_time: 0,
        publish_time: 0,
    };
    let mut failed = None;
    for k in 0..1000 {
        if let Err(e) = w.write_to_known_channel(&h, &[0u8; 100]) {
            failed = Some((k, e));
            break;
        }
    }
    let (k, e) = failed.expect("the sink fills up");
    assert!(k > 0 && matches!(e, mcap::McapError::Io(_)), "{k}: {e}");
    assert!(w.write_to_known_channel(&h, &[0u8; 1]).is_err());
    assert!(w.finish().is_err());
    let unknown = MessageHeader { channel_id: 9, ..h };
    assert!(w.write_to_known_channel(&unknown, &[]).is_err());
    drop(w);
}
