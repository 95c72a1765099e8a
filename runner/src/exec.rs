//! Executes every run of a plan (in parallel with rayon), computes the metrics, evaluates the
//! expectations, writes one MCAP per run and merges the results into one [`PlanReport`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64};

use dipc_plan::results::{
    ExpectationResult as ExpectationJson, MetricValue, Results, RunOutcome, RunResult,
};
use dipc_plan::{Plan, Run};

use crate::master::{simulate_with, RunContext, SetupError, Trace};
use crate::mcap_log::{
    BackgroundWriter, FmuProvenance, McapLogError, McapOptions, McapStream, RunMetadata,
};
pub use fmi2_import::error_chain;
use fmi2_import::{Fmu, ImportError, InstantiateOptions, LogRecord, Status};

#[derive(Debug, thiserror::Error)]
pub enum ExecError {
    #[error("instance `{instance}`")]
    Import {
        instance: String,
        source: ImportError,
    },
    #[error("run `{run}`")]
    Setup { run: String, source: SetupError },
    #[error("cannot create the output directory `{}`", path.display())]
    OutDir {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(
        "`{fmu}` sets canBeInstantiatedOnlyOncePerProcess, but the plan instantiates it as {}: \
         such an FMU allows one instance per process (simulate the others in another process)",
        instances.iter().map(|i| format!("`{i}`")).collect::<Vec<_>>().join(", ")
    )]
    OncePerProcess { fmu: String, instances: Vec<String> },
    #[error("cannot start the worker threads: {0}")]
    Threads(String),
}

impl ExecError {
    /// The cause without the run name (the report names the run): every message of the source
    /// chain once, joined by ": ".
    pub fn cause_text(&self) -> String {
        let first: &dyn std::error::Error = match self {
            ExecError::Setup { source, .. } => source,
            other => other,
        };
        error_chain(first)
    }
}

/// How to execute a plan.
#[derive(Debug, Clone, Default)]
pub struct ExecOptions {
    /// Where MCAP files go; `None` writes no file.
    pub out_dir: Option<PathBuf>,
    /// Parallel runs; 0 = one per core.
    pub jobs: usize,
    /// Keep each run's trace in the report (tests, Python export).
    pub keep_traces: bool,
    pub instantiate: InstantiateOptions,
    /// Message encoding and chunk compression of the MCAP files.
    pub mcap: McapOptions,
}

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
    pub text: String,
    pub run: String,
    pub metric: String,
    pub actual: Option<f64>,
    pub holds: bool,
}

#[derive(Debug, Clone)]
pub struct PlanReport {
    pub plan: String,
    pub metric_names: Vec<String>,
    pub runs: Vec<RunReport>,
    pub expectations: Vec<ExpectationResult>,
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
        let runs = self
            .runs
            .iter()
            .map(|r| {
                let mut metrics = BTreeMap::new();
                let mut metric_errors = BTreeMap::new();
                for (n, v) in &r.metrics {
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
                    error: match &r.status {
                        RunStatus::Failed(e) => Some(e.clone()),
                        _ => None,
                    },
                    labels: r.labels.clone(),
                    mcap: r.mcap.as_ref().map(|p| p.display().to_string()),
                    metric_errors,
                    metrics,
                    name: r.name.clone(),
                    status: match r.status {
                        RunStatus::Completed => RunOutcome::Ok,
                        RunStatus::Failed(_) => RunOutcome::Failed,
                        RunStatus::Interrupted => RunOutcome::Interrupted,
                        RunStatus::Terminated(_) => RunOutcome::Terminated,
                    },
                    terminated: match &r.status {
                        RunStatus::Terminated(e) => Some(e.clone()),
                        _ => None,
                    },
                }
            })
            .collect();
        let expectations = self
            .expectations
            .iter()
            .map(|e| ExpectationJson {
                actual: e.actual.map(MetricValue),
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
            presentation: Default::default(),
            runner_version: env!("CARGO_PKG_VERSION").to_string(),
            runs,
            success: self.success(),
        }
    }
}

/// Metric values for people: `inf` for "did not settle".
pub fn format_metric(v: f64) -> String {
    if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else if v.is_nan() {
        "nan".into()
    } else if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e6) {
        format!("{v:.4e}")
    } else {
        format!("{v:.4}")
    }
}

fn once_per_process(fmu: &Fmu) -> bool {
    fmu.description()
        .co_simulation
        .as_ref()
        .and_then(|c| c.can_be_instantiated_only_once_per_process)
        .unwrap_or(false)
}

/// Load each distinct FMU file of the plan once; instances of the same file share the binary.
/// An FMU that can be instantiated only once per process must serve a single instance.
pub fn load_fmus(plan: &Plan) -> Result<BTreeMap<String, Fmu>, ExecError> {
    let mut by_path: BTreeMap<&str, Fmu> = BTreeMap::new();
    let mut out = BTreeMap::new();
    for inst in &plan.instances {
        let fmu = match by_path.get(inst.fmu.as_str()) {
            Some(f) => f.clone(),
            None => {
                let f = Fmu::open(Path::new(&inst.fmu)).map_err(|e| ExecError::Import {
                    instance: inst.name.clone(),
                    source: e,
                })?;
                by_path.insert(&inst.fmu, f.clone());
                f
            }
        };
        out.insert(inst.name.clone(), fmu);
    }
    for (path, fmu) in &by_path {
        if !once_per_process(fmu) {
            continue;
        }
        let users: Vec<String> = plan
            .instances
            .iter()
            .filter(|i| i.fmu == *path)
            .map(|i| i.name.clone())
            .collect();
        if users.len() > 1 {
            return Err(ExecError::OncePerProcess {
                fmu: path.to_string(),
                instances: users,
            });
        }
    }
    Ok(out)
}

/// File name of a run's MCAP: `logging.file` with `{run}` replaced; with several runs and no
/// `{run}` in the pattern, `-<run>` is inserted before the extension so files do not collide.
pub fn mcap_file_name(plan: &Plan, run: &Run) -> String {
    let safe = run.file_safe_name();
    let pattern = &plan.logging.file;
    if pattern.contains("{run}") {
        pattern.replace("{run}", &safe)
    } else if plan.runs.len() > 1 {
        match pattern.rsplit_once('.') {
            Some((stem, ext)) => format!("{stem}-{safe}.{ext}"),
            None => format!("{pattern}-{safe}"),
        }
    } else {
        pattern.clone()
    }
}

/// Progress of every run (steps completed), readable from another thread.
pub struct Progress {
    pub steps: Vec<AtomicU64>,
    pub total_per_run: u64,
}

impl Progress {
    pub fn new(plan: &Plan) -> Progress {
        Progress {
            steps: plan.runs.iter().map(|_| AtomicU64::new(0)).collect(),
            total_per_run: plan.step_count(),
        }
    }
}

/// Run the whole plan. `Err` only for problems that stop everything (an FMU cannot be loaded, the
/// output directory cannot be created, every run fails to set up); a run that fails — midway,
/// in its setup (e.g. an override its FMU refuses), or writing its MCAP file — is reported as
/// [`RunStatus::Failed`] in its [`RunReport`], and the other runs keep their results.
pub fn execute(
    plan: &Plan,
    opts: &ExecOptions,
    interrupt: Option<&AtomicBool>,
    progress: Option<&Progress>,
) -> Result<PlanReport, ExecError> {
    execute_loaded(plan, &load_fmus(plan)?, opts, interrupt, progress)
}

/// [`execute`] over FMUs already loaded by [`load_fmus`] for this plan.
pub fn execute_loaded(
    plan: &Plan,
    fmus: &BTreeMap<String, Fmu>,
    opts: &ExecOptions,
    interrupt: Option<&AtomicBool>,
    progress: Option<&Progress>,
) -> Result<PlanReport, ExecError> {
    if let Some(dir) = &opts.out_dir {
        std::fs::create_dir_all(dir).map_err(|e| ExecError::OutDir {
            path: dir.clone(),
            source: e,
        })?;
    }
    // One instance of such an FMU per run (load_fmus checked), so runs go one at a time.
    let once_only = fmus.values().any(once_per_process);
    let jobs = if once_only { 1 } else { opts.jobs };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| ExecError::Threads(e.to_string()))?;
    let plan_json = plan.to_json();
    let results: Vec<Result<RunReport, ExecError>> = pool.install(|| {
        use rayon::prelude::*;
        plan.runs
            .par_iter()
            .enumerate()
            .map(|(ri, run)| {
                let ctx = RunContext {
                    fmus,
                    interrupt,
                    progress: progress.map(|p| &p.steps[ri]),
                    instantiate: opts.instantiate,
                };
                execute_run(plan, run, &ctx, opts, &plan_json)
            })
            .collect()
    });
    // Nothing ran when every run failed before its first FMI call (a plan that does not fit
    // its FMUs): that is an error before running. Otherwise a run that failed to set up or to
    // write its MCAP file is a failed run; the others keep their results.
    if results
        .iter()
        .all(|r| matches!(r, Err(ExecError::Setup { .. })))
    {
        if let Some(Err(e)) = results.into_iter().next() {
            return Err(e);
        }
        unreachable!("a checked plan has at least one run");
    }
    let runs: Vec<RunReport> = results
        .into_iter()
        .zip(&plan.runs)
        .map(|(r, run)| {
            r.unwrap_or_else(|e| RunReport {
                name: run.name.clone(),
                labels: run.labels.clone(),
                status: RunStatus::Failed(e.cause_text()),
                metrics: plan
                    .metrics
                    .iter()
                    .map(|m| (m.name.clone(), Err("run failed".to_string())))
                    .collect(),
                mcap: None,
                trace: None,
            })
        })
        .collect();
    let expectations = evaluate_expectations(plan, &runs);
    Ok(PlanReport {
        plan: plan.name.clone(),
        metric_names: plan.metrics.iter().map(|m| m.name.clone()).collect(),
        runs,
        expectations,
    })
}

fn execute_run(
    plan: &Plan,
    run: &Run,
    ctx: &RunContext<'_>,
    opts: &ExecOptions,
    plan_json: &str,
) -> Result<RunReport, ExecError> {
    // The MCAP file is written while the run goes on, by a thread reading the trace's buffers.
    let mcap_path = opts
        .out_dir
        .as_ref()
        .map(|dir| dir.join(mcap_file_name(plan, run)));
    let mut writer: Option<Result<BackgroundWriter, McapLogError>> = None;
    let result = simulate_with(plan, run, ctx, |trace| {
        writer = mcap_path.as_ref().map(|path| {
            McapStream::create(path, trace, opts.mcap).and_then(BackgroundWriter::spawn)
        });
    });
    // simulate_with fails only before it calls the hook, so no file exists then.
    let result = result.map_err(|e| ExecError::Setup {
        run: run.name.clone(),
        source: e,
    })?;
    let trace = result.trace;
    let mut status = match (&result.failure, result.interrupted, &result.terminated) {
        (Some(f), _, _) => RunStatus::Failed(f.to_string()),
        (None, true, _) => RunStatus::Interrupted,
        (None, false, Some(end)) => RunStatus::Terminated(format!(
            "{end}; the run ended at t = {} s",
            trace.time(trace.completed.unwrap_or(0))
        )),
        (None, false, None) => RunStatus::Completed,
    };
    let metrics = if status.ran_to_its_end() {
        let t = trace.times();
        plan.metrics
            .iter()
            .map(|m| {
                let y = trace.signal(&m.signal).unwrap_or(&[]);
                (
                    m.name.clone(),
                    crate::metrics::compute(m, &t, y).map_err(|e| e.to_string()),
                )
            })
            .collect()
    } else {
        plan.metrics
            .iter()
            .map(|m| (m.name.clone(), Err(format!("run {}", status.label()))))
            .collect()
    };
    let mut mcap = None;
    if let (Some(path), Some(writer)) = (mcap_path, writer) {
        let extra: Vec<LogRecord> = match &status {
            RunStatus::Completed => vec![],
            RunStatus::Terminated(e) => vec![LogRecord {
                time: trace.time(trace.completed.unwrap_or(0)),
                instance: "dipc".into(),
                status: Status::Ok,
                category: "master".into(),
                message: format!("run terminated: {e}"),
            }],
            RunStatus::Failed(e) => vec![LogRecord {
                time: trace.time(trace.completed.unwrap_or(0)),
                instance: "dipc".into(),
                status: Status::Error,
                category: "master".into(),
                message: format!("run stopped: {e}"),
            }],
            RunStatus::Interrupted => vec![LogRecord {
                time: trace.time(trace.completed.unwrap_or(0)),
                instance: "dipc".into(),
                status: Status::Warning,
                category: "master".into(),
                message: "run interrupted (Ctrl-C)".into(),
            }],
        };
        let meta = RunMetadata {
            run_name: run.name.clone(),
            status: match &status {
                RunStatus::Failed(e) => format!("failed: {e}"),
                s => s.label().to_string(),
            },
            plan_json: plan_json.to_string(),
            experiment_path: plan.source.as_ref().map(|s| s.path.clone()),
            experiment_text: plan.source.as_ref().map(|s| s.text.clone()),
            fmus: plan
                .instances
                .iter()
                .map(|i| {
                    let f = &ctx.fmus[&i.name];
                    FmuProvenance {
                        instance: i.name.clone(),
                        path: i.fmu.clone(),
                        guid: f.description().guid.clone(),
                        sha256: f.unpacked().sha256.clone(),
                        model_name: f.description().model_name.clone(),
                        generation_tool: f.description().generation_tool.clone(),
                    }
                })
                .collect(),
            labels: run.labels.clone(),
        };
        let written = writer
            .and_then(BackgroundWriter::stop)
            .and_then(|stream| stream.finish(&trace, &meta, &extra));
        match written {
            Ok(()) => mcap = Some(path),
            // The simulation's results (metrics, trace) stay valid; the run is failed.
            Err(e) => {
                // No half-written file is left to look like a result (the mcap crate finalizes
                // what it has when its writer is dropped, without /log and metadata).
                let removed = std::fs::remove_file(&path).is_ok();
                let why = format!(
                    "the MCAP file was not written{}: {}",
                    if removed {
                        " (the partial file was removed)"
                    } else {
                        ""
                    },
                    error_chain(&e)
                );
                status = match status {
                    RunStatus::Failed(f) => RunStatus::Failed(format!("{f}; {why}")),
                    _ => RunStatus::Failed(why),
                };
            }
        }
    }
    Ok(RunReport {
        name: run.name.clone(),
        labels: run.labels.clone(),
        status,
        metrics,
        mcap,
        trace: opts.keep_traces.then_some(trace),
    })
}

fn evaluate_expectations(plan: &Plan, runs: &[RunReport]) -> Vec<ExpectationResult> {
    let mut out = Vec::new();
    for e in &plan.expectations {
        for r in runs {
            if !e.runs.is_empty() && !e.runs.contains(&r.name) {
                continue;
            }
            let actual = r.metric(&e.metric);
            out.push(ExpectationResult {
                text: if e.text.is_empty() {
                    format!("{} {} {}", e.metric, e.op.symbol(), e.value)
                } else {
                    e.text.clone()
                },
                run: r.name.clone(),
                metric: e.metric.clone(),
                actual,
                holds: actual.is_some_and(|a| e.op.holds(a, e.value)),
            });
        }
    }
    out
}
