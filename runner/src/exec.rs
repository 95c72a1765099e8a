//! Executes every run of a plan (in parallel with rayon), computes the metrics, evaluates the
//! expectations, writes one MCAP per run and merges the results into one [`PlanReport`].
//!
//! Scale-out (docs/cluster.md): [`ExecOptions::shard`] selects one deterministic slice of the run
//! list (`dipc_plan::shard`); every finished run is appended to a journal beside the MCAP files
//! (`<plan>.runs.jsonl`, one [`RunResult`] per line; removed again when no run was written to it),
//! so that [`ExecOptions::resume`] can skip the runs a killed shard had completed
//! ([`crate::resume`] checks their MCAP files' summaries);
//! [`ExecOptions::isolate`] executes each run in a child process ([`crate::isolate`]), so a
//! crashing or hanging FMU costs only its run.
//!
//! Sweep setup: the FMUs are loaded once per plan ([`load_fmus`]), and each worker keeps the
//! instances of its last run, reset, for its next one (`exec/reuse.rs`,
//! [`ExecOptions::reuse`]), so a run of a sweep pays little more than its step loop
//! ([`RunTiming`] says where its time went).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64};
use std::sync::Mutex;
use std::time::Instant;

use dipc_plan::results::RunResult;
use dipc_plan::shard::Shard;
use dipc_plan::{Plan, Run};

use crate::column::{Retention, STREAM_POINTS};
use crate::master::{simulate_reusing, ReuseHook, RunContext, SetupError};
use crate::mcap_log::{BackgroundWriter, FmuProvenance, McapLogError, McapStream, RunMetadata};
use dipc_runfiles::{McapOptions, RunOrigin};
pub use fmi2_import::error_chain;
use fmi2_import::{Fmu, ImportError, InstantiateOptions, LogRecord, Status};

mod reuse;
pub use crate::outcome::{ExpectationResult, PlanReport, RunReport, RunStatus, RunTiming};
pub use reuse::ReusePolicy;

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
    #[error("--resume: {0}")]
    Resume(String),
    /// The output directory holds files of other results that this execution would replace
    /// ([`crate::out_dir::check_claim`]).
    #[error("{0}")]
    OutDirTaken(String),
    #[error("cannot write the run journal `{}`", path.display())]
    Journal {
        path: PathBuf,
        source: std::io::Error,
    },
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
    /// Execute only this slice of the run list (`None`: every run).
    pub shard: Option<Shard>,
    /// Skip the runs whose results in `out_dir` are complete (status ok or terminated, MCAP file
    /// finalized): their recorded results are reported again (`crate::resume`).
    pub resume: bool,
    /// Execute each run in a child process (`crate::isolate`).
    pub isolate: Option<crate::isolate::Isolation>,
    /// Which FMUs' instances a worker resets and reuses for its next run ([`ReusePolicy`];
    /// docs/runner.md, "Reuse across a sweep").
    pub reuse: ReusePolicy,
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
///
/// The distinct files are loaded in parallel ([`on_own_threads`]: unzipping, hashing and writing
/// the binary are most of a run's setup; the dynamic loader serializes only the `dlopen`s), and
/// a failure is reported for the first failing file in plan order, as a sequential load would.
pub fn load_fmus(plan: &Plan) -> Result<BTreeMap<String, Fmu>, ExecError> {
    // Distinct paths in order of first use, each with the first instance that uses it.
    let mut distinct: Vec<(&str, &str)> = Vec::new();
    for inst in &plan.instances {
        if !distinct.iter().any(|(p, _)| *p == inst.fmu) {
            distinct.push((&inst.fmu, &inst.name));
        }
    }
    let opened: Vec<Result<Fmu, ImportError>> =
        on_own_threads(distinct.clone(), |(path, _)| Fmu::open(Path::new(path)));
    let mut by_path: BTreeMap<&str, Fmu> = BTreeMap::new();
    for ((path, first_user), r) in distinct.iter().zip(opened) {
        let f = r.map_err(|e| ExecError::Import {
            instance: first_user.to_string(),
            source: e,
        })?;
        by_path.insert(path, f);
    }
    let out: BTreeMap<String, Fmu> = plan
        .instances
        .iter()
        .map(|i| (i.name.clone(), by_path[i.fmu.as_str()].clone()))
        .collect();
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

/// File name of a run's MCAP, relative to the output directory ([`Plan::mcap_file_name`]).
pub fn mcap_file_name(plan: &Plan, run: &Run) -> String {
    plan.mcap_file_name(run)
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
    let fmus = load_fmus(plan)?;
    let report = execute_loaded(plan, &fmus, opts, interrupt, progress);
    unload_fmus(fmus);
    report
}

/// Drop loaded FMUs, the distinct files in parallel like [`load_fmus`] (each `dlclose`s its
/// binary and removes its unpacked directory).
pub fn unload_fmus(fmus: BTreeMap<String, Fmu>) {
    // Instances of one file share its `Fmu`: what is left after the map is one per file.
    let mut distinct: Vec<Fmu> = Vec::new();
    for f in fmus.into_values() {
        if !distinct.iter().any(|d| d.same_binary(&f)) {
            distinct.push(f);
        }
    }
    on_own_threads(distinct, drop);
}

/// `f` applied to each item, in parallel on at most one thread per core (the first share on the
/// calling thread, the others on scoped threads started for the call, or on the calling thread
/// too if no thread can be started); the results in the items' order. A panic in `f` is
/// re-raised here.
///
/// For the few, millisecond-long tasks of loading and unloading FMUs, not rayon's global pool:
/// once its workers have gone to sleep (during any run longer than a few milliseconds), handing
/// them work woke them later than the work took. On the bench VM two 1 ms tasks after 100 ms of
/// other work took 2.1 ms through `rayon::join` (no overlap at all) and 1.2 ms with a scoped
/// thread, and `load_fmus` of the paper's two FMUs after 100 ms of spinning 3.8 ms instead of
/// 4.7–4.9 ms (right after a run, 5.2–5.5 ms either way: docs/performance.md, "Session 8").
fn on_own_threads<T: Send, R: Send>(items: Vec<T>, f: impl Fn(T) -> R + Sync) -> Vec<R> {
    if items.len() < 2 {
        return items.into_iter().map(f).collect();
    }
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(items.len());
    if threads <= 1 {
        return items.into_iter().map(f).collect();
    }
    let share = items.len().div_ceil(threads);
    let mut shares: Vec<Mutex<Option<Vec<T>>>> = Vec::with_capacity(threads);
    let mut rest = items;
    while rest.len() > share {
        let tail = rest.split_off(share);
        shares.push(Mutex::new(Some(std::mem::replace(&mut rest, tail))));
    }
    shares.push(Mutex::new(Some(rest)));
    let (f, shares) = (&f, &shares);
    // Share `i`, taken once by whichever thread runs it.
    let run = move |i: usize| -> Vec<R> {
        let share = shares[i]
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .take()
            .unwrap_or_default();
        share.into_iter().map(f).collect()
    };
    std::thread::scope(|s| {
        let others: Vec<_> = (1..shares.len())
            .map(|i| {
                std::thread::Builder::new()
                    .spawn_scoped(s, move || run(i))
                    .ok()
            })
            .collect();
        let mut out = run(0);
        for (i, thread) in (1..shares.len()).zip(others) {
            out.extend(match thread {
                Some(t) => t.join().unwrap_or_else(|p| std::panic::resume_unwind(p)),
                None => run(i), // no thread to be had (a process limit): here, in turn
            });
        }
        out
    })
}

/// The plan's content hash: `dipc_plan::hash::content_hash` with each FMU path replaced by the
/// SHA-256 of that `.fmu` file (computed when it was loaded).
pub fn plan_hash(plan: &Plan, fmus: &BTreeMap<String, Fmu>) -> String {
    dipc_plan::hash::content_hash(plan, |path| {
        plan.instances
            .iter()
            .find(|i| i.fmu == path)
            .and_then(|i| fmus.get(&i.name))
            .map(|f| f.unpacked().sha256.clone())
            .unwrap_or_default()
    })
}

pub use crate::out_dir::journal_path;
use crate::out_dir::JournalLine;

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
    let hash = plan_hash(plan, fmus);
    let shard = opts.shard.unwrap_or(Shard::ALL);
    let selected: Vec<usize> = shard.run_indices(plan.runs.len()).collect();
    let mut done = if opts.resume {
        let dir = opts.out_dir.as_deref().ok_or_else(|| {
            ExecError::Resume("needs an output directory holding the earlier results".into())
        })?;
        crate::resume::completed_runs(plan, dir, &hash).map_err(ExecError::Resume)?
    } else {
        BTreeMap::new()
    };
    // Before the journal is truncated and any file is written.
    if let Some(dir) = &opts.out_dir {
        crate::out_dir::check_claim(plan, dir, &hash, opts.shard, &selected)
            .map_err(ExecError::OutDirTaken)?;
    }
    let journal = match &opts.out_dir {
        Some(dir) => {
            let path = journal_path(plan, dir);
            let file = std::fs::OpenOptions::new()
                .create(true)
                .append(opts.resume)
                .write(true)
                .truncate(!opts.resume)
                .open(&path)
                .map_err(|e| ExecError::Journal {
                    path: path.clone(),
                    source: e,
                })?;
            Some((path, Mutex::new(file)))
        }
        None => None,
    };
    // One instance of such an FMU per run (load_fmus checked), so runs go one at a time.
    let once_only = fmus.values().any(once_per_process) && opts.isolate.is_none();
    let jobs = if once_only { 1 } else { opts.jobs };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| ExecError::Threads(e.to_string()))?;
    let plan_json = plan.to_json();
    let resumed: Vec<Option<RunResult>> = selected
        .iter()
        .map(|&ri| done.remove(&plan.runs[ri].name))
        .collect();
    let resumed_count = resumed.iter().filter(|r| r.is_some()).count();
    // Each piece rayon splits the runs into gets its own instance pool; one worker takes the
    // runs as one piece, so all but its first run reuse instances.
    let min_len = if pool.current_num_threads() == 1 {
        selected.len().max(1)
    } else {
        1
    };
    let results: Vec<Result<RunReport, ExecError>> = pool.install(|| {
        use rayon::prelude::*;
        selected
            .par_iter()
            .zip(resumed)
            .with_min_len(min_len)
            .map_init(
                // One pool per worker (rayon hands each its share of the runs); it frees its
                // instances on that thread when the worker is done.
                || reuse::Pool::new(plan, fmus, opts.reuse, opts.instantiate),
                |pool, (&ri, earlier)| {
                    let run = &plan.runs[ri];
                    if let Some(r) = earlier {
                        return Ok(RunReport::from_result(plan, r));
                    }
                    let report = if let Some(iso) = &opts.isolate {
                        Ok(crate::isolate::run_in_child(
                            plan,
                            ri,
                            iso,
                            opts.out_dir.as_deref(),
                            interrupt,
                        ))
                    } else {
                        let ctx = RunContext {
                            fmus,
                            interrupt,
                            progress: progress.map(|p| &p.steps[ri]),
                            instantiate: opts.instantiate,
                        };
                        execute_run(plan, run, &ctx, opts, &plan_json, &hash, Some(pool))
                    };
                    if let (Ok(r), Some((path, file))) = (&report, &journal) {
                        append_journal(path, file, &hash, r)?;
                    }
                    report
                },
            )
            .collect()
    });
    if let Some(pos) = results
        .iter()
        .position(|r| matches!(r, Err(ExecError::Journal { .. })))
    {
        return Err(results.into_iter().nth(pos).expect("found").unwrap_err());
    }
    if let Some((path, file)) = journal {
        remove_if_empty(&path, file);
    }
    // Nothing ran when every run failed before its first FMI call (a plan that does not fit
    // its FMUs): that is an error before running. Otherwise a run that failed to set up or to
    // write its MCAP file is a failed run; the others keep their results.
    if !results.is_empty()
        && results
            .iter()
            .all(|r| matches!(r, Err(ExecError::Setup { .. })))
    {
        if let Some(Err(e)) = results.into_iter().next() {
            return Err(e);
        }
        unreachable!("checked above: at least one result");
    }
    let runs: Vec<RunReport> = results
        .into_iter()
        .zip(&selected)
        .map(|(r, &ri)| {
            let run = &plan.runs[ri];
            r.unwrap_or_else(|e| failed_report(plan, run, e.cause_text()))
        })
        .collect();
    let expectations = evaluate_expectations(plan, &runs);
    Ok(PlanReport {
        plan: plan.name.clone(),
        plan_hash: hash,
        shard: opts.shard.map(|s| s.info(plan.runs.len())),
        resumed: resumed_count,
        metric_names: plan.metrics.iter().map(|m| m.name.clone()).collect(),
        runs,
        expectations,
        out_dir: opts.out_dir.clone(),
    })
}

/// A run that produced no result of its own (setup failure, child without a result).
pub(crate) fn failed_report(plan: &Plan, run: &Run, why: String) -> RunReport {
    RunReport {
        name: run.name.clone(),
        labels: run.labels.clone(),
        status: RunStatus::Failed(why),
        metrics: plan
            .metrics
            .iter()
            .map(|m| (m.name.clone(), Err("run failed".to_string())))
            .collect(),
        mcap: None,
        trace: None,
        timing: RunTiming::default(),
    }
}

/// A journal no run was written to (every run failed in setup, or the shard had none) tells a
/// later `--resume` nothing: it is removed rather than left behind empty.
fn remove_if_empty(path: &Path, file: Mutex<std::fs::File>) {
    let file = file.into_inner().unwrap_or_else(|p| p.into_inner());
    if file.metadata().is_ok_and(|m| m.len() == 0) {
        drop(file);
        // Nothing to report if it cannot be removed: an empty journal is harmless to resume.
        let _ = std::fs::remove_file(path);
    }
}

/// One line per finished run, written whole with one `write` on an append-only file, so a
/// killed process leaves at worst a last line cut short (which [`crate::resume`] skips).
fn append_journal(
    path: &Path,
    file: &Mutex<std::fs::File>,
    hash: &str,
    report: &RunReport,
) -> Result<(), ExecError> {
    use std::io::Write;
    let mut line = serde_json::to_string(&JournalLine {
        plan_hash: hash.to_string(),
        run: report.result(),
    })
    .expect("a run result serializes");
    line.push('\n');
    let mut f = file.lock().unwrap_or_else(|p| p.into_inner());
    f.write_all(line.as_bytes())
        .and_then(|()| f.flush())
        .map_err(|e| ExecError::Journal {
            path: path.to_path_buf(),
            source: e,
        })
}

/// Execute the run at plan index `index` in this process (the child side of `--isolate`), with
/// `opts`' output directory and MCAP options; its result as it goes into `<plan>.metrics.json`.
pub fn execute_single(
    plan: &Plan,
    fmus: &BTreeMap<String, Fmu>,
    opts: &ExecOptions,
    index: usize,
    interrupt: Option<&AtomicBool>,
) -> RunResult {
    let run = &plan.runs[index];
    if let Some(dir) = &opts.out_dir {
        if let Err(e) = std::fs::create_dir_all(dir) {
            return failed_report(plan, run, format!("cannot create `{}`: {e}", dir.display()))
                .result();
        }
    }
    let ctx = RunContext {
        fmus,
        interrupt,
        progress: None,
        instantiate: opts.instantiate,
    };
    let hash = plan_hash(plan, fmus);
    match execute_run(plan, run, &ctx, opts, &plan.to_json(), &hash, None) {
        Ok(r) => r.result(),
        Err(e) => failed_report(plan, run, e.cause_text()).result(),
    }
}

/// What a run keeps in memory: everything when the caller wants the trace, else a ring the MCAP
/// writer releases (memory independent of the run length), else nothing.
fn retention(opts: &ExecOptions, mcap: bool) -> Retention {
    if opts.keep_traces {
        Retention::Whole
    } else if mcap {
        Retention::Stream {
            points: STREAM_POINTS,
        }
    } else {
        Retention::Discard
    }
}

fn execute_run(
    plan: &Plan,
    run: &Run,
    ctx: &RunContext<'_>,
    opts: &ExecOptions,
    plan_json: &str,
    plan_hash: &str,
    mut pool: Option<&mut reuse::Pool>,
) -> Result<RunReport, ExecError> {
    // The MCAP file is written while the run goes on, by a thread reading the trace's buffers.
    let mcap_path = opts
        .out_dir
        .as_ref()
        .filter(|_| plan.logging.writes_file()) // `log none`: metrics only
        .map(|dir| dir.join(mcap_file_name(plan, run)));
    let mut writer: Option<Result<BackgroundWriter, McapLogError>> = None;
    let started = Instant::now();
    let mut first_fmi_call = started;
    if let Some(p) = pool.as_deref_mut() {
        p.take_count();
    }
    let result = simulate_reusing(
        plan,
        run,
        ctx,
        retention(opts, mcap_path.is_some()),
        |trace| {
            let origin = RunOrigin {
                plan: plan.name.clone(),
                plan_hash: plan_hash.to_string(),
                run: run.name.clone(),
            };
            writer = mcap_path.as_ref().map(|path| {
                McapStream::create(path, trace, opts.mcap, Some(&origin))
                    .and_then(BackgroundWriter::spawn)
            });
            if matches!(writer, Some(Err(_))) {
                trace.close_columns(); // no reader: the loop must not wait for one
            }
            first_fmi_call = Instant::now();
        },
        pool.as_deref_mut().map(|p| p as &mut dyn ReuseHook),
    );
    let simulated = Instant::now();
    // simulate_with fails only before it calls the hook, so no file exists then.
    let result = result.map_err(|e| ExecError::Setup {
        run: run.name.clone(),
        source: e,
    })?;
    let trace = result.trace;
    let loop_span = result.loop_span.unwrap_or(simulated..simulated);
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
        trace
            .metric_values()
            .into_iter()
            .map(|(name, v)| (name, v.map_err(|e| e.to_string())))
            .collect()
    } else {
        plan.metrics
            .iter()
            .map(|m| (m.name.clone(), Err(format!("run {}", status.label()))))
            .collect()
    };
    let metrics_done = Instant::now();
    let mut drained = metrics_done;
    let mut mcap = None;
    if let (Some(path), Some(writer)) = (mcap_path, writer) {
        let extra: Vec<LogRecord> = match &status {
            // A run in this process neither crashes nor times out (those are its parent's words).
            RunStatus::Completed | RunStatus::Crashed(_) | RunStatus::TimedOut(_) => vec![],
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
        let stopped = writer.and_then(BackgroundWriter::stop);
        drained = Instant::now();
        let written = stopped.and_then(|stream| stream.finish(&trace, &meta, &extra));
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
    let finished = Instant::now();
    let trace = opts.keep_traces.then_some(trace); // else its buffers are freed here
    let secs = |a: Instant, b: Instant| b.saturating_duration_since(a).as_secs_f64();
    let timing = RunTiming {
        prepare_s: secs(started, first_fmi_call),
        init_s: secs(first_fmi_call, loop_span.start),
        loop_s: secs(loop_span.start, loop_span.end),
        teardown_s: secs(loop_span.end, metrics_done) + secs(finished, Instant::now()),
        drain_s: secs(metrics_done, drained),
        finish_s: secs(drained, finished),
        instances_reused: pool.map_or(0, |p| p.take_count()),
    };
    Ok(RunReport {
        name: run.name.clone(),
        labels: run.labels.clone(),
        status,
        metrics,
        mcap,
        trace,
        timing,
    })
}

/// The plan's expectations on the runs (`dipc_plan::expect`, the evaluation merge applies too).
fn evaluate_expectations(plan: &Plan, runs: &[RunReport]) -> Vec<ExpectationResult> {
    let results: Vec<RunResult> = runs.iter().map(RunReport::result).collect();
    dipc_plan::expect::evaluate(&plan.expectations, &results)
        .into_iter()
        .map(|e| ExpectationResult {
            index: e.expectation,
            text: e.text,
            run: e.run,
            metric: e.metric,
            actual: e.actual.map(|a| a.0),
            holds: e.holds,
            aggregate: e.aggregate,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::on_own_threads;

    #[test]
    fn on_own_threads_keeps_the_items_order() {
        for n in [0usize, 1, 2, 3, 5, 17] {
            let items: Vec<usize> = (0..n).collect();
            let got = on_own_threads(items, |i| 10 * i + 1);
            assert_eq!(
                got,
                (0..n).map(|i| 10 * i + 1).collect::<Vec<_>>(),
                "n = {n}"
            );
        }
    }

    #[test]
    fn on_own_threads_uses_more_than_the_calling_thread_when_there_are_cores() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let here = std::thread::current().id();
        let ids = on_own_threads((0..4).collect(), |_| std::thread::current().id());
        assert_eq!(ids[0], here, "the first share runs on the calling thread");
        let elsewhere = ids.iter().filter(|id| **id != here).count();
        if cores > 1 {
            assert!(elsewhere > 0, "{cores} cores, yet every item ran here");
        } else {
            assert_eq!(elsewhere, 0);
        }
    }

    #[test]
    #[should_panic(expected = "item 3")]
    fn on_own_threads_re_raises_a_panic_of_another_thread() {
        on_own_threads((0..4).collect(), |i: i32| {
            if i == 3 {
                panic!("item 3");
            }
            i
        });
    }
}
