//! What the MCAP chunk compression costs: messages shaped like the runner's (per communication
//! point the two instance channels and one `/stimulus/ctrl` message holding the three noisy
//! inputs' samples, ROS 1 binary: packed little-endian f64)
//! written with the `mcap` crate under each compression setting. Evidence for where the runner's
//! logging time goes and for its choice of zstd level 1.

use std::io::BufWriter;
use std::path::Path;
use std::time::Instant;

/// A compression setting of the MCAP writer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Codec {
    /// The runner's current setting: zstd, default level, multithreaded.
    ZstdDefault,
    /// zstd level 1, compression on the calling thread.
    ZstdFast,
    Lz4,
    None,
    /// Messages formatted, nothing written: the baseline the others are compared with.
    FormatOnly,
}

impl Codec {
    pub const ALL: [Codec; 5] = [
        Codec::FormatOnly,
        Codec::ZstdDefault,
        Codec::ZstdFast,
        Codec::Lz4,
        Codec::None,
    ];
    pub fn label(self) -> &'static str {
        match self {
            Codec::ZstdDefault => "zstd (default level, multithreaded; the runner before the fix)",
            Codec::ZstdFast => "zstd level 1, single-threaded",
            Codec::Lz4 => "lz4",
            Codec::None => "no compression",
            Codec::FormatOnly => "ROS 1 encoding only (baseline, not written)",
        }
    }
    fn options(self) -> mcap::WriteOptions {
        let o = mcap::WriteOptions::new();
        match self {
            Codec::ZstdDefault => o.compression(Some(mcap::Compression::Zstd)),
            Codec::ZstdFast => o
                .compression(Some(mcap::Compression::Zstd))
                .compression_level(1)
                .compression_threads(0),
            Codec::Lz4 => o.compression(Some(mcap::Compression::Lz4)),
            Codec::None | Codec::FormatOnly => o.compression(None),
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
    let mut w = codec.options().create(BufWriter::new(file))?;
    let write = codec != Codec::FormatOnly;
    let none = Default::default();
    let sid = w.add_schema("dipc/Bench", "ros1msg", b"float64 t")?;
    let names: [&str; 3] = ["/fmu/plant", "/fmu/ctrl", "/stimulus/ctrl"];
    let mut cids = [0u16; 3];
    for (c, n) in cids.iter_mut().zip(names) {
        *c = w.add_channel(sid, n, "ros1", &none)?;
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
    let mut buf = Vec::with_capacity(1024);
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
            if !write {
                std::hint::black_box(&buf);
                continue;
            }
            w.write_to_known_channel(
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
        if !write {
            std::hint::black_box(&buf);
            continue;
        }
        w.write_to_known_channel(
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
            assert!(bytes > 0);
            let data = std::fs::read(&p).unwrap();
            let n = mcap::MessageStream::new(&data).unwrap().count();
            let expected = if c == Codec::FormatOnly { 0 } else { 3 * 200 };
            assert_eq!(n, expected, "{c:?}");
        }
    }
}
