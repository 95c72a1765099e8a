//! Reading what `dipc run` left in an output directory: the per-plan metrics JSON (the typed
//! contract [`dipc_plan::results::Results`]) and the runs' MCAP trajectories.
//!
//! Discovery is by content, not by file name: every `*.json` below the directory (up to three
//! levels, `figures/` skipped) that reads as a [`Results`] is one experiment. A run's MCAP is the
//! file its `mcap` field names, relative to the JSON's directory, and [`read_run`] reads it only
//! once its `dipc.origin` record shows that this plan and run wrote it.

use dipc_runner::runfiles::{ros1, RunOrigin};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use dipc_plan::results::Results;

/// One run as the metrics JSON describes it.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    pub name: String,
    pub labels: BTreeMap<String, String>,
    /// `ok`, `terminated`, `failed` or `interrupted` ([`dipc_plan::results::RunOutcome::label`]).
    pub status: String,
    pub error: Option<String>,
    /// Metric name → value; `inf` for a settling time that never settled, NaN for `null`/`nan`.
    pub metrics: BTreeMap<String, f64>,
    pub metric_errors: BTreeMap<String, String>,
    pub mcap: Option<PathBuf>,
}

impl RunRecord {
    /// The run ran to its end: to the stop time (`ok`), or to where an FMU asked to end it
    /// (`terminated`; its metrics cover what ran, docs/master-algorithm.md).
    pub fn ok(&self) -> bool {
        self.status == "ok" || self.status == "terminated"
    }

    /// The value of a metric of a completed run (may be ±∞, never NaN).
    pub fn metric(&self, name: &str) -> Option<f64> {
        if !self.ok() {
            return None;
        }
        self.metrics.get(name).copied().filter(|v| !v.is_nan())
    }
}

/// One plan's results.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    pub name: String,
    /// The plan's content hash, which each of its MCAP files repeats in its `dipc.origin` record.
    pub plan_hash: String,
    /// The metrics JSON it was read from.
    pub source: PathBuf,
    /// Metric names in plan order.
    pub metric_names: Vec<String>,
    pub runs: Vec<RunRecord>,
    /// Every `expect` of the plan, per run it applies to.
    pub expectations: Vec<dipc_plan::results::ExpectationResult>,
    /// The plan's plots and the units of its metrics (empty in files of older runners).
    pub presentation: dipc_plan::Presentation,
}

impl Experiment {
    /// The plan's metric names, else (an older metrics file) the union of the runs' keys.
    pub fn metric_names_or_keys(&self) -> Vec<String> {
        if !self.metric_names.is_empty() {
            return self.metric_names.clone();
        }
        let keys: std::collections::BTreeSet<&String> =
            self.runs.iter().flat_map(|r| r.metrics.keys()).collect();
        keys.into_iter().cloned().collect()
    }

    /// The run called `name`, else the run whose `variant` label is `name`.
    pub fn run(&self, name: &str) -> Option<&RunRecord> {
        self.runs.iter().find(|r| r.name == name).or_else(|| {
            self.runs
                .iter()
                .find(|r| r.labels.get("variant").map(String::as_str) == Some(name))
        })
    }
}

/// A number written as a string: `"inf"`, `"-inf"`, `"nan"` (as the runner writes non-finite
/// values) or decimal text; anything else is NaN.
fn number_str(s: &str) -> f64 {
    match s.trim() {
        "inf" | "+inf" | "Infinity" | "infinity" => f64::INFINITY,
        "-inf" | "-Infinity" | "-infinity" => f64::NEG_INFINITY,
        other => other.parse().unwrap_or(f64::NAN),
    }
}

/// The MCAP a run names: the runner records it relative to the results file's directory, and
/// only there is it looked for, so that a copied or moved directory reads its own files and never
/// the original's. Results of older runners named the path as typed (`../o03/R=1.mcap`) or
/// absolute: of those only the file name is used, beside the results file.
fn resolve_mcap(field: Option<&str>, json_dir: &Path) -> Option<PathBuf> {
    let p = Path::new(field?);
    let escapes = p.is_absolute()
        || p.components()
            .any(|c| !matches!(c, std::path::Component::Normal(_)));
    let inside = if escapes {
        PathBuf::from(p.file_name()?)
    } else {
        p.to_path_buf()
    };
    Some(json_dir.join(inside))
}

/// Parses one metrics JSON document ([`Results`]); `None` if it is not one.
pub fn parse_experiment(text: &str, source: &Path) -> Option<Experiment> {
    let results = Results::from_json(text).ok()?;
    let dir = source.parent().unwrap_or(Path::new("."));
    let runs = results
        .runs
        .into_iter()
        .map(|r| RunRecord {
            status: r.status.label().to_string(),
            metrics: r
                .metrics
                .into_iter()
                .map(|(k, v)| (k, v.map_or(f64::NAN, |m| m.0)))
                .collect(),
            mcap: resolve_mcap(r.mcap.as_deref(), dir),
            name: r.name,
            labels: r.labels,
            error: r.error,
            metric_errors: r.metric_errors,
        })
        .collect();
    Some(Experiment {
        name: results.plan,
        plan_hash: results.plan_hash,
        source: source.to_path_buf(),
        metric_names: results.metrics,
        runs,
        expectations: results.expectations,
        presentation: results.presentation,
    })
}

fn json_files(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            if depth > 0 && p.file_name().is_some_and(|n| n != "figures") {
                json_files(&p, depth - 1, out);
            }
        } else if p.extension().is_some_and(|e| e == "json") {
            out.push(p);
        }
    }
}

/// Every experiment found below `out_dir`, by plan name; later duplicates are reported in the
/// warnings and the most recently modified file wins.
pub fn discover(out_dir: &Path) -> (BTreeMap<String, Experiment>, Vec<String>) {
    let mut files = Vec::new();
    json_files(out_dir, 3, &mut files);
    let mut found: BTreeMap<String, (Experiment, std::time::SystemTime)> = BTreeMap::new();
    let mut warnings = Vec::new();
    for f in files {
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        let Some(exp) = parse_experiment(&text, &f) else {
            continue;
        };
        let mtime = std::fs::metadata(&f)
            .and_then(|m| m.modified())
            .unwrap_or(std::time::UNIX_EPOCH);
        if let Some((old, old_time)) = found.get(&exp.name) {
            let (keep, drop) = if mtime >= *old_time {
                (&f, &old.source)
            } else {
                (&old.source, &f)
            };
            warnings.push(format!(
                "experiment `{}` has two result files; using `{}`, ignoring `{}`",
                exp.name,
                keep.display(),
                drop.display()
            ));
            if mtime < *old_time {
                continue;
            }
        }
        found.insert(exp.name.clone(), (exp, mtime));
    }
    (
        found.into_iter().map(|(k, (e, _))| (k, e)).collect(),
        warnings,
    )
}

/// Logged samples of one instance (`/fmu/<instance>`): times and the requested variables.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    pub t: Vec<f64>,
    pub columns: BTreeMap<String, Vec<f64>>,
}

impl Trajectory {
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.get(name).map(Vec::as_slice)
    }
}

/// What [`read_trajectories`] got from one MCAP file.
#[derive(Debug, Clone, Default)]
pub struct McapContent {
    /// Instance name → its logged variables among the wanted ones.
    pub instances: BTreeMap<String, Trajectory>,
    /// Set when the file ended early or a record was unreadable (what was read is kept).
    pub problem: Option<String>,
    /// The plan recorded in the `dipc.experiment` metadata (`plan_json`), if readable.
    pub plan: Option<dipc_plan::Plan>,
    /// Which plan and run wrote the file (its `dipc.origin` record), if it says.
    pub origin: Option<RunOrigin>,
}

/// The trajectories of `run` of `e` (its MCAP file, the wanted variables), once the file has
/// shown it belongs to these results: its `dipc.origin` record names this plan, content hash and
/// run. `Err` says why not (no file, unreadable, written by another plan or run): the report
/// then draws nothing of the run, rather than another experiment's curves.
pub fn read_run(e: &Experiment, run: &RunRecord, wanted: &[&str]) -> anyhow::Result<McapContent> {
    let Some(path) = &run.mcap else {
        anyhow::bail!("its results name no MCAP file");
    };
    let content = read_trajectories(path, wanted)?;
    match &content.origin {
        Some(o) if o.plan == e.name && o.plan_hash == e.plan_hash && o.run == run.name => {
            Ok(content)
        }
        Some(o) => anyhow::bail!(
            "`{}` holds run `{}` of plan `{}` (content hash {}), not run `{}` of the plan \
             `{}` names (hash {}): its trajectories are not drawn; run `{}` again into its own \
             --out",
            path.display(),
            o.run,
            o.plan,
            short_hash(&o.plan_hash),
            run.name,
            e.source.display(),
            short_hash(&e.plan_hash),
            e.name
        ),
        None => anyhow::bail!(
            "`{}` does not say which plan and run wrote it (no `dipc.origin` record: a file of \
             an older dipc, or not dipc's): its trajectories are not drawn; run `{}` again",
            path.display(),
            e.name
        ),
    }
}

/// The first 12 hex digits of a content hash, enough to tell two apart in a message.
fn short_hash(h: &str) -> &str {
    h.get(..12).unwrap_or(h)
}

/// The plan a `dipc run` MCAP carries in its `dipc.experiment` metadata record (needs the summary
/// section, which the runner always writes).
fn recorded_plan(bytes: &[u8]) -> Option<dipc_plan::Plan> {
    let summary = mcap::Summary::read(bytes).ok()??;
    let idx = summary
        .metadata_indexes
        .iter()
        .find(|i| i.name == "dipc.experiment")?;
    let md = mcap::read::metadata(bytes, idx).ok()?;
    serde_json::from_str(md.metadata.get("plan_json")?).ok()
}

/// At most this many variables are picked out of each message.
pub const MAX_WANTED: usize = 16;

/// Streams one JSON message object, keeping `t` (slot 0) and the wanted keys (slots 1..) as
/// numbers and skipping everything else without building a `Value` (a 120 s run at 1 ms has
/// 120 001 messages per instance).
struct Pick<'a> {
    wanted: &'a [String],
    values: &'a mut [f64; MAX_WANTED + 1],
    present: &'a mut [bool; MAX_WANTED + 1],
}

/// The slot of a key: `Some(0)` for `t`, `Some(i + 1)` for `wanted[i]`, `None` to skip.
struct Slot<'a>(&'a [String]);

/// A JSON number, or `null`/`"nan"`/`"inf"` (as the runner writes non-finite values) → f64.
struct Num;

impl<'de> serde::de::DeserializeSeed<'de> for Pick<'_> {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Pick<'_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON object")
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(slot) = map.next_key_seed(Slot(self.wanted))? {
            match slot {
                Some(i) => {
                    self.values[i] = map.next_value_seed(Num)?;
                    self.present[i] = true;
                }
                None => {
                    map.next_value::<serde::de::IgnoredAny>()?;
                }
            }
        }
        Ok(())
    }
}

impl<'de> serde::de::DeserializeSeed<'de> for Slot<'_> {
    type Value = Option<usize>;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Option<usize>, D::Error> {
        d.deserialize_str(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Slot<'_> {
    type Value = Option<usize>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a key")
    }
    fn visit_str<E: serde::de::Error>(self, k: &str) -> Result<Option<usize>, E> {
        if k == "t" {
            return Ok(Some(0));
        }
        Ok(self.0.iter().position(|w| w == k).map(|i| i + 1))
    }
}

impl<'de> serde::de::DeserializeSeed<'de> for Num {
    type Value = f64;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<f64, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for Num {
    type Value = f64;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a number")
    }
    fn visit_f64<E>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }
    fn visit_i64<E>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_u64<E>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_bool<E>(self, v: bool) -> Result<f64, E> {
        Ok(if v { 1.0 } else { 0.0 })
    }
    fn visit_unit<E>(self) -> Result<f64, E> {
        Ok(f64::NAN)
    }
    fn visit_none<E>(self) -> Result<f64, E> {
        Ok(f64::NAN)
    }
    fn visit_str<E>(self, v: &str) -> Result<f64, E> {
        Ok(number_str(v))
    }
}

/// Where `t` and the wanted variables sit in the messages of one ROS 1 `/fmu/<instance>` channel.
struct Ros1Picker {
    layout: ros1::Layout,
    /// Field index per slot: slot 0 is `t`, slot i + 1 is `wanted[i]` (`None`: not logged).
    fields: Vec<Option<usize>>,
}

impl Ros1Picker {
    /// `None` when the channel has no readable `ros1msg` schema. Field 0 is the time; variables
    /// are found by their FMI name in the `fmi_variables` metadata (field order after `t`), or by
    /// field name only when a channel has no such metadata.
    fn new(channel: &mcap::Channel, wanted: &[&str]) -> Option<Ros1Picker> {
        let schema = channel.schema.as_ref()?;
        if schema.encoding != "ros1msg" {
            return None;
        }
        let layout = ros1::Layout::parse(std::str::from_utf8(&schema.data).ok()?).ok()?;
        let fmi_names = metadata_list(channel, "fmi_variables");
        let mut fields = vec![layout.index_of(ros1::TIME_FIELD).filter(|&f| f == 0)];
        for w in wanted {
            let field = match &fmi_names {
                Some(names) => names.iter().position(|n| n == w).map(|j| j + 1),
                None => layout.index_of(w).filter(|&f| f > 0),
            };
            fields.push(field.filter(|&f| f < layout.fields.len()));
        }
        Some(Ros1Picker { layout, fields })
    }
}

/// A JSON array of strings in a channel's metadata.
fn metadata_list(channel: &mcap::Channel, key: &str) -> Option<Vec<String>> {
    serde_json::from_str(channel.metadata.get(key)?).ok()
}

/// The JSON keys of `wanted` FMI names on a channel: through its `fmi_variables`/`fields`
/// metadata when present (a variable called `t` is written under another key), else the names.
fn json_wanted_keys(channel: &mcap::Channel, wanted: &[&str]) -> Vec<String> {
    match (
        metadata_list(channel, "fmi_variables"),
        metadata_list(channel, "fields"),
    ) {
        (Some(names), Some(keys)) if names.len() == keys.len() => wanted
            .iter()
            .map(|w| {
                // Not logged on this channel: a key no message has (NUL never appears in ours).
                names
                    .iter()
                    .position(|n| n == w)
                    .map_or_else(|| format!("\u{0}not logged: {w}"), |j| keys[j].clone())
            })
            .collect(),
        _ => wanted.iter().map(|w| w.to_string()).collect(),
    }
}

/// Reads the `/fmu/<instance>` channels of an MCAP file (JSON or ROS 1 messages), keeping only `wanted` variables (at most
/// [`MAX_WANTED`]; missing values become NaN so all columns stay aligned with `t`).
pub fn read_trajectories(path: &Path, wanted: &[&str]) -> anyhow::Result<McapContent> {
    let bytes = std::fs::read(path)
        .map_err(|e| anyhow::anyhow!("cannot read `{}`: {e}", path.display()))?;
    // The stream below would report a foreign file only as one that "ends early".
    if !bytes.starts_with(mcap::MAGIC) {
        anyhow::bail!(
            "`{}` is not an MCAP file (no MCAP magic at its start)",
            path.display()
        );
    }
    let mut out = McapContent {
        plan: recorded_plan(&bytes),
        origin: RunOrigin::read(&bytes),
        ..Default::default()
    };
    let stream = mcap::MessageStream::new(&bytes)
        .map_err(|e| anyhow::anyhow!("`{}` is not an MCAP file: {e}", path.display()))?;
    let mut ros1_pickers: BTreeMap<u16, Option<Ros1Picker>> = BTreeMap::new();
    let mut json_keys: BTreeMap<u16, Vec<String>> = BTreeMap::new();
    for msg in stream {
        let msg = match msg {
            Ok(m) => m,
            Err(e) => {
                out.problem = Some(format!("`{}` ends early: {e}", path.display()));
                break;
            }
        };
        let Some(instance) = msg.channel.topic.strip_prefix("/fmu/") else {
            continue;
        };
        if instance.contains('/') {
            continue;
        }
        let mut values = [f64::NAN; MAX_WANTED + 1];
        let mut present = [false; MAX_WANTED + 1];
        let wanted_here = &wanted[..wanted.len().min(MAX_WANTED)];
        match msg.channel.message_encoding.as_str() {
            "json" => {
                let keys = json_keys
                    .entry(msg.channel.id)
                    .or_insert_with(|| json_wanted_keys(&msg.channel, wanted_here));
                let pick = Pick {
                    wanted: keys,
                    values: &mut values,
                    present: &mut present,
                };
                let mut de = serde_json::Deserializer::from_slice(&msg.data);
                if serde::de::DeserializeSeed::deserialize(pick, &mut de).is_err() {
                    continue;
                }
            }
            "ros1" => {
                let picker = ros1_pickers
                    .entry(msg.channel.id)
                    .or_insert_with(|| Ros1Picker::new(&msg.channel, wanted_here));
                let Some(p) = picker else { continue };
                for (slot, field) in p.fields.iter().enumerate() {
                    if let Some(x) = field.and_then(|f| p.layout.value(&msg.data, f)) {
                        values[slot] = x;
                        present[slot] = true;
                    }
                }
            }
            _ => continue,
        }
        let t = values[0];
        if !(present[0] && t.is_finite()) {
            continue;
        }
        // Look up before inserting: no key String allocated per message.
        if !out.instances.contains_key(instance) {
            out.instances
                .insert(instance.to_string(), Trajectory::default());
        }
        let traj = out.instances.get_mut(instance).expect("inserted above");
        let n = traj.t.len();
        traj.t.push(t);
        for (i, &w) in wanted.iter().take(MAX_WANTED).enumerate() {
            if present[i + 1] {
                if !traj.columns.contains_key(w) {
                    traj.columns.insert(w.to_string(), vec![f64::NAN; n]);
                }
                let col = traj.columns.get_mut(w).expect("inserted above");
                col.push(values[i + 1]);
            }
        }
        for col in traj.columns.values_mut() {
            if col.len() < n + 1 {
                col.push(f64::NAN);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_report_json_is_parsed_with_infinities_nulls_and_failures() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("x-LQR.mcap"), b"").unwrap();
        let text = r#"{"plan": "x", "metrics": ["ts_theta0", "po_theta0"], "runs": [
            {"name": "LQR", "labels": {"variant": "LQR", "seed": "3"}, "status": "ok", "error": null,
             "mcap": "/elsewhere/x-LQR.mcap", "metrics": {"ts_theta0": "inf", "po_theta0": 1.5},
             "metric_errors": {}},
            {"name": "FLQR", "labels": {}, "status": "failed", "error": "fmi2DoStep: Discard",
             "mcap": null, "metrics": {"ts_theta0": null}, "metric_errors": {"ts_theta0": "empty"}}
        ]}"#;
        let e = parse_experiment(text, &dir.path().join("x.json")).unwrap();
        assert_eq!(e.name, "x");
        assert_eq!(e.metric_names, ["ts_theta0", "po_theta0"]);
        let lqr = e.run("LQR").unwrap();
        assert_eq!(lqr.metric("ts_theta0"), Some(f64::INFINITY));
        assert_eq!(lqr.metric("po_theta0"), Some(1.5));
        assert_eq!(lqr.labels["seed"], "3");
        assert_eq!(
            lqr.mcap.as_deref(),
            Some(dir.path().join("x-LQR.mcap").as_path())
        );
        let flqr = e.run("FLQR").unwrap();
        assert!(!flqr.ok());
        assert_eq!(flqr.metric("ts_theta0"), None);
        assert_eq!(flqr.error.as_deref(), Some("fmi2DoStep: Discard"));
        assert_eq!(flqr.metric_errors["ts_theta0"], "empty");
    }

    #[test]
    fn trajectories_keep_wanted_columns_aligned_with_time() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.mcap");
        let mut w = mcap::Writer::new(std::io::BufWriter::new(
            std::fs::File::create(&path).unwrap(),
        ))
        .unwrap();
        let ch = w
            .add_channel(0, "/fmu/plant", "json", &BTreeMap::new())
            .unwrap();
        let other = w
            .add_channel(0, "/stimulus/plant", "json", &BTreeMap::new())
            .unwrap();
        let msgs: [(u16, &str); 5] = [
            (
                ch,
                r#"{"t": 0, "theta1": 0.5, "extra": {"nested": [1, 2]}, "u": 1}"#,
            ),
            (other, r#"{"t": 0, "u": {"value": 9, "applied": 9}}"#),
            (ch, r#"{"theta1": null, "t": 0.5, "u": "inf"}"#),
            (ch, r#"{"t": 1.0, "u": -2.5e-3}"#),
            (ch, r#"{"no_time": 1}"#),
        ];
        for (seq, (c, text)) in msgs.iter().enumerate() {
            let header = mcap::records::MessageHeader {
                channel_id: *c,
                sequence: seq as u32,
                log_time: seq as u64,
                publish_time: seq as u64,
            };
            w.write_to_known_channel(&header, text.as_bytes()).unwrap();
        }
        w.finish().unwrap();
        drop(w);
        let c = read_trajectories(&path, &["theta1", "u", "theta2"]).unwrap();
        assert!(c.problem.is_none());
        assert_eq!(c.instances.keys().collect::<Vec<_>>(), ["plant"]);
        let p = &c.instances["plant"];
        assert_eq!(p.t, [0.0, 0.5, 1.0]);
        let th1 = p.column("theta1").unwrap();
        assert_eq!(th1[0], 0.5);
        assert!(th1[1].is_nan() && th1[2].is_nan());
        assert_eq!(p.column("u").unwrap(), [1.0, f64::INFINITY, -2.5e-3]);
        assert!(p.column("theta2").is_none());
    }

    #[test]
    fn json_files_that_are_not_plan_reports_are_ignored() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a.json"), r#"{"hello": 1}"#).unwrap();
        std::fs::write(dir.path().join("b.json"), "not json").unwrap();
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        std::fs::write(
            dir.path().join("sub/c.json"),
            r#"{"plan": "c", "runs": []}"#,
        )
        .unwrap();
        let (exps, warnings) = discover(dir.path());
        assert_eq!(exps.keys().collect::<Vec<_>>(), ["c"]);
        assert!(warnings.is_empty());
    }
}
