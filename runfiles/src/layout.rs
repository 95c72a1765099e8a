//! The names and choices that make a file a `dipc` run file (docs/runner.md, "MCAP layout"):
//! the topics of its channels, the metadata keys, the channel metadata readers rely on, how
//! values are typed ([`Kind`]) and encoded ([`MessageEncoding`], [`ChunkCompression`]), and the
//! clock (`log_time` = simulation time in ns, [`time_ns`]). Writers and readers take these from
//! here and spell none of them again.

/// `/fmu/<instance>`: one message per logged point, `t` and every logged variable.
pub const FMU_TOPIC_PREFIX: &str = "/fmu/";
/// `/stimulus/<instance>`: per point, `value` and `applied` of each stimulated or noisy input.
pub const STIMULUS_TOPIC_PREFIX: &str = "/stimulus/";
/// The FMUs' log messages (JSON `foxglove.Log`).
pub const LOG_TOPIC: &str = "/log";
/// The run's name, status, labels and point counts, written when the run ends.
pub const RUN_METADATA: &str = "dipc.run";
/// The resolved plan (`plan_json`) and the experiment's source.
pub const EXPERIMENT_METADATA: &str = "dipc.experiment";
/// `dipc.fmu.<instance>`: the path, GUID and SHA-256 of an instance's FMU.
pub const FMU_METADATA_PREFIX: &str = "dipc.fmu.";
/// Which plan and run wrote the file ([`crate::RunOrigin`]), the first record of every file.
pub const ORIGIN_METADATA: &str = "dipc.origin";
/// Written by `dipc recover`: the file was rebuilt and misses the end of its run.
pub const RECOVERED_METADATA: &str = "dipc.recovered";
/// The ROS 1 type of one input's sample in a `/stimulus/<instance>` message.
pub const STIMULUS_SAMPLE_TYPE: &str = "dipc/StimulusSample";
/// Channel metadata: the FMI names of the message fields after `t` (a JSON array), whatever
/// names the encoding had to give the fields.
pub const FMI_VARIABLES_KEY: &str = "fmi_variables";
/// Channel metadata of JSON channels: the message keys, in field order (a JSON array).
pub const FIELDS_KEY: &str = "fields";

/// The `/fmu/<instance>` topic.
pub fn fmu_topic(instance: &str) -> String {
    format!("{FMU_TOPIC_PREFIX}{instance}")
}

/// The `/stimulus/<instance>` topic.
pub fn stimulus_topic(instance: &str) -> String {
    format!("{STIMULUS_TOPIC_PREFIX}{instance}")
}

/// The value type of a logged field: FMI Real; Integer and enumeration; Boolean; String.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Int,
    Bool,
    Str,
}

/// How the `/fmu/*` and `/stimulus/*` messages are encoded (`/log` is always JSON foxglove.Log).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MessageEncoding {
    /// ROS 1 serialization with `ros1msg` schemas: packed little-endian fields, no formatting.
    #[default]
    Ros1,
    /// JSON objects with a jsonschema: human-readable, about twice the writing cost.
    Json,
}

impl std::str::FromStr for MessageEncoding {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "ros1" => Ok(MessageEncoding::Ros1),
            "json" => Ok(MessageEncoding::Json),
            other => Err(format!("unknown MCAP encoding `{other}` (ros1, json)")),
        }
    }
}

/// How the MCAP chunks are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChunkCompression {
    /// zstd in its fast mode ([`ZSTD_LEVEL`]): ~26 % smaller than uncompressed for these float
    /// messages; the default.
    #[default]
    Zstd,
    Lz4,
    /// Fastest to write, largest files.
    None,
}

impl std::str::FromStr for ChunkCompression {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "zstd" => Ok(ChunkCompression::Zstd),
            "lz4" => Ok(ChunkCompression::Lz4),
            "none" => Ok(ChunkCompression::None),
            other => Err(format!(
                "unknown MCAP compression `{other}` (zstd, lz4, none)"
            )),
        }
    }
}

/// How a run's MCAP file is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct McapOptions {
    pub encoding: MessageEncoding,
    pub compression: ChunkCompression,
}

impl std::fmt::Display for MessageEncoding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            MessageEncoding::Ros1 => "ros1",
            MessageEncoding::Json => "json",
        })
    }
}

/// Simulation time → nanoseconds (rounded, saturating at 0).
pub fn time_ns(t: f64) -> u64 {
    let ns = (t * 1e9).round();
    if ns <= 0.0 {
        0
    } else {
        ns as u64
    }
}

/// zstd's level for the chunks: its fast mode, on this thread. The matcher skips ahead where it
/// finds no match, which on these float messages halves zstd's work per byte for a file 4 %
/// larger than level 1 (30.2 vs 29.0 MB on paper_realistic; 40.9 MB uncompressed), and it is what
/// lets the writer thread keep up with the step loop (docs/performance.md). No compressor threads:
/// runs already write on their own thread and sweeps parallelize across runs, so they would only
/// compete with those.
pub const ZSTD_LEVEL: i32 = -3;

/// zstd's level for JSON messages. Text is where the fast mode gives up the most (paper_realistic:
/// 60.9 MB against level 1's 36.7 MB), and a JSON run's writer is bound by formatting the numbers
/// anyway, so level 1.
pub const ZSTD_LEVEL_JSON: i32 = 1;
