//! The results contract: `<plan>.metrics.json`, written by `dipc run` (the runner's
//! `PlanReport::results`) and read by the report and the Python suite. Its JSON form is described
//! by `schemas/results.schema.json`, which a test checks against what the runner writes.
//!
//! Field order is the JSON's key order (alphabetical, as the file has always been written).
//! Non-finite metric values are strings (`"inf"` for a settling time that never settled,
//! `"-inf"`, `"nan"`): JSON has no number for them. A metric that could not be computed is
//! `null`, with the reason in the run's `metric_errors`.
//!
//! Scale-out: every file carries the plan's content hash (`plan_hash`, [`crate::hash`]) and, when
//! it holds one shard of the run list (`dipc run --shard K/N`), which one (`shard`);
//! [`crate::shard::merge`] puts shards back together into the file the unsharded run writes.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// One plan's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// Every `expect` of the plan, per run it applies to.
    #[serde(default)]
    pub expectations: Vec<ExpectationResult>,
    /// The plan's metric names, in plan order.
    #[serde(default)]
    pub metrics: Vec<String>,
    /// The plan's name.
    pub plan: String,
    /// The plan's content hash (`sha256:…`, [`crate::hash::content_hash`]): equal for the shards
    /// of one plan wherever they ran. Empty in files written before it existed.
    #[serde(default)]
    pub plan_hash: String,
    /// The plan's plots and display units (`crate::Presentation`), for the report; left out when
    /// empty.
    #[serde(default, skip_serializing_if = "crate::Presentation::is_empty")]
    pub presentation: crate::Presentation,
    /// Version of the runner that wrote the file.
    #[serde(default)]
    pub runner_version: String,
    /// The runs, in plan order (of this shard's slice when `shard` is set).
    pub runs: Vec<RunResult>,
    /// Which slice of the plan's runs this file holds; `null` for the whole plan.
    #[serde(default)]
    pub shard: Option<ShardInfo>,
    /// Every run completed and every expectation holds.
    #[serde(default)]
    pub success: bool,
}

/// One run's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Why the run failed (`status` is `failed`), else `null`.
    #[serde(default)]
    pub error: Option<String>,
    /// The run's labels (variant, sweep axes, seed).
    #[serde(default)]
    pub labels: BTreeMap<String, String>,
    /// The run's MCAP file, relative to the directory of this results file (older runners wrote
    /// it as typed on their command line); `null` when none was written.
    #[serde(default)]
    pub mcap: Option<String>,
    /// Metric name → why it could not be computed.
    #[serde(default)]
    pub metric_errors: BTreeMap<String, String>,
    /// Metric name → value; `null` when it could not be computed.
    #[serde(default)]
    pub metrics: BTreeMap<String, Option<MetricValue>>,
    /// The run's name.
    pub name: String,
    /// How the run ended.
    pub status: RunOutcome,
    /// Why an FMU ended the run early (`status` is `terminated`), else `null`.
    #[serde(default)]
    pub terminated: Option<String>,
}

/// The slice of the plan's run list a results file holds (`dipc run --shard index/count`): the runs
/// whose plan index `i` has `i % count == index` ([`crate::shard::Shard`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardInfo {
    pub count: usize,
    pub index: usize,
    /// The number of runs of the whole plan.
    pub plan_runs: usize,
}

/// How a run ended: `ok`, `terminated` (an FMU asked to end it early), `failed`, `interrupted`,
/// `crashed` (its process died of a signal, `dipc run --isolate`) or `timed_out` (killed after
/// `--run-timeout`) in the JSON.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunOutcome {
    Ok,
    Terminated,
    Failed,
    Interrupted,
    Crashed,
    TimedOut,
}

impl RunOutcome {
    /// The JSON word.
    pub fn label(self) -> &'static str {
        match self {
            RunOutcome::Ok => "ok",
            RunOutcome::Terminated => "terminated",
            RunOutcome::Failed => "failed",
            RunOutcome::Interrupted => "interrupted",
            RunOutcome::Crashed => "crashed",
            RunOutcome::TimedOut => "timed_out",
        }
    }

    /// Ran to its end (`ok`, or `terminated` by an FMU): its metrics were computed.
    pub fn ran_to_its_end(self) -> bool {
        matches!(self, RunOutcome::Ok | RunOutcome::Terminated)
    }
}

/// One expectation evaluated on one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpectationResult {
    /// The metric's value (for an aggregate, the function's value over the group), `null` when
    /// it was not computed (for an aggregate: when a run of the group did not run to its end or
    /// lacks the metric).
    pub actual: Option<MetricValue>,
    /// Set for an aggregate expectation (`mean(m) < 3 s`): the function, its bound and the
    /// group's runs, all that is needed to evaluate it again on the merged runs of shards
    /// ([`crate::shard::merge`]). Then `run` names the group ([`crate::expect::group_name`]).
    /// Left out for a per-run expectation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aggregate: Option<AggregateOver>,
    /// The expectation's position in the plan (0-based): results are ordered by it, then by run,
    /// and merging shards restores that order with it.
    #[serde(default)]
    pub expectation: usize,
    pub holds: bool,
    pub metric: String,
    pub run: String,
    /// The expectation as written in the script.
    pub text: String,
}

/// An aggregate expectation's definition, as its result carries it (keys in alphabetical order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AggregateOver {
    pub function: crate::Aggregate,
    pub op: crate::CompareOp,
    /// The group's runs in plan order (of this shard's slice, in a shard's file), whether or not
    /// they ran to their end.
    pub runs: Vec<String>,
    /// The bound, in SI (a share from 0 to 1 for `fraction`).
    pub value: f64,
}

/// A metric value: a JSON number when finite, else the string `"inf"`, `"-inf"` or `"nan"`.
/// Reading also accepts a number written as a string (other text reads as NaN).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricValue(pub f64);

impl Serialize for MetricValue {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let x = self.0;
        if x.is_finite() {
            s.serialize_f64(x)
        } else if x.is_nan() {
            s.serialize_str("nan")
        } else if x > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }
}

impl<'de> Deserialize<'de> for MetricValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Repr {
            Number(f64),
            Text(String),
        }
        Ok(MetricValue(match Repr::deserialize(d)? {
            Repr::Number(x) => x,
            Repr::Text(s) => match s.trim() {
                "inf" | "+inf" | "Infinity" | "infinity" => f64::INFINITY,
                "-inf" | "-Infinity" | "-infinity" => f64::NEG_INFINITY,
                other => other.parse().unwrap_or(f64::NAN),
            },
        }))
    }
}

impl Results {
    /// The pretty JSON of `<plan>.metrics.json`.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("results serialize")
    }

    /// Read a `<plan>.metrics.json`.
    pub fn from_json(text: &str) -> Result<Results, serde_json::Error> {
        serde_json::from_str(text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_metrics_are_written_as_strings_and_read_back() {
        let v = [f64::INFINITY, f64::NEG_INFINITY, 1.5];
        let text = serde_json::to_string(&v.map(MetricValue)).unwrap();
        assert_eq!(text, r#"["inf","-inf",1.5]"#);
        let back: Vec<MetricValue> = serde_json::from_str(&text).unwrap();
        assert_eq!(back, v.map(MetricValue));
        let nan: MetricValue = serde_json::from_str(r#""nan""#).unwrap();
        assert!(nan.0.is_nan());
        assert_eq!(serde_json::to_string(&nan).unwrap(), r#""nan""#);
    }

    #[test]
    fn keys_are_written_in_alphabetical_order_as_the_file_always_was() {
        let r = Results {
            expectations: vec![],
            metrics: vec!["b".into(), "a".into()],
            plan: "p".into(),
            plan_hash: "sha256:0".into(),
            presentation: Default::default(),
            runner_version: "0".into(),
            runs: vec![RunResult {
                error: None,
                labels: BTreeMap::new(),
                mcap: None,
                metric_errors: BTreeMap::new(),
                metrics: [
                    ("b".to_string(), Some(MetricValue(1.0))),
                    ("a".into(), None),
                ]
                .into_iter()
                .collect(),
                name: "r".into(),
                status: RunOutcome::Ok,
                terminated: None,
            }],
            shard: None,
            success: true,
        };
        let v: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
        // serde_json's Value map is sorted; the text must have the same order.
        assert_eq!(r.to_json(), serde_json::to_string_pretty(&v).unwrap());
        assert_eq!(Results::from_json(&r.to_json()).unwrap(), r);
    }
}
