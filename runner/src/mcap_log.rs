//! Writes a run's [`Trace`] as an MCAP file (zstd chunks) that Foxglove opens.
//!
//! Channels: `/fmu/<instance>` (fields `t` and every logged variable, schema derived from the
//! modelDescription), `/stimulus/<instance>` (one message per communication point holding `t` and,
//! per stimulated or noisy input of the instance, `value` and `applied`, full rate), both in the
//! chosen [`MessageEncoding`] (binary ROS 1 by default, see [`ros1`]; or JSON with a jsonschema),
//! and `/log` (JSON `foxglove.Log`). Metadata records: `dipc.run`, `dipc.experiment`,
//! `dipc.fmu.<instance>`. `log_time` = `publish_time` = simulation time in ns.
//!
//! The file is written while the step loop runs, by [`BackgroundWriter`] reading the trace's
//! append-only buffers, and finalized when the loop ends, so a run that failed or was interrupted
//! still gets a complete, finalized file with everything simulated until then. The records are
//! written by [`writer`], which builds each chunk in memory and compresses it in one call (the
//! `mcap` crate's `Writer` streams each field into the compressor, which cost as much as the
//! compression itself; see its docs).
//!
//! The bytes are a function of the trace only, not of the writer thread's timing: messages go out
//! in communication-point order (at each point the `/fmu/*` rows in instance order, then the
//! `/stimulus/*` messages in instance order), whatever batches the thread happens to drain, and
//! [`writer`] closes a chunk by its uncompressed size alone. Two runs of one plan give the same
//! file.

use std::collections::BTreeMap;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use serde_json::json;

use crate::column::Column;
use crate::master::{Kind, LoggedInstance, StimulusTrace, Trace};
use fmi2_import::{LogRecord, Status};

pub mod ros1;
pub mod writer;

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

#[derive(Debug, thiserror::Error)]
pub enum McapLogError {
    #[error("cannot create `{}`", path.display())]
    Create {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error("writing the MCAP file failed")]
    Mcap(#[from] mcap::McapError),
    #[error("the MCAP writer thread failed: {0}")]
    Thread(String),
}

/// Provenance of one FMU instance, for the metadata.
#[derive(Debug, Clone)]
pub struct FmuProvenance {
    pub instance: String,
    pub path: String,
    pub guid: String,
    pub sha256: String,
    pub model_name: String,
    pub generation_tool: Option<String>,
}

/// What the metadata records say about the run.
#[derive(Debug, Clone)]
pub struct RunMetadata {
    pub run_name: String,
    pub status: String,
    pub plan_json: String,
    pub experiment_path: Option<String>,
    pub experiment_text: Option<String>,
    pub fmus: Vec<FmuProvenance>,
    pub labels: BTreeMap<String, String>,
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

fn foxglove_log_schema() -> serde_json::Value {
    json!({
        "title": "foxglove.Log",
        "description": "A log message",
        "$comment": "Generated by dipc to match the foxglove.Log schema",
        "type": "object",
        "properties": {
            "timestamp": {
                "type": "object",
                "title": "time",
                "properties": {
                    "sec": {"type": "integer", "minimum": 0},
                    "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
                },
                "description": "Timestamp of log message"
            },
            "level": {
                "title": "foxglove.LogLevel",
                "description": "Log level",
                "oneOf": [
                    {"title": "UNKNOWN", "const": 0},
                    {"title": "DEBUG", "const": 1},
                    {"title": "INFO", "const": 2},
                    {"title": "WARNING", "const": 3},
                    {"title": "ERROR", "const": 4},
                    {"title": "FATAL", "const": 5}
                ]
            },
            "message": {"type": "string", "description": "Log message"},
            "name": {"type": "string", "description": "Process or node name"},
            "file": {"type": "string", "description": "Filename"},
            "line": {"type": "integer", "minimum": 0, "description": "Line number in the file"}
        }
    })
}

fn level(status: Status) -> u8 {
    match status {
        Status::Ok | Status::Pending => 2,
        Status::Warning | Status::Discard => 3,
        Status::Error | Status::Invalid(_) => 4,
        Status::Fatal => 5,
    }
}

fn json_key(name: &str) -> Vec<u8> {
    serde_json::to_vec(name).expect("a string serializes")
}

/// Append a JSON number that round-trips the f64 (non-finite values become `null`).
fn push_number(buf: &mut Vec<u8>, x: f64) {
    serde_json::to_writer(&mut *buf, &x).expect("writing to a Vec cannot fail");
}

type McapWriter = writer::McapWriter<BufWriter<std::fs::File>>;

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

/// Uncompressed bytes after which a chunk is closed (before the next message). A chunk is one zstd
/// frame whose matches reach back across the whole chunk: smaller chunks compress worse, larger
/// ones make the end of a run wait longer (the last chunk is compressed when the run ends) and a
/// reader's seek decompress more. Chunks close by size alone, so their boundaries depend on the
/// bytes only.
const CHUNK_SIZE: u64 = 512 * 1024;

/// One `/fmu/<instance>` channel being written.
struct InstanceChannel {
    logged: LoggedInstance,
    channel_id: u16,
    /// JSON only: the serialized keys, `"name"`.
    json_keys: Vec<Vec<u8>>,
}

/// One `/stimulus/<instance>` channel being written: the samples of every recorded input of one
/// instance, one message per communication point.
struct StimulusGroup {
    /// The instance's recorded inputs, in trace order.
    members: Vec<StimulusTrace>,
    channel_id: u16,
    /// JSON only: the serialized keys, `"name"`, one per member.
    json_keys: Vec<Vec<u8>>,
    /// Communication points written so far (the next message is for point `done`).
    done: usize,
}

impl StimulusGroup {
    /// Points whose samples are complete for every member.
    fn available(&self) -> usize {
        self.members
            .iter()
            // `applied` is pushed after `values`: its length is what is complete.
            .map(|st| st.applied.len().min(st.values.len()))
            .min()
            .unwrap_or(0)
    }
}

/// Name of the metadata record a run file opens with ([`McapStream::create`]).
pub const ORIGIN_METADATA: &str = "dipc.origin";

/// Which plan and run wrote a run file: the `dipc.origin` metadata record, written before the
/// first message so that a file cut short by a kill (and rebuilt by `dipc recover`) still says.
/// Readers compare it with the results file that names the MCAP (`dipc report`), and the runner
/// refuses to overwrite another plan's file in a shared output directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunOrigin {
    pub plan: String,
    /// The plan's content hash ([`crate::exec::plan_hash`]), as in `<plan>.metrics.json`.
    pub plan_hash: String,
    pub run: String,
}

impl RunOrigin {
    fn to_metadata(&self) -> mcap::records::Metadata {
        let metadata = [
            ("plan", &self.plan),
            ("plan_hash", &self.plan_hash),
            ("run", &self.run),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
        mcap::records::Metadata {
            name: ORIGIN_METADATA.into(),
            metadata,
        }
    }

    /// The origin record of an MCAP file's bytes (the whole file or only its beginning, which
    /// holds the record); `None` when the bytes are not an MCAP file or hold no origin (files
    /// of runners before 0.4).
    pub fn read(bytes: &[u8]) -> Option<RunOrigin> {
        let body = bytes.strip_prefix(mcap::MAGIC)?;
        // Records up to the first unreadable one: a cut file, or the prefix a caller read.
        for record in mcap::read::LinearReader::sans_magic(body) {
            match record {
                Ok(mcap::records::Record::Metadata(m)) if m.name == ORIGIN_METADATA => {
                    let field = |k: &str| m.metadata.get(k).cloned();
                    return Some(RunOrigin {
                        plan: field("plan")?,
                        plan_hash: field("plan_hash")?,
                        run: field("run")?,
                    });
                }
                // The origin comes before the first chunk: past it, it is not there.
                Ok(mcap::records::Record::Chunk { .. } | mcap::records::Record::Message { .. }) => {
                    return None
                }
                Ok(_) => {}
                Err(_) => return None,
            }
        }
        None
    }

    /// The origin of the MCAP file at `path` (reads its first 1 MiB at most).
    pub fn read_file(path: &Path) -> Option<RunOrigin> {
        use std::io::Read;
        let mut head = Vec::new();
        std::fs::File::open(path)
            .ok()?
            .take(1 << 20)
            .read_to_end(&mut head)
            .ok()?;
        RunOrigin::read(&head)
    }
}

/// An MCAP file being written from a trace that may still be growing: [`McapStream::create`]
/// writes the schemas and channels, [`McapStream::drain`] (from any thread, as often as wanted)
/// writes the rows and samples published since the last call, [`McapStream::finish`] drains,
/// writes `/log` and the metadata records (status and point counts are only known at the end),
/// and finalizes the file (summary, indexes, footer).
pub struct McapStream {
    w: McapWriter,
    encoding: MessageEncoding,
    buf: Vec<u8>,
    /// One String value being encoded.
    text: Vec<u8>,
    grid: dipc_plan::Grid,
    logged_k: Arc<Column>,
    instances: Vec<InstanceChannel>,
    stimuli: Vec<StimulusGroup>,
    /// The trace's decimation: a row is logged at every point `k` that is a multiple of it.
    decimation: u64,
    /// Logged rows written so far (all instances).
    rows_done: usize,
    /// The communication point whose messages come next.
    next_k: u64,
}

impl McapStream {
    /// Create `path`, write its `dipc.origin` record when given one (first, before any chunk),
    /// and declare the channels of `trace` (its buffers are shared, not copied).
    pub fn create(
        path: &Path,
        trace: &Trace,
        options: McapOptions,
        origin: Option<&RunOrigin>,
    ) -> Result<McapStream, McapLogError> {
        let encoding = options.encoding;
        let file = std::fs::File::create(path).map_err(|e| McapLogError::Create {
            path: path.to_path_buf(),
            source: e,
        })?;
        let opts = writer::WriterOptions {
            compression: options.compression,
            zstd_level: match encoding {
                MessageEncoding::Ros1 => ZSTD_LEVEL,
                MessageEncoding::Json => ZSTD_LEVEL_JSON,
            },
            lz4_level: 1,
            chunk_size: CHUNK_SIZE,
            profile: String::new(),
            library: format!("dipc {}", env!("CARGO_PKG_VERSION")),
        };
        let mut w = McapWriter::new(BufWriter::new(file), opts)?;
        if let Some(origin) = origin {
            w.write_metadata(&origin.to_metadata())?;
        }
        let mut instances = Vec::new();
        for li in &trace.instances {
            let (channel_id, json_keys) = match encoding {
                MessageEncoding::Ros1 => (ros1_instance_channel(&mut w, li)?, Vec::new()),
                MessageEncoding::Json => {
                    let keys = ros1::json_keys(li.vars.iter().map(|v| v.name.as_str()));
                    (
                        json_instance_channel(&mut w, li, &keys)?,
                        keys.iter().map(|k| json_key(k)).collect(),
                    )
                }
            };
            instances.push(InstanceChannel {
                logged: li.clone(),
                channel_id,
                json_keys,
            });
        }
        let mut stimuli = Vec::new();
        if !trace.stimuli.is_empty() {
            // Instances in the order of the trace's logged instances, then any other (an instance
            // may have stimuli but log nothing).
            let mut order: Vec<&str> = Vec::new();
            for name in trace
                .instances
                .iter()
                .map(|li| li.instance.as_str())
                .chain(trace.stimuli.iter().map(|st| st.target.instance.as_str()))
            {
                if !order.contains(&name)
                    && trace.stimuli.iter().any(|st| st.target.instance == name)
                {
                    order.push(name);
                }
            }
            for instance in order {
                let members: Vec<StimulusTrace> = trace
                    .stimuli
                    .iter()
                    .filter(|st| st.target.instance == instance)
                    .cloned()
                    .collect();
                let names: Vec<&str> = members
                    .iter()
                    .map(|st| st.target.variable.as_str())
                    .collect();
                let (channel_id, json_keys) = stimulus_channel(&mut w, encoding, instance, &names)?;
                stimuli.push(StimulusGroup {
                    members,
                    channel_id,
                    json_keys,
                    done: 0,
                });
            }
        }
        Ok(McapStream {
            w,
            encoding,
            buf: Vec::with_capacity(4096),
            text: Vec::new(),
            grid: trace.grid,
            logged_k: Arc::clone(&trace.logged_k),
            instances,
            stimuli,
            decimation: u64::from(trace.decimation.max(1)),
            rows_done: 0,
            next_k: 0,
        })
    }

    /// Every column this stream reads.
    fn columns(&self) -> Vec<Arc<Column>> {
        let mut out = vec![Arc::clone(&self.logged_k)];
        for ic in &self.instances {
            out.push(Arc::clone(&ic.logged.rows));
        }
        for st in self.stimuli.iter().flat_map(|g| &g.members) {
            out.push(Arc::clone(&st.values));
            out.push(Arc::clone(&st.applied));
        }
        out
    }

    fn time(&self, k: u64) -> f64 {
        self.grid.point(k)
    }

    /// Write what the loop has published since the last call, in communication-point order;
    /// returns how many messages that was. Point `k`'s row is written once published; its
    /// stimulus messages once every recorded input of the instance has its sample `k`. Until
    /// `last`, writing stops at the first message that is not published yet, so that the order
    /// never depends on when this is called: the master publishes the row of point `k` (if `k`
    /// is logged) before any stimulus sample of `k`, so a published sample means its point's
    /// row is there too. `last` (the loop has ended: nothing more comes) writes whatever there
    /// is, in the same order.
    pub fn drain(&mut self, last: bool) -> Result<usize, McapLogError> {
        let mut written = 0;
        let rows = self.logged_k.len();
        let available: Vec<usize> = self.stimuli.iter().map(StimulusGroup::available).collect();
        'points: loop {
            let k = self.next_k;
            // The row of point k.
            if self.rows_done < rows {
                let row_k = self.logged_k.get(self.rows_done) as u64;
                if row_k <= k {
                    self.write_row(self.rows_done, row_k)?;
                    written += self.instances.len();
                    self.rows_done += 1;
                    continue 'points;
                }
            } else if !last && k.is_multiple_of(self.decimation) {
                break 'points; // the row of point k is not published yet
            }
            // The stimulus messages of point k, instance by instance.
            for (g, &complete) in available.iter().enumerate() {
                if self.stimuli[g].done as u64 != k {
                    continue; // written (or, when `last`, never complete)
                }
                if (k as usize) < complete {
                    self.write_stimuli(g, k)?;
                    written += 1;
                    self.stimuli[g].done += 1;
                } else if !last {
                    break 'points;
                }
            }
            let more = self.rows_done < rows
                || self
                    .stimuli
                    .iter()
                    .zip(&available)
                    .any(|(g, &n)| g.done < n);
            if last && !more {
                break 'points;
            }
            self.next_k += 1;
            // Free ring slots as we go, so that a loop waiting on a full ring resumes early.
            if self.next_k.is_multiple_of(RELEASE_EVERY) {
                self.release();
            }
        }
        self.release();
        Ok(written)
    }

    /// Tell the trace's columns what is written: a streaming trace may reuse the slots now.
    fn release(&self) {
        let rows = self.rows_done;
        for ic in &self.instances {
            ic.logged.rows.release(rows * ic.logged.vars.len());
        }
        self.logged_k.release(rows);
        for g in &self.stimuli {
            for st in &g.members {
                st.values.release(g.done);
                st.applied.release(g.done);
            }
        }
    }

    /// Logged row `row_i` (point `k`) of every instance.
    fn write_row(&mut self, row_i: usize, k: u64) -> Result<(), McapLogError> {
        let t = self.time(k);
        for ic in &self.instances {
            let li = &ic.logged;
            let width = li.vars.len();
            let values = li.rows.range(row_i * width..(row_i + 1) * width);
            self.buf.clear();
            match self.encoding {
                MessageEncoding::Ros1 => {
                    self.buf.extend_from_slice(&t.to_le_bytes());
                    for (j, (v, x)) in li.vars.iter().zip(values).enumerate() {
                        if v.kind == Kind::Str {
                            string_value(li, j, x, &mut self.text);
                            ros1::push_string(&mut self.buf, &self.text);
                        } else {
                            ros1::push_value(&mut self.buf, v.kind, x);
                        }
                    }
                }
                MessageEncoding::Json => {
                    self.buf.extend_from_slice(b"{\"t\":");
                    push_number(&mut self.buf, t);
                    for (j, ((v, key), x)) in
                        li.vars.iter().zip(&ic.json_keys).zip(values).enumerate()
                    {
                        self.buf.push(b',');
                        self.buf.extend_from_slice(key);
                        self.buf.push(b':');
                        match v.kind {
                            Kind::Str => {
                                string_value(li, j, x, &mut self.text);
                                let text = String::from_utf8_lossy(&self.text);
                                serde_json::to_writer(&mut self.buf, text.as_ref())
                                    .expect("writing to a Vec cannot fail");
                            }
                            Kind::Real => push_number(&mut self.buf, x),
                            Kind::Int => {
                                let _ = write!(self.buf, "{}", x as i64);
                            }
                            Kind::Bool => self.buf.extend_from_slice(if x != 0.0 {
                                b"true"
                            } else {
                                b"false"
                            }),
                        }
                    }
                    self.buf.push(b'}');
                }
            }
            write_message(&mut self.w, ic.channel_id, row_i, t, &self.buf)?;
        }
        Ok(())
    }

    /// The `/stimulus/<instance>` message of group `g` at point `k`.
    fn write_stimuli(&mut self, g: usize, k: u64) -> Result<(), McapLogError> {
        let t = self.time(k);
        let group = &self.stimuli[g];
        let i = k as usize;
        self.buf.clear();
        match self.encoding {
            MessageEncoding::Ros1 => {
                self.buf.extend_from_slice(&t.to_le_bytes());
                for st in &group.members {
                    self.buf.extend_from_slice(&st.values.get(i).to_le_bytes());
                    self.buf.extend_from_slice(&st.applied.get(i).to_le_bytes());
                }
            }
            MessageEncoding::Json => {
                self.buf.extend_from_slice(b"{\"t\":");
                push_number(&mut self.buf, t);
                for (st, key) in group.members.iter().zip(&group.json_keys) {
                    self.buf.push(b',');
                    self.buf.extend_from_slice(key);
                    self.buf.extend_from_slice(b":{\"value\":");
                    push_number(&mut self.buf, st.values.get(i));
                    self.buf.extend_from_slice(b",\"applied\":");
                    push_number(&mut self.buf, st.applied.get(i));
                    self.buf.push(b'}');
                }
                self.buf.push(b'}');
            }
        }
        write_message(&mut self.w, group.channel_id, i, t, &self.buf)
    }

    /// Drain, then write `/log` (the trace's FMU messages, then `extra_log`, e.g. the failure)
    /// and the metadata records, and finalize the file.
    pub fn finish(
        mut self,
        trace: &Trace,
        meta: &RunMetadata,
        extra_log: &[LogRecord],
    ) -> Result<(), McapLogError> {
        self.drain(true)?;
        let w = &mut self.w;
        // Log channel (always present, so readers find it).
        let sid = w.add_schema(
            "foxglove.Log",
            "jsonschema",
            &serde_json::to_vec(&foxglove_log_schema()).expect("schema serializes"),
        )?;
        let cid = w.add_channel(sid, "/log", "json", &BTreeMap::new())?;
        for (seq, r) in trace.messages.iter().chain(extra_log).enumerate() {
            let t = if r.time.is_finite() {
                r.time
            } else {
                trace.start
            };
            let ns = time_ns(t);
            let msg = json!({
                "timestamp": {"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000},
                "level": level(r.status),
                "message": r.message,
                "name": r.instance,
                "file": r.category,
                "line": 0
            });
            let data = serde_json::to_vec(&msg).expect("log serializes");
            write_message(w, cid, seq, t, &data)?;
        }
        write_metadata(w, trace, meta)?;
        self.w.finish()?;
        Ok(())
    }
}

/// An [`McapStream`] drained on its own thread while the master loop runs, so that encoding,
/// compression and I/O overlap the simulation instead of following it. The master only pushes
/// into the trace's [`Column`]s (atomic stores); this thread polls their lengths and sleeps
/// briefly when it has caught up, so the step loop never waits, locks or makes a system call.
pub struct BackgroundWriter {
    done: Arc<AtomicBool>,
    handle: Option<std::thread::JoinHandle<Result<McapStream, McapLogError>>>,
}

/// How long the writer thread sleeps once it has (nearly) caught up with the loop.
const WRITER_IDLE: std::time::Duration = std::time::Duration::from_micros(500);
/// Fewer messages than this in one drain count as caught up.
const WRITER_BATCH: usize = 1024;
/// A drain releases the ring slots it has written every this many communication points.
const RELEASE_EVERY: u64 = 4096;

impl BackgroundWriter {
    pub fn spawn(mut stream: McapStream) -> Result<BackgroundWriter, McapLogError> {
        let done = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&done);
        let close = CloseOnExit(stream.columns());
        let handle = std::thread::Builder::new()
            .name("dipc-mcap".into())
            .spawn(move || loop {
                // However this thread ends (an I/O error, a panic), the loop must not wait for
                // it on a full ring.
                let _close = &close;
                // Read the flag before draining: whatever was pushed before it was set is then
                // visible to this (last) drain.
                let finished = flag.load(Ordering::Acquire);
                let written = stream.drain(finished)?;
                if finished {
                    return Ok(stream);
                }
                // Caught up (or nearly): wait for a batch instead of following the loop row by
                // row, which would bounce the newest rows' cache lines between the two cores.
                if written < WRITER_BATCH {
                    std::thread::sleep(WRITER_IDLE);
                }
            })
            .map_err(|e| McapLogError::Thread(format!("cannot start it: {e}")))?;
        Ok(BackgroundWriter {
            done,
            handle: Some(handle),
        })
    }

    /// The simulation is over: let the thread write the rest and hand the stream back (for
    /// [`McapStream::finish`]).
    pub fn stop(mut self) -> Result<McapStream, McapLogError> {
        self.done.store(true, Ordering::Release);
        let handle = self.handle.take().expect("joined only here");
        handle.join().map_err(|p| {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            McapLogError::Thread(format!("it panicked: {what}"))
        })?
    }
}

/// Closes the columns a writer thread reads when the thread ends.
struct CloseOnExit(Vec<Arc<Column>>);

impl Drop for CloseOnExit {
    fn drop(&mut self) {
        for c in &self.0 {
            c.close();
        }
    }
}

impl Drop for BackgroundWriter {
    /// Dropped without [`BackgroundWriter::stop`] (an unwinding caller): the thread still ends,
    /// after a last drain, instead of polling forever. The file then lacks `/log` and the
    /// metadata records; it is still closed with a summary and footer, since the mcap crate's
    /// `Writer` finishes itself when dropped.
    fn drop(&mut self) {
        self.done.store(true, Ordering::Release);
    }
}

/// The logged String of variable `j` whose row value is `x` (an index into its change log; NaN
/// when it was not kept: empty), into `out`.
fn string_value(li: &LoggedInstance, j: usize, x: f64, out: &mut Vec<u8>) {
    out.clear();
    if let Some(col) = li.strings.get(j).and_then(Option::as_ref) {
        if x >= 0.0 && (x as usize) < col.len() {
            col.read_into(x as usize, out);
        }
    }
}

/// One message at time `t` (sequence = index on the channel).
fn write_message(
    w: &mut McapWriter,
    channel_id: u16,
    sequence: usize,
    t: f64,
    data: &[u8],
) -> Result<(), McapLogError> {
    let ns = time_ns(t);
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id,
            sequence: sequence as u32,
            log_time: ns,
            publish_time: ns,
        },
        data,
    )?;
    Ok(())
}

/// `/fmu/<instance>` as ROS 1: `t` then every logged variable, packed (see [`ros1`]).
fn ros1_instance_channel(w: &mut McapWriter, li: &LoggedInstance) -> Result<u16, McapLogError> {
    let fields = ros1::field_names(li.vars.iter().map(|v| v.name.as_str()));
    let mut schema = format!(
        "# Variables of FMU instance `{}` ({}), one message per logged communication point.\n\
         # The FMI names, in field order, are in the channel metadata `fmi_variables`.\n\
         # simulation time [s]\nfloat64 {}\n",
        ros1::comment(&li.instance),
        ros1::comment(&li.model_name),
        ros1::TIME_FIELD
    );
    for (v, f) in li.vars.iter().zip(&fields) {
        let mut about = String::new();
        if *f != v.name {
            about = format!("FMI `{}`", v.name);
        }
        if let Some(d) = &v.description {
            about = if about.is_empty() {
                d.clone()
            } else {
                format!("{about}: {d}")
            };
        }
        if let Some(u) = &v.unit {
            about = format!("{about} [{u}]");
        }
        if !about.trim().is_empty() {
            schema.push_str(&format!("# {}\n", ros1::comment(about.trim())));
        }
        schema.push_str(&format!("{} {f}\n", ros1::type_name(v.kind)));
    }
    // One schema per instance: instances of one model may log different variables, and
    // Foxglove knows message types by name.
    let type_name = format!(
        "dipc/{}",
        ros1::field_names([format!("{}_{}", li.model_name, li.instance).as_str()])[0]
    );
    let sid = w.add_schema(&type_name, "ros1msg", schema.as_bytes())?;
    let channel_meta = channel_metadata(li, &fields);
    Ok(w.add_channel(sid, &format!("/fmu/{}", li.instance), "ros1", &channel_meta)?)
}

/// Metadata of an `/fmu/<instance>` channel: `fmi_variables`, the FMI names of the logged
/// variables, and `fields`, their field (ROS 1) or key (JSON) names in the messages, in the same
/// order, after `t`.
fn channel_metadata(li: &LoggedInstance, fields: &[String]) -> BTreeMap<String, String> {
    let names: Vec<&String> = li.vars.iter().map(|v| &v.name).collect();
    BTreeMap::from([
        (
            "fmi_variables".to_string(),
            serde_json::to_string(&names).expect("names serialize"),
        ),
        (
            "fields".to_string(),
            serde_json::to_string(fields).expect("names serialize"),
        ),
    ])
}

/// `/fmu/<instance>` as JSON `{"t": s, "<var>": value, …}` with a jsonschema.
fn json_instance_channel(
    w: &mut McapWriter,
    li: &LoggedInstance,
    keys: &[String],
) -> Result<u16, McapLogError> {
    let mut props = serde_json::Map::new();
    props.insert(
        "t".into(),
        json!({"type": "number", "description": "simulation time [s]", "unit": "s"}),
    );
    for (v, key) in li.vars.iter().zip(keys) {
        let ty = match v.kind {
            Kind::Real => "number",
            Kind::Int => "integer",
            Kind::Bool => "boolean",
            Kind::Str => "string",
        };
        let mut desc = v.description.clone().unwrap_or_default();
        if *key != v.name {
            desc = format!("FMI `{}`: {desc}", v.name);
        }
        if let Some(u) = &v.unit {
            desc = if desc.is_empty() {
                format!("[{u}]")
            } else {
                format!("{desc} [{u}]")
            };
        }
        let mut p = serde_json::Map::new();
        p.insert("type".into(), json!(ty));
        if !desc.is_empty() {
            p.insert("description".into(), json!(desc));
        }
        if let Some(u) = &v.unit {
            p.insert("unit".into(), json!(u));
        }
        props.insert(key.clone(), serde_json::Value::Object(p));
    }
    let schema = json!({
        "title": format!("dipc.fmu.{}", li.model_name),
        "description": format!("Variables of FMU instance `{}` ({}), one message per logged communication point", li.instance, li.model_name),
        "type": "object",
        "properties": props,
        "required": std::iter::once("t".to_string()).chain(keys.iter().cloned()).collect::<Vec<_>>(),
    });
    let sid = w.add_schema(
        &format!("dipc.fmu.{}", li.model_name),
        "jsonschema",
        &serde_json::to_vec(&schema).expect("schema serializes"),
    )?;
    let channel_meta = channel_metadata(li, keys);
    Ok(w.add_channel(sid, &format!("/fmu/{}", li.instance), "json", &channel_meta)?)
}

/// What `value` and `applied` are, for the schemas.
const VALUE_ABOUT: &str = "stimulus and noise part added by the master at t_k";
const APPLIED_ABOUT: &str = "the value passed to fmi2SetReal before the step from t_k";

/// The `/stimulus/<instance>` channel of the recorded inputs `names` of `instance` (one schema per
/// instance: instances have different inputs); returns its id and, for JSON, the keys.
///
/// ROS 1: `t`, then one `dipc/StimulusSample` field per input (`value`, `applied`), a nested
/// message type defined in the same schema text (the `MSG:` section ROS 1 tools expect), so that
/// Foxglove's message path is `/stimulus/<instance>.<input>.applied` in both encodings. JSON:
/// `{"t": s, "<input>": {"value": x, "applied": y}, …}`. The channel metadata lists the inputs'
/// FMI names (`fmi_variables`) and their field or key names (`fields`), in message order.
fn stimulus_channel(
    w: &mut McapWriter,
    encoding: MessageEncoding,
    instance: &str,
    names: &[&str],
) -> Result<(u16, Vec<Vec<u8>>), McapLogError> {
    let topic = format!("/stimulus/{instance}");
    let about = format!(
        "The exact samples the master applied to the stimulated or noisy inputs of FMU instance \
         `{instance}` at one communication point"
    );
    let meta = |fields: &[String]| {
        BTreeMap::from([
            (
                "fmi_variables".to_string(),
                serde_json::to_string(names).expect("names serialize"),
            ),
            (
                "fields".to_string(),
                serde_json::to_string(fields).expect("names serialize"),
            ),
        ])
    };
    Ok(match encoding {
        MessageEncoding::Ros1 => {
            let fields = ros1::field_names(names.iter().copied());
            let mut schema = format!(
                "# {}.\n# The FMI names, in field order, are in the channel metadata \
                 `fmi_variables`.\n# communication point t_k [s]\nfloat64 {}\n",
                ros1::comment(&about),
                ros1::TIME_FIELD
            );
            for (name, f) in names.iter().zip(&fields) {
                if *f != *name {
                    schema.push_str(&format!("# FMI `{}`\n", ros1::comment(name)));
                }
                schema.push_str(&format!("{STIMULUS_SAMPLE_TYPE} {f}\n"));
            }
            schema.push_str(&format!(
                "{}\nMSG: {STIMULUS_SAMPLE_TYPE}\n# {VALUE_ABOUT}\nfloat64 value\n\
                 # {APPLIED_ABOUT}\nfloat64 applied\n",
                "=".repeat(80)
            ));
            let type_name = format!("dipc/Stimulus_{}", ros1::field_names([instance])[0]);
            let sid = w.add_schema(&type_name, "ros1msg", schema.as_bytes())?;
            let cid = w.add_channel(sid, &topic, "ros1", &meta(&fields))?;
            (cid, Vec::new())
        }
        MessageEncoding::Json => {
            let keys = ros1::json_keys(names.iter().copied());
            let mut props = serde_json::Map::new();
            props.insert(
                "t".into(),
                json!({"type": "number", "description": "communication point t_k [s]", "unit": "s"}),
            );
            for key in &keys {
                props.insert(
                    key.clone(),
                    json!({
                        "type": "object",
                        "properties": {
                            "value": {"type": "number", "description": VALUE_ABOUT},
                            "applied": {"type": "number", "description": APPLIED_ABOUT}
                        },
                        "required": ["value", "applied"]
                    }),
                );
            }
            let schema = json!({
                "title": format!("dipc.stimulus.{instance}"),
                "description": about,
                "type": "object",
                "properties": props,
                "required": std::iter::once("t".to_string()).chain(keys.iter().cloned()).collect::<Vec<_>>(),
            });
            let sid = w.add_schema(
                &format!("dipc.stimulus.{instance}"),
                "jsonschema",
                &serde_json::to_vec(&schema).expect("schema serializes"),
            )?;
            let cid = w.add_channel(sid, &topic, "json", &meta(&keys))?;
            (cid, keys.iter().map(|k| json_key(k)).collect())
        }
    })
}

/// The ROS 1 type of one input's sample in a `/stimulus/<instance>` message.
const STIMULUS_SAMPLE_TYPE: &str = "dipc/StimulusSample";

/// The `dipc.run`, `dipc.experiment` and `dipc.fmu.<instance>` metadata records.
fn write_metadata(
    w: &mut McapWriter,
    trace: &Trace,
    meta: &RunMetadata,
) -> Result<(), McapLogError> {
    let mut run_md = BTreeMap::new();
    run_md.insert(
        "runner_version".into(),
        env!("CARGO_PKG_VERSION").to_string(),
    );
    run_md.insert("run_name".into(), meta.run_name.clone());
    run_md.insert("status".into(), meta.status.clone());
    run_md.insert("start".into(), format!("{}", trace.start));
    run_md.insert("step".into(), format!("{}", trace.step));
    run_md.insert("n_steps".into(), trace.n_steps.to_string());
    run_md.insert(
        "completed_points".into(),
        trace.completed.map(|c| c + 1).unwrap_or(0).to_string(),
    );
    run_md.insert("decimation".into(), trace.decimation.to_string());
    for (k, v) in &meta.labels {
        run_md.insert(format!("label.{k}"), v.clone());
    }
    w.write_metadata(&mcap::records::Metadata {
        name: "dipc.run".into(),
        metadata: run_md,
    })?;
    let mut exp = BTreeMap::new();
    exp.insert("plan_json".into(), meta.plan_json.clone());
    if let Some(p) = &meta.experiment_path {
        exp.insert("path".into(), p.clone());
    }
    if let Some(t) = &meta.experiment_text {
        exp.insert("text".into(), t.clone());
    }
    w.write_metadata(&mcap::records::Metadata {
        name: "dipc.experiment".into(),
        metadata: exp,
    })?;
    for f in &meta.fmus {
        let mut m = BTreeMap::new();
        m.insert("instance".into(), f.instance.clone());
        m.insert("path".into(), f.path.clone());
        m.insert("guid".into(), f.guid.clone());
        m.insert("sha256".into(), f.sha256.clone());
        m.insert("model_name".into(), f.model_name.clone());
        if let Some(g) = &f.generation_tool {
            m.insert("generation_tool".into(), g.clone());
        }
        w.write_metadata(&mcap::records::Metadata {
            name: format!("dipc.fmu.{}", f.instance),
            metadata: m,
        })?;
    }

    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::master::LoggedVar;

    /// A trace being filled row by row from this thread while the writer thread drains it.
    fn growing_trace(rows: usize) -> Trace {
        growing_trace_in(rows, |n| Column::with_capacity(n).unwrap())
    }

    /// [`growing_trace`] with its columns made by `column(values)`.
    fn growing_trace_in(rows: usize, column: impl Fn(usize) -> Column) -> Trace {
        let var = |name: &str, kind| LoggedVar {
            name: name.into(),
            kind,
            unit: None,
            description: None,
        };
        Trace {
            start: 1.0,
            step: 0.5,
            n_steps: rows as u64 - 1,
            grid: dipc_plan::Grid {
                start: 1.0,
                step: 0.5,
                n: rows as u64 - 1,
                last: 1.0 + (rows - 1) as f64 * 0.5,
                short_final_step: false,
            },
            completed: None,
            decimation: 1,
            logged_k: Arc::new(column(rows)),
            instances: vec![LoggedInstance {
                instance: "a".into(),
                model_name: "M".into(),
                vars: vec![var("x", Kind::Real), var("n", Kind::Int)],
                rows: Arc::new(column(2 * rows)),
                strings: vec![None, None],
            }],
            metrics: vec![],
            stimuli: vec![],
            messages: vec![],
        }
    }

    fn meta() -> RunMetadata {
        RunMetadata {
            run_name: "r".into(),
            status: "ok".into(),
            plan_json: "{}".into(),
            experiment_path: None,
            experiment_text: None,
            fmus: vec![],
            labels: BTreeMap::new(),
        }
    }

    #[test]
    fn the_origin_record_is_read_back_from_the_whole_file_and_from_a_file_cut_short() {
        const ROWS: usize = 100_000;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("origin.mcap");
        let mut trace = growing_trace(ROWS);
        let origin = RunOrigin {
            plan: "a".into(),
            plan_hash: "0123abcd".into(),
            run: "LQR".into(),
        };
        let stream =
            McapStream::create(&path, &trace, McapOptions::default(), Some(&origin)).unwrap();
        let li = &trace.instances[0];
        for k in 0..ROWS {
            assert!(li.rows.push(k as f64));
            assert!(li.rows.push(1.0));
            assert!(trace.logged_k.push(k as f64));
        }
        trace.completed = Some(ROWS as u64 - 1);
        stream.finish(&trace, &meta(), &[]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let chunks = mcap::Summary::read(&bytes)
            .unwrap()
            .unwrap()
            .chunk_indexes
            .len();
        assert!(
            chunks >= 3,
            "{chunks} chunks: the cut below must end inside the data"
        );
        assert_eq!(RunOrigin::read(&bytes), Some(origin.clone()));
        assert_eq!(RunOrigin::read_file(&path), Some(origin.clone()));
        // A kill leaves the beginning: the origin is there before the first chunk.
        assert_eq!(RunOrigin::read(&bytes[..bytes.len() / 3]), Some(origin));
        // A file written without one says nothing, and neither does a foreign file.
        let plain = dir.path().join("plain.mcap");
        McapStream::create(&plain, &trace, McapOptions::default(), None)
            .unwrap()
            .finish(&trace, &meta(), &[])
            .unwrap();
        assert_eq!(RunOrigin::read_file(&plain), None);
        assert_eq!(RunOrigin::read(b"PK\x03\x04 not an MCAP"), None);
    }

    #[test]
    fn the_writer_thread_writes_every_row_published_while_it_runs_in_order() {
        const ROWS: usize = 20_000;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("live.mcap");
        let mut trace = growing_trace(ROWS);
        let writer = BackgroundWriter::spawn(
            McapStream::create(&path, &trace, McapOptions::default(), None).unwrap(),
        )
        .unwrap();
        let li = &trace.instances[0];
        for k in 0..ROWS {
            assert!(li.rows.push(k as f64 * 0.25));
            assert!(li.rows.push((k % 1000) as f64));
            assert!(trace.logged_k.push(k as f64));
            if k % 5000 == 0 {
                // Let the writer catch up and go idle at least once.
                std::thread::sleep(std::time::Duration::from_millis(3));
            }
        }
        trace.completed = Some(ROWS as u64 - 1);
        let stream = writer.stop().unwrap();
        stream.finish(&trace, &meta(), &[]).unwrap();

        let bytes = std::fs::read(&path).unwrap();
        let layout = ros1::Layout::parse("float64 t\nfloat64 x\nint32 n\n").unwrap();
        let mut k = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            if m.channel.topic != "/fmu/a" {
                continue;
            }
            assert_eq!(m.sequence, k as u32);
            assert_eq!(layout.value(&m.data, 0), Some(1.0 + 0.5 * k as f64));
            assert_eq!(layout.value(&m.data, 1), Some(k as f64 * 0.25));
            assert_eq!(layout.value(&m.data, 2), Some((k % 1000) as f64));
            k += 1;
        }
        assert_eq!(k, ROWS, "every row, once");
        let summary = mcap::Summary::read(&bytes).unwrap().expect("finalized");
        assert!(summary
            .metadata_indexes
            .iter()
            .any(|i| i.name == "dipc.run"));
    }

    #[test]
    fn a_writer_streaming_from_rings_releases_them_and_writes_every_row_once_in_order() {
        const ROWS: usize = 50_000;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ring.mcap");
        // Rings of 64 rows and 64 samples: the loop below laps them hundreds of times, waiting for
        // the writer.
        let mut trace = growing_trace_in(ROWS, |n| Column::ring(n.min(128)).unwrap());
        trace.stimuli = vec![StimulusTrace {
            target: dipc_plan::VarRef {
                instance: "a".into(),
                variable: "u".into(),
            },
            values: Arc::new(Column::ring(64).unwrap()),
            applied: Arc::new(Column::ring(64).unwrap()),
        }];
        let writer = BackgroundWriter::spawn(
            McapStream::create(&path, &trace, McapOptions::default(), None).unwrap(),
        )
        .unwrap();
        let li = &trace.instances[0];
        let st = &trace.stimuli[0];
        for k in 0..ROWS {
            // The master's order: the row of point k, then the samples applied at k.
            assert!(li.rows.push(k as f64 * 0.25) && li.rows.push((k % 1000) as f64));
            assert!(trace.logged_k.push(k as f64));
            assert!(st.values.push(-(k as f64)) && st.applied.push(k as f64 * 2.0));
        }
        let waits = [&st.values, &st.applied, &li.rows, &trace.logged_k].map(|c| c.waits());
        assert!(waits.iter().sum::<u64>() > 0, "the loop lapped the writer");
        trace.completed = Some(ROWS as u64 - 1);
        writer.stop().unwrap().finish(&trace, &meta(), &[]).unwrap();

        let bytes = std::fs::read(&path).unwrap();
        let row = ros1::Layout::parse("float64 t\nfloat64 x\nint32 n\n").unwrap();
        // One input: `t`, then its `dipc/StimulusSample` (value, applied), packed.
        let stim = ros1::Layout::parse("float64 t\nfloat64 value\nfloat64 applied\n").unwrap();
        let (mut k, mut j) = (0, 0);
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            match m.channel.topic.as_str() {
                "/fmu/a" => {
                    assert_eq!(m.sequence, k as u32);
                    assert_eq!(row.value(&m.data, 1), Some(k as f64 * 0.25));
                    assert_eq!(row.value(&m.data, 2), Some((k % 1000) as f64));
                    k += 1;
                }
                "/stimulus/a" => {
                    assert_eq!(m.sequence, j as u32);
                    assert_eq!(stim.value(&m.data, 1), Some(-(j as f64)));
                    assert_eq!(stim.value(&m.data, 2), Some(j as f64 * 2.0));
                    j += 1;
                }
                _ => {}
            }
        }
        assert_eq!((k, j), (ROWS, ROWS), "every row and sample, once");
    }

    /// A trace of `points` points with decimation 3 and stimulus samples on two inputs of the
    /// logged instance `a` and one of `b` (not logged), filled in the master's order by `fill`
    /// while `writer` (if any) drains it; returns the file's bytes.
    fn write_stimulated_trace(
        dir: &Path,
        name: &str,
        points: usize,
        options: McapOptions,
        live: bool,
        pause: impl Fn(usize) -> Option<std::time::Duration>,
    ) -> Vec<u8> {
        let path = dir.join(name);
        let mut trace = growing_trace(points);
        trace.decimation = 3;
        let stim = |instance: &str, variable: &str| StimulusTrace {
            target: dipc_plan::VarRef {
                instance: instance.into(),
                variable: variable.into(),
            },
            values: Arc::new(Column::with_capacity(points).unwrap()),
            applied: Arc::new(Column::with_capacity(points).unwrap()),
        };
        trace.stimuli = vec![stim("a", "u"), stim("b", "v"), stim("a", "w")];
        let stream = McapStream::create(&path, &trace, options, None).unwrap();
        let (mut writer, mut stream) = if live {
            (Some(BackgroundWriter::spawn(stream).unwrap()), None)
        } else {
            (None, Some(stream))
        };
        let li = &trace.instances[0];
        for k in 0..points {
            if k % 3 == 0 {
                assert!(li.rows.push((k as f64).sqrt()) && li.rows.push((k % 7) as f64));
                assert!(trace.logged_k.push(k as f64));
            }
            if k + 1 < points {
                for (j, st) in trace.stimuli.iter().enumerate() {
                    assert!(st.values.push((k * (j + 1)) as f64 * 1e-3));
                    assert!(st.applied.push(-(k as f64) - j as f64));
                }
            }
            if let Some(d) = pause(k) {
                std::thread::sleep(d);
            }
        }
        trace.completed = Some(points as u64 - 1);
        let stream = match writer.take() {
            Some(w) => w.stop().unwrap(),
            None => stream.take().unwrap(),
        };
        stream.finish(&trace, &meta(), &[]).unwrap();
        std::fs::read(&path).unwrap()
    }

    #[test]
    fn the_file_does_not_depend_on_the_writer_threads_timing() {
        const POINTS: usize = 30_000;
        let dir = tempfile::tempdir().unwrap();
        for options in [
            McapOptions::default(),
            McapOptions {
                encoding: MessageEncoding::Json,
                compression: ChunkCompression::None,
            },
        ] {
            // Written at the end in one drain; while the loop runs, caught up often; and behind.
            let at_end =
                write_stimulated_trace(dir.path(), "end.mcap", POINTS, options, false, |_| None);
            let live =
                write_stimulated_trace(dir.path(), "live.mcap", POINTS, options, true, |k| {
                    (k % 997 == 0).then(|| std::time::Duration::from_micros(700))
                });
            let bursts =
                write_stimulated_trace(dir.path(), "bursts.mcap", POINTS, options, true, |k| {
                    (k % 7919 == 0).then(|| std::time::Duration::from_millis(2))
                });
            assert!(
                at_end == live,
                "{options:?}: a live writer wrote other bytes"
            );
            assert!(
                at_end == bursts,
                "{options:?}: another timing wrote other bytes"
            );

            // In point order: at each point the row of `a`, then `/stimulus/a`, then `/stimulus/b`.
            let mut last: Option<(u64, usize)> = None;
            let rank = |topic: &str| match topic {
                "/fmu/a" => 0,
                "/stimulus/a" => 1,
                "/stimulus/b" => 2,
                _ => 3,
            };
            let mut counts = [0usize; 4];
            for m in mcap::MessageStream::new(&at_end).unwrap() {
                let m = m.unwrap();
                let key = (m.log_time, rank(&m.channel.topic));
                counts[key.1] += 1;
                if key.1 < 3 {
                    assert!(last.is_none_or(|l| l < key), "{key:?} after {last:?}");
                    last = Some(key);
                }
            }
            assert_eq!(counts[..3], [POINTS.div_ceil(3), POINTS - 1, POINTS - 1]);
        }
    }

    #[test]
    fn a_stimulus_message_holds_every_input_of_its_instance_in_trace_order() {
        let dir = tempfile::tempdir().unwrap();
        let bytes = write_stimulated_trace(
            dir.path(),
            "s.mcap",
            10,
            McapOptions::default(),
            false,
            |_| None,
        );
        // `a` has u (trace input 0) and w (input 2): t, then (value, applied) of each.
        let layout = ros1::Layout::parse(
            "float64 t\nfloat64 u_value\nfloat64 u_applied\nfloat64 w_value\nfloat64 w_applied\n",
        )
        .unwrap();
        let mut n = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            if m.channel.topic != "/stimulus/a" {
                continue;
            }
            let k = m.sequence as f64;
            assert_eq!(layout.value(&m.data, 0), Some(1.0 + 0.5 * k));
            assert_eq!(layout.value(&m.data, 1), Some(k * 1e-3));
            assert_eq!(layout.value(&m.data, 2), Some(-k));
            assert_eq!(layout.value(&m.data, 3), Some(k * 3.0 * 1e-3));
            assert_eq!(layout.value(&m.data, 4), Some(-k - 2.0));
            assert_eq!(m.data.len(), 5 * 8);
            assert_eq!(m.channel.metadata["fmi_variables"], r#"["u","w"]"#);
            n += 1;
        }
        assert_eq!(n, 9, "points 0..=8 have samples");
    }

    #[test]
    fn a_writer_dropped_without_stop_ends_its_thread() {
        let dir = tempfile::tempdir().unwrap();
        let trace = growing_trace(4);
        let path = dir.path().join("dropped.mcap");
        let writer = BackgroundWriter::spawn(
            McapStream::create(&path, &trace, McapOptions::default(), None).unwrap(),
        )
        .unwrap();
        let handle = writer.handle.as_ref().unwrap().thread().clone();
        drop(writer);
        // The thread sees the flag within one idle period; a hung thread would fail this wait.
        for _ in 0..2000 {
            if Arc::strong_count(&trace.logged_k) == 1 {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        assert_eq!(
            Arc::strong_count(&trace.logged_k),
            1,
            "thread {:?} still holds the trace",
            handle.name()
        );
    }
}
