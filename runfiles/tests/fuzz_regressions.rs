//! Inputs the fuzz targets (fuzz/, `cargo xtask fuzz`) found to break the run-file code the
//! runner's commands use (`dipc recover`, `dipc run --resume`'s finalized check), each kept as a
//! test of the behaviour it must have.

use std::path::Path;

use dipc_runfiles::mcap_finalized;
use dipc_runfiles::recover::recover;

/// One MCAP record: opcode, u64 little-endian body length, body.
fn record(op: u8, body: &[u8]) -> Vec<u8> {
    let mut r = vec![op];
    r.extend_from_slice(&(body.len() as u64).to_le_bytes());
    r.extend_from_slice(body);
    r
}

fn string(s: &str) -> Vec<u8> {
    let mut b = (s.len() as u32).to_le_bytes().to_vec();
    b.extend_from_slice(s.as_bytes());
    b
}

/// A zstd frame of 25 bytes: a Message record (opcode 0x05) whose length field says 2^40 bytes,
/// followed by 16 zero bytes, the way a flipped bit in a killed writer's last chunk can read.
const ZSTD_RECORD_CLAIMING_1_TIB: [u8; 20] = [
    0x28, 0xb5, 0x2f, 0xfd, 0x20, 0x19, 0x5d, 0x00, 0x00, 0x20, 0x05, 0x00, 0x01, 0x00, 0x02, 0x00,
    0x60, 0x30, 0x0b, 0xb0,
];

/// Magic, an empty Header record, then a zstd Chunk (uncompressed size 25, CRC 0: unchecked)
/// holding that record.
fn file_with_a_huge_record_in_a_chunk() -> Vec<u8> {
    let mut chunk = Vec::new();
    chunk.extend_from_slice(&0u64.to_le_bytes()); // message start time
    chunk.extend_from_slice(&0u64.to_le_bytes()); // message end time
    chunk.extend_from_slice(&25u64.to_le_bytes()); // uncompressed size
    chunk.extend_from_slice(&0u32.to_le_bytes()); // uncompressed CRC (0: none)
    chunk.extend_from_slice(&string("zstd"));
    chunk.extend_from_slice(&(ZSTD_RECORD_CLAIMING_1_TIB.len() as u64).to_le_bytes());
    chunk.extend_from_slice(&ZSTD_RECORD_CLAIMING_1_TIB);
    let mut file = mcap::MAGIC.to_vec();
    file.extend(record(0x01, &[string(""), string("")].concat()));
    file.extend(record(0x06, &chunk));
    file
}

/// Found by the `mcap_recover` target: the `mcap` crate's chunk reader reserves a record's
/// claimed length before decompressing it, so this 98-byte file made `dipc recover` abort on a
/// 1 TiB allocation (SIGABRT, exit 134) instead of dropping the chunk. The chunk cannot be
/// read, so recovery must stop at it, keeping the header: a file with no messages and no chunks.
#[test]
fn a_chunk_whose_record_claims_a_terabyte_is_dropped_not_allocated() {
    let dir = tempfile::tempdir().unwrap();
    let (input, output) = (dir.path().join("in.mcap"), dir.path().join("out.mcap"));
    let bytes = file_with_a_huge_record_in_a_chunk();
    assert_eq!(bytes.len(), 98);
    std::fs::write(&input, &bytes).unwrap();
    let r = recover(&input, &output).expect("a damaged chunk is dropped, not an error");
    let chunk_at = (mcap::MAGIC.len() + 9 + 8) as u64;
    assert_eq!((r.chunks, r.messages, r.cut_at), (0, 0, chunk_at), "{r:?}");
    assert_eq!(r.lost_bytes, bytes.len() as u64 - chunk_at);
    assert!(readable(&output), "the recovered file reads");
}

fn readable(path: &Path) -> bool {
    let bytes = std::fs::read(path).unwrap();
    matches!(mcap::Summary::read(&bytes), Ok(Some(_)))
        && mcap::MessageStream::new(&bytes).is_ok_and(|mut s| s.all(|m| m.is_ok()))
}

/// Magic, an empty Header record, then an uncompressed Chunk holding a Message record whose
/// length field is 2^64 - 4 followed by 16 zero bytes.
fn file_with_a_wrapping_record_length_in_a_chunk() -> Vec<u8> {
    let mut inner = vec![0x05];
    inner.extend_from_slice(&(u64::MAX - 3).to_le_bytes());
    inner.extend_from_slice(&[0; 16]);
    let mut chunk = Vec::new();
    chunk.extend_from_slice(&0u64.to_le_bytes()); // message start time
    chunk.extend_from_slice(&0u64.to_le_bytes()); // message end time
    chunk.extend_from_slice(&(inner.len() as u64).to_le_bytes()); // uncompressed size
    chunk.extend_from_slice(&0u32.to_le_bytes()); // uncompressed CRC (0: none)
    chunk.extend_from_slice(&string("")); // no compression
    chunk.extend_from_slice(&(inner.len() as u64).to_le_bytes());
    chunk.extend_from_slice(&inner);
    let mut file = mcap::MAGIC.to_vec();
    file.extend(record(0x01, &[string(""), string("")].concat()));
    file.extend(record(0x06, &chunk));
    file
}

/// Found by the `mcap_recover` target once the compressed case above was fixed by hand: in an
/// uncompressed chunk the `mcap` crate adds 9 to the record's length, which overflows (a panic
/// in debug builds; in release the sum wraps to 5 and slicing `[9..5]` panics).
#[test]
fn a_chunk_record_length_near_2_to_the_64_is_dropped_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let (input, output) = (dir.path().join("in.mcap"), dir.path().join("out.mcap"));
    let bytes = file_with_a_wrapping_record_length_in_a_chunk();
    std::fs::write(&input, &bytes).unwrap();
    let r = recover(&input, &output).expect("a damaged chunk is dropped, not an error");
    let chunk_at = (mcap::MAGIC.len() + 9 + 8) as u64;
    assert_eq!((r.chunks, r.messages, r.cut_at), (0, 0, chunk_at), "{r:?}");
    assert!(readable(&output), "the recovered file reads");
}

/// An Attachment record whose 32-byte body holds the header (two times, empty name and media
/// type, data length 0) but not the CRC after it: `mcap::parse_record` (mcap 0.26) slices
/// `body[32..28]` and panics instead of returning an error.
fn short_attachment() -> Vec<u8> {
    record(0x09, &[0u8; 32])
}

/// Found by the `mcap_recover` target (a 1681-byte mutation of a killed run's file; this is the
/// same record, minimal): `dipc recover` panicked inside `mcap::parse_record` on a truncated
/// attachment. The record does not parse, so recovery must stop before it, keeping the header.
#[test]
fn a_truncated_attachment_stops_recovery_instead_of_panicking() {
    let dir = tempfile::tempdir().unwrap();
    let (input, output) = (dir.path().join("in.mcap"), dir.path().join("out.mcap"));
    let mut bytes = mcap::MAGIC.to_vec();
    bytes.extend(record(0x01, &[string(""), string("")].concat()));
    let attachment_at = bytes.len() as u64;
    bytes.extend(short_attachment());
    std::fs::write(&input, &bytes).unwrap();
    let r = recover(&input, &output).expect("a bad record ends the recovery, not an error");
    assert_eq!((r.messages, r.cut_at), (0, attachment_at), "{r:?}");
    assert!(
        r.stop_reason.contains("does not parse"),
        "{}",
        r.stop_reason
    );
    assert!(readable(&output), "the recovered file reads");
}

/// The same record in the summary section a footer points to: `mcap_finalized` reads the
/// summary with `mcap::read::LinearReader`, which parses it with `parse_record` and panics, so
/// `dipc run --resume` would die on such an output file instead of rerunning the run.
#[test]
fn a_truncated_attachment_in_the_summary_is_not_finalized_and_does_not_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut bytes = mcap::MAGIC.to_vec();
    let summary_start = bytes.len() as u64;
    bytes.extend(short_attachment());
    let mut footer = summary_start.to_le_bytes().to_vec();
    footer.extend_from_slice(&0u64.to_le_bytes()); // summary offset start: none
    footer.extend_from_slice(&0u32.to_le_bytes()); // summary CRC: none
    bytes.extend(record(0x02, &footer));
    bytes.extend_from_slice(mcap::MAGIC);
    std::fs::write(&path, &bytes).unwrap();
    let verdict = mcap_finalized(&path, "run", "completed");
    assert!(
        verdict.is_err(),
        "a file without dipc.run is not a finished run"
    );
}

/// A file whose footer points at a summary with a record cut short (found by the fuzz target
/// in CI): deciding whether it is already complete must not panic in `mcap::Summary::read`.
#[test]
fn a_damaged_summary_is_recovered_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.mcap");
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/damaged_summary.mcap");
    // Recovered or refused with a reason: either way, an answer and no panic.
    let _ = recover(&input, &out);
}
