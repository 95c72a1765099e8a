//! What writing MCAP costs, message by message: messages shaped like the runner's (per
//! communication point the two instance channels and one `/stimulus/ctrl` message holding the
//! three noisy inputs' samples, ROS 1 binary: packed little-endian f64) written by the runner's
//! writer (`dipc_runfiles::writer`, chunks compressed whole) under each compression
//! setting, and by the `mcap` crate's `Writer` (fields streamed into the compressor), which the
//! runner used before. Evidence for where the runner's logging time goes, for its own writer and
//! for its zstd level.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;
use std::time::Instant;

use dipc_runfiles::writer::{McapWriter, WriterOptions};
use dipc_runfiles::{layout::ZSTD_LEVEL, ChunkCompression};
use mcap::records::MessageHeader;

/// A writer and compression setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Codec {
    /// Messages formatted, nothing written: the baseline the others are compared with.
    FormatOnly,
    /// The runner's writer and setting: zstd fast mode.
    RunnerZstd,
    /// The runner's writer, zstd level 1.
    RunnerZstd1,
    RunnerLz4,
    RunnerNone,
    /// The `mcap` crate's `Writer`, zstd level 1 on the calling thread (the runner before).
    CrateZstd1,
    CrateNone,
}

impl Codec {
    pub const ALL: [Codec; 7] = [
        Codec::FormatOnly,
        Codec::RunnerZstd,
        Codec::RunnerZstd1,
        Codec::RunnerLz4,
        Codec::RunnerNone,
        Codec::CrateZstd1,
        Codec::CrateNone,
    ];
    pub fn label(self) -> String {
        match self {
            Codec::FormatOnly => "ROS 1 encoding only (baseline, not written)".into(),
            Codec::RunnerZstd => format!("runner's writer, zstd level {ZSTD_LEVEL} (the default)"),
            Codec::RunnerZstd1 => "runner's writer, zstd level 1".into(),
            Codec::RunnerLz4 => "runner's writer, lz4".into(),
            Codec::RunnerNone => "runner's writer, no compression".into(),
            Codec::CrateZstd1 => "mcap crate's Writer, zstd level 1 (the runner before)".into(),
            Codec::CrateNone => "mcap crate's Writer, no compression".into(),
        }
    }
}

/// The runner's chunk size.
const CHUNK_SIZE: u64 = 512 * 1024;

/// Where the messages go.
enum Sink {
    Runner(Box<McapWriter<BufWriter<std::fs::File>>>),
    Crate(Box<mcap::Writer<BufWriter<std::fs::File>>>),
    Nowhere,
}

impl Sink {
    fn open(codec: Codec, file: std::fs::File) -> mcap::McapResult<Sink> {
        type Out = BufWriter<std::fs::File>;
        let runner = |out: Out, compression, zstd_level| {
            let options = WriterOptions {
                compression,
                zstd_level,
                lz4_level: 1,
                chunk_size: CHUNK_SIZE,
                profile: String::new(),
                library: "dipc-bench".into(),
            };
            McapWriter::new(out, options).map(|w| Sink::Runner(Box::new(w)))
        };
        let krate = |out: Out, compression| {
            mcap::WriteOptions::new()
                .compression(compression)
                .compression_level(1)
                .compression_threads(0)
                .chunk_size(Some(CHUNK_SIZE))
                .create(out)
                .map(|w| Sink::Crate(Box::new(w)))
        };
        let out = BufWriter::new(file);
        match codec {
            Codec::FormatOnly => Ok(Sink::Nowhere),
            Codec::RunnerZstd => runner(out, ChunkCompression::Zstd, ZSTD_LEVEL),
            Codec::RunnerZstd1 => runner(out, ChunkCompression::Zstd, 1),
            Codec::RunnerLz4 => runner(out, ChunkCompression::Lz4, 1),
            Codec::RunnerNone => runner(out, ChunkCompression::None, 1),
            Codec::CrateZstd1 => krate(out, Some(mcap::Compression::Zstd)),
            Codec::CrateNone => krate(out, None),
        }
    }
    fn channel(&mut self, topic: &str) -> mcap::McapResult<u16> {
        let none = BTreeMap::new();
        match self {
            Sink::Runner(w) => {
                let sid = w.add_schema("dipc/Bench", "ros1msg", b"float64 t")?;
                w.add_channel(sid, topic, "ros1", &none)
            }
            Sink::Crate(w) => {
                let sid = w.add_schema("dipc/Bench", "ros1msg", b"float64 t")?;
                w.add_channel(sid, topic, "ros1", &none)
            }
            Sink::Nowhere => Ok(0),
        }
    }
    fn message(&mut self, header: &MessageHeader, data: &[u8]) -> mcap::McapResult<()> {
        match self {
            Sink::Runner(w) => w.write_to_known_channel(header, data),
            Sink::Crate(w) => w.write_to_known_channel(header, data),
            Sink::Nowhere => {
                std::hint::black_box(data);
                Ok(())
            }
        }
    }
    fn finish(&mut self) -> mcap::McapResult<()> {
        match self {
            Sink::Runner(w) => w.finish(),
            Sink::Crate(w) => w.finish().map(drop),
            Sink::Nowhere => Ok(()),
        }
    }
}

/// Write `points` communication points of runner-shaped messages to `path`; returns
/// (wall seconds, file bytes).
pub fn write_run(
    codec: Codec,
    path: &Path,
    points: u64,
    step: f64,
) -> mcap::McapResult<(f64, u64)> {
    let t0 = Instant::now();
    let file = std::fs::File::create(path)?;
    let mut w = Sink::open(codec, file)?;
    let names: [&str; 3] = ["/fmu/plant", "/fmu/ctrl", "/stimulus/ctrl"];
    let mut cids = [0u16; 3];
    for (c, n) in cids.iter_mut().zip(names) {
        *c = w.channel(n)?;
    }
    let plant_vars = [
        "theta0", "theta1", "theta2", "dtheta0", "dtheta1", "dtheta2", "energy",
    ];
    let ctrl_vars = [
        "u",
        "xhat_theta0",
        "xhat_theta1",
        "xhat_theta2",
        "xhat_dtheta0",
        "xhat_dtheta1",
        "xhat_dtheta2",
        "fuzzy_e",
        "fuzzy_ec",
    ];
    let mut buf: Vec<u8> = Vec::with_capacity(1024);
    for k in 0..points {
        let t = k as f64 * step;
        let ns = (t * 1e9).round() as u64;
        // Trajectory-like values: decaying oscillations with noise-like low digits.
        let v = |i: usize| (-(t * 0.3)).exp() * (t * (1.0 + i as f64) + i as f64).sin() * 0.5;
        for (ch, vars) in [(0usize, &plant_vars[..]), (1, &ctrl_vars[..])] {
            buf.clear();
            buf.extend_from_slice(&t.to_le_bytes());
            for i in 0..vars.len() {
                buf.extend_from_slice(&v(i + 10 * ch).to_le_bytes());
            }
            w.message(
                &mcap::records::MessageHeader {
                    channel_id: cids[ch],
                    sequence: k as u32,
                    log_time: ns,
                    publish_time: ns,
                },
                &buf,
            )?;
        }
        // One stimulus message: t, then (value, applied) of each noisy input.
        buf.clear();
        buf.extend_from_slice(&t.to_le_bytes());
        for j in 0..3 {
            let noise =
                1e-3 * ((k as f64 * 12.9898 + j as f64 * 78.233).sin() * 43758.5453).fract();
            for x in [noise, v(j) + noise] {
                buf.extend_from_slice(&x.to_le_bytes());
            }
        }
        w.message(
            &mcap::records::MessageHeader {
                channel_id: cids[2],
                sequence: k as u32,
                log_time: ns,
                publish_time: ns,
            },
            &buf,
        )?;
    }
    w.finish()?;
    drop(w);
    let dt = t0.elapsed().as_secs_f64();
    Ok((dt, std::fs::metadata(path)?.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_codec_writes_an_mcap_file_that_reads_back_with_all_messages() {
        let dir = tempfile::tempdir().unwrap();
        for c in Codec::ALL {
            let p = dir.path().join("x.mcap");
            let (_, bytes) = write_run(c, &p, 200, 1e-3).unwrap();
            if c == Codec::FormatOnly {
                continue;
            }
            assert!(bytes > 0);
            let data = std::fs::read(&p).unwrap();
            let n = mcap::MessageStream::new(&data).unwrap().count();
            assert_eq!(n, 3 * 200, "{c:?}");
        }
    }
}
