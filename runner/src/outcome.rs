//! How runs ended, as the runner reports them: a run's [`RunStatus`], its [`RunReport`] (status,
//! metrics, MCAP file, trace, [`RunTiming`]), an expectation's result and the [`PlanReport`] of an
//! execution, and their conversions to and from the results contract (`dipc_plan::results`).
//! The executor (`exec`), the isolation of runs in child processes (`isolate`) and `--resume`
//! all speak these; this module uses none of them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use dipc_plan::results::ShardInfo;
use dipc_plan::results::{
    ExpectationResult as ExpectationJson, MetricValue, Results, RunOutcome, RunResult,
};
use dipc_plan::Plan;

use crate::master::Trace;
pub use fmi2_import::error_chain;

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    Completed,
    /// An FMU asked to end the simulation before the stop time (fmi2Discard with fmi2Terminated
    /// true): not a failure; metrics and expectations apply to what ran. The text says who asked
    /// and when.
    Terminated(String),
    Failed(String),
    Interrupted,
    /// Its child process died of a signal (`--isolate`); the text names the signal.
    Crashed(String),
    /// Its child process was killed after the run timeout (`--isolate --run-timeout`).
    TimedOut(String),
}

impl RunStatus {
    /// Completed, or ended by an FMU: the run's results are whole (metrics are computed).
    pub fn ran_to_its_end(&self) -> bool {
        matches!(self, RunStatus::Completed | RunStatus::Terminated(_))
    }

    pub fn label(&self) -> &'static str {
        match self {
            RunStatus::Completed => "ok",
            RunStatus::Terminated(_) => "terminated",
            RunStatus::Failed(_) => "failed",
            RunStatus::Interrupted => "interrupted",
            RunStatus::Crashed(_) => "crashed",
            RunStatus::TimedOut(_) => "timed_out",
        }
    }

    /// The JSON status.
    pub fn outcome(&self) -> RunOutcome {
        match self {
            RunStatus::Completed => RunOutcome::Ok,
            RunStatus::Terminated(_) => RunOutcome::Terminated,
            RunStatus::Failed(_) => RunOutcome::Failed,
            RunStatus::Interrupted => RunOutcome::Interrupted,
            RunStatus::Crashed(_) => RunOutcome::Crashed,
            RunStatus::TimedOut(_) => RunOutcome::TimedOut,
        }
    }

    /// The reason text of a failed, crashed or timed-out run (the JSON's `error`).
    pub fn error(&self) -> Option<&str> {
        match self {
            RunStatus::Failed(e) | RunStatus::Crashed(e) | RunStatus::TimedOut(e) => Some(e),
            _ => None,
        }
    }
}

#[derive(Debug, Clone)]
pub struct RunReport {
    pub name: String,
    pub labels: BTreeMap<String, String>,
    pub status: RunStatus,
    /// Metric name → value (`Err` text when it could not be computed), plan order.
    pub metrics: Vec<(String, Result<f64, String>)>,
    pub mcap: Option<PathBuf>,
    pub trace: Option<Trace>,
    /// Where the run's wall time went (zero for a run not executed in this process).
    pub timing: RunTiming,
}

/// Wall time of one run executed in this process, by phase, in seconds. Their sum is the
/// run's time in [`execute_run`]; `loop_s` is the step loop alone (on one core it includes the
/// time the MCAP writer thread ran meanwhile), the baseline of the sweep-setup goal
/// (docs/runner.md, "Reuse across a sweep").
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunTiming {
    /// Resolving the run against the FMUs and allocating its buffers (before the first FMI
    /// call), creating the MCAP file and starting its writer.
    pub prepare_s: f64,
    /// Instantiation (or reuse), start values, setup and initialization of the instances.
    pub init_s: f64,
    /// The step loop.
    pub loop_s: f64,
    /// Terminating and freeing (or resetting for reuse) the instances, metrics, freeing the
    /// run's buffers.
    pub teardown_s: f64,
    /// Waiting for the MCAP writer thread to write the rows and samples it had not written
    /// when the loop ended, and to end (on one CPU it shares the core with the loop, so part
    /// of the writing lands here instead of in `loop_s`).
    pub drain_s: f64,
    /// Writing `/log`, the metadata records and the summary: finalizing the file.
    pub finish_s: f64,
    /// How many of the run's instances were an earlier run's, reset ([`ReusePolicy`]), rather than
    /// instantiated for it.
    pub instances_reused: usize,
}

impl RunTiming {
    pub fn total_s(&self) -> f64 {
        self.prepare_s + self.init_s + self.loop_s + self.teardown_s + self.drain_s + self.finish_s
    }
}

impl RunReport {
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics
            .iter()
            .find(|(n, _)| n == name)
            .and_then(|(_, v)| v.as_ref().ok().copied())
    }
}

#[derive(Debug, Clone)]
pub struct ExpectationResult {
    /// The expectation's index in the plan.
    pub index: usize,
    pub text: String,
    pub run: String,
    pub metric: String,
    pub actual: Option<f64>,
    pub holds: bool,
    /// An aggregate expectation's function, bound and group runs; then `run` names the group.
    pub aggregate: Option<dipc_plan::results::AggregateOver>,
}

#[derive(Debug, Clone)]
pub struct PlanReport {
    pub plan: String,
    /// The plan's content hash (`dipc_plan::hash::content_hash` over the FMUs' SHA-256).
    pub plan_hash: String,
    /// The slice executed (`ExecOptions::shard`), `None` for the whole plan.
    pub shard: Option<ShardInfo>,
    /// How many of `runs` were carried over from an earlier execution (`ExecOptions::resume`).
    pub resumed: usize,
    pub metric_names: Vec<String>,
    pub runs: Vec<RunReport>,
    pub expectations: Vec<ExpectationResult>,
    /// The output directory the runs' MCAP paths are in (`ExecOptions::out_dir`); the results
    /// file, which lives there, names each MCAP relative to it.
    pub out_dir: Option<PathBuf>,
}

impl PlanReport {
    /// All runs completed (or were ended by an FMU's termination request) and every expectation
    /// holds.
    pub fn success(&self) -> bool {
        self.runs.iter().all(|r| r.status.ran_to_its_end())
            && self.expectations.iter().all(|e| e.holds)
    }

    /// The typed contents of `<plan>.metrics.json` (`dipc_plan::results`).
    pub fn results(&self) -> Results {
        let expectations = self
            .expectations
            .iter()
            .map(|e| ExpectationJson {
                actual: e.actual.map(MetricValue),
                aggregate: e.aggregate.clone(),
                expectation: e.index,
                holds: e.holds,
                metric: e.metric.clone(),
                run: e.run.clone(),
                text: e.text.clone(),
            })
            .collect();
        Results {
            expectations,
            metrics: self.metric_names.clone(),
            plan: self.plan.clone(),
            plan_hash: self.plan_hash.clone(),
            presentation: Default::default(),
            runner_version: env!("CARGO_PKG_VERSION").to_string(),
            runs: self
                .runs
                .iter()
                .map(|r| {
                    let mut result = r.result();
                    result.mcap = r.mcap.as_deref().map(|p| self.relative_to_results(p));
                    result
                })
                .collect(),
            shard: self.shard,
            success: self.success(),
        }
    }
}

impl PlanReport {
    /// An MCAP path as the results file names it: relative to the output directory it is in (so
    /// that a copied or moved directory reads its own files), else as it is.
    fn relative_to_results(&self, mcap: &Path) -> String {
        let relative = self
            .out_dir
            .as_deref()
            .and_then(|dir| mcap.strip_prefix(dir).ok());
        relative.unwrap_or(mcap).display().to_string()
    }
}

impl RunReport {
    /// The run's entry in `<plan>.metrics.json` (its MCAP path as the run wrote it).
    pub fn result(&self) -> RunResult {
        let mut metrics = BTreeMap::new();
        let mut metric_errors = BTreeMap::new();
        for (n, v) in &self.metrics {
            match v {
                Ok(x) => {
                    metrics.insert(n.clone(), Some(MetricValue(*x)));
                }
                Err(e) => {
                    metrics.insert(n.clone(), None);
                    metric_errors.insert(n.clone(), e.clone());
                }
            }
        }
        RunResult {
            error: self.status.error().map(str::to_string),
            labels: self.labels.clone(),
            mcap: self.mcap.as_ref().map(|p| p.display().to_string()),
            metric_errors,
            metrics,
            name: self.name.clone(),
            status: self.status.outcome(),
            terminated: match &self.status {
                RunStatus::Terminated(e) => Some(e.clone()),
                _ => None,
            },
        }
    }

    /// A run's report back from its recorded result (resume, isolation), metrics in plan order.
    pub fn from_result(plan: &Plan, r: RunResult) -> RunReport {
        let why = || r.error.clone().unwrap_or_default();
        let status = match r.status {
            RunOutcome::Ok => RunStatus::Completed,
            RunOutcome::Terminated => {
                RunStatus::Terminated(r.terminated.clone().unwrap_or_default())
            }
            RunOutcome::Failed => RunStatus::Failed(why()),
            RunOutcome::Interrupted => RunStatus::Interrupted,
            RunOutcome::Crashed => RunStatus::Crashed(why()),
            RunOutcome::TimedOut => RunStatus::TimedOut(why()),
        };
        let metrics = plan
            .metrics
            .iter()
            .map(|m| {
                let v = match r.metrics.get(&m.name) {
                    Some(Some(v)) => Ok(v.0),
                    _ => Err(r
                        .metric_errors
                        .get(&m.name)
                        .cloned()
                        .unwrap_or_else(|| "not computed".into())),
                };
                (m.name.clone(), v)
            })
            .collect();
        RunReport {
            name: r.name,
            labels: r.labels,
            status,
            metrics,
            mcap: r.mcap.map(PathBuf::from),
            trace: None,
            timing: RunTiming::default(),
        }
    }
}
