//! Reading what `dipc run` left in an output directory: the per-plan metrics JSON (the typed
//! contract [`dipc_plan::results::Results`]) and the runs' MCAP trajectories.
//!
//! Discovery is by content, not by file name: every `*.json` below the directory (up to three
//! levels, `figures/` skipped) that reads as a [`Results`] is one experiment. A run's MCAP is the
//! file its `mcap` field names, relative to the JSON's directory, and [`read_run`] reads it only
//! once its `dipc.origin` record shows that this plan and run wrote it.

use dipc_runfiles::layout::EXPERIMENT_METADATA;
pub use dipc_runfiles::read::Trajectory;
use dipc_runfiles::read::{metadata_record, read_wanted};
use dipc_runfiles::RunOrigin;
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
    let record = metadata_record(bytes, EXPERIMENT_METADATA)?;
    serde_json::from_str(record.get("plan_json")?).ok()
}

/// Reads the `/fmu/<instance>` channels of an MCAP file, keeping only `wanted` variables
/// ([`dipc_runfiles::read::read_wanted`]), with the plan and origin the file records.
pub fn read_trajectories(path: &Path, wanted: &[&str]) -> anyhow::Result<McapContent> {
    let bytes = std::fs::read(path)
        .map_err(|e| anyhow::anyhow!("cannot read `{}`: {e}", path.display()))?;
    let picked =
        read_wanted(&bytes, wanted).map_err(|e| anyhow::anyhow!("`{}` {e}", path.display()))?;
    Ok(McapContent {
        instances: picked.instances,
        problem: picked.problem.map(|p| format!("`{}` {p}", path.display())),
        plan: recorded_plan(&bytes),
        origin: RunOrigin::read(&bytes),
    })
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
