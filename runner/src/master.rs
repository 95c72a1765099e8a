//! The co-simulation master: one [`dipc_plan::Run`] of a plan over loaded FMUs, exactly as
//! specified in `docs/master-algorithm.md` (the fmpy referee replicates that document).
//!
//! [`simulate`] resolves the plan against the modelDescriptions (type and causality checks),
//! preallocates every buffer (value references, values, metric accumulators, decimated log rows,
//! stimulus samples: whole, or rings the MCAP writer releases, per [`Retention`]), initializes
//! the instances and then runs the step loop, which neither allocates nor locks. The result is a
//! [`Trace`]; [`crate::mcap_log`] writes it while it grows.
//!
//! Parts, in the order a run meets them: `prepare` resolves the run against the FMUs and
//! allocates everything (`Prepared`); `trace` is what the run records ([`Trace`]); `init`
//! instantiates, sets start values and initializes; `step_loop` steps to the end. Beside them:
//! `io` holds the typed value buffers (Strings in fixed-size buffers, so the loop copies
//! bytes and never allocates); `steps` maps each fmi2DoStep status to going on, a
//! [`Termination`] (the FMU asked to end: the run ends cleanly) or a [`RunFailure`], and turns
//! what the loop only counted (warnings, cut Strings) into `/log` records after the run;
//! `reuse` is the hook through which instances outlive a run (reuse across a sweep); `fast`
//! holds the loop's table of plain Real connections (set without the general per-target path);
//! `metric_block` keeps the metrics' signals of the last points and hands them to the
//! accumulators a block at a time.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use dipc_plan::binding::{self, BindingError, Driver};
use dipc_plan::{Algorithm, Grid, NoiseSourceId, Plan, Run, StimulusMode, Value, VarRef};
use fmi2_md::{BaseType, Causality, Initial, ModelDescription, ScalarVariable};

use crate::column::{Column, Retention, StringColumn};
use crate::metrics::{Accumulator, MetricError};
use crate::stimuli::table::Cells;
use crate::stimuli::{EventSchedule, NoiseSource, SignalSource, StimulusError};
use fmi2_import::{FmiError, Fmu, Instance, InstantiateOptions, LogRecord};

mod capacity;
mod events;
mod fast;
mod init;
mod io;
mod metric_block;
mod prepare;
mod reuse_hook;
mod step_loop;
mod steps;
mod timing;
mod trace;
use capacity::{trace_memory_limit, TraceCapacity};
pub use capacity::{STRING_LOG_BYTES, STRING_LOG_ENTRIES, TRACE_MEMORY_LIMIT};
use init::*;
use io::IoBuf;
pub use io::STRING_CAPACITY;
use metric_block::MetricBlock;
use prepare::*;
pub use reuse_hook::ReuseHook;
use step_loop::*;
pub use steps::Termination;
use steps::{step_instance, string_notes, StepWarnings, Stepped};
pub use timing::timing_warnings;
pub use trace::*;

/// The plan cannot run over these FMUs; found before any FMI call.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    #[error("{0}")]
    Plan(String),
    #[error("instance `{instance}` ({model}) has no variable `{variable}`{hint}")]
    UnknownVariable {
        instance: String,
        model: String,
        variable: String,
        hint: String,
    },
    /// A binding rule of [`dipc_plan::binding`] (the DSL checker applies the same ones); boxed
    /// to keep `SetupError` small.
    #[error(transparent)]
    Binding(Box<BindingError>),
    #[error("no FMU loaded for instance `{0}`")]
    NoFmu(String),
    #[error("stimulus or event is invalid")]
    Stimulus(#[from] StimulusError),
    #[error(
        "the run would keep about {needed_gib:.1} GiB of trace in memory (limit {limit_gib:.1} \
         GiB): {n_steps} steps × {full_rate} full-rate values (metric signals, stimulus \
         records) and {n_rows} logged rows × {logged} variables; shorten the simulation, use a \
         larger step, raise `logging.decimation`, log fewer variables, or set \
         DIPC_TRACE_LIMIT_GIB"
    )]
    TooLarge {
        needed_gib: f64,
        limit_gib: f64,
        n_steps: u64,
        full_rate: u64,
        n_rows: u64,
        logged: u64,
    },
    #[error(
        "cannot allocate the run's trace buffers (about {needed_gib:.1} GiB); shorten the \
         simulation, raise `logging.decimation` or log fewer variables"
    )]
    OutOfMemory { needed_gib: f64 },
}

impl From<BindingError> for SetupError {
    fn from(e: BindingError) -> Self {
        SetupError::Binding(Box::new(e))
    }
}

/// Why a run stopped before its stop time.
#[derive(Debug, Clone, thiserror::Error)]
pub enum RunFailure {
    #[error(transparent)]
    Fmi(#[from] FmiError),
    /// fmi2Discard with fmi2Terminated false: the FMU could not do the step and did not ask
    /// to end; the master repeats no step (it has no rollback), so the run fails.
    #[error(
        "{0}, and fmi2GetBooleanStatus(fmi2Terminated) is false: the FMU could not complete the \
         step but did not ask to end the simulation; dipc does not repeat steps with another size \
         (it keeps no FMU state to roll back to), so the run fails"
    )]
    Discarded(FmiError),
    /// fmi2Pending: an asynchronous step, which the master does not support.
    #[error(
        "{0}: an asynchronous step is not supported; dipc calls fmi2DoStep synchronously and \
         never waits for fmi2StepFinished, so the FMU must complete each step before returning"
    )]
    Pending(FmiError),
    #[error("instance `{instance}`: output `{variable}` is NaN at t = {time} s (after fmi2DoStep from t = {step_from} s)")]
    NaN {
        instance: String,
        variable: String,
        time: f64,
        step_from: f64,
    },
}

/// The value type of a variable as the master moves it (the run files' [`Kind`]).
pub use dipc_runfiles::Kind;

/// The outcome of one run: its trace, and why it stopped early if it did.
#[derive(Debug)]
pub struct RunResult {
    pub run: String,
    pub trace: Trace,
    pub failure: Option<RunFailure>,
    pub interrupted: bool,
    /// Set when an FMU ended the run (not a failure; `failure` is then `None`).
    pub terminated: Option<Termination>,
    /// When the step loop started and ended (`None`: the run failed before its first step);
    /// the runner's timing of a run ([`crate::exec::RunTiming`]).
    pub loop_span: Option<std::ops::Range<Instant>>,
}

/// What [`simulate`] needs besides the plan.
pub struct RunContext<'a> {
    /// Loaded FMU per instance name.
    pub fmus: &'a BTreeMap<String, Fmu>,
    /// Polled once per step (Ctrl-C).
    pub interrupt: Option<&'a AtomicBool>,
    /// Set to the number of completed steps after each step (progress display).
    pub progress: Option<&'a AtomicU64>,
    pub instantiate: InstantiateOptions,
}

impl<'a> RunContext<'a> {
    /// A context for a plain run: no interrupt flag, no progress counter, default instantiation.
    pub fn new(fmus: &'a BTreeMap<String, Fmu>) -> RunContext<'a> {
        RunContext {
            fmus,
            interrupt: None,
            progress: None,
            instantiate: InstantiateOptions::default(),
        }
    }
}

/// Resolve a run against the FMUs' descriptions (names, types, causalities, stimuli, events)
/// without instantiating anything: what `dipc check` reports.
/// The memory limit applies as `dipc run` keeps the trace: streamed to the MCAP file.
pub fn check_run(plan: &Plan, run: &Run, fmus: &BTreeMap<String, Fmu>) -> Result<(), SetupError> {
    let points = crate::column::STREAM_POINTS;
    check_run_as(plan, run, fmus, Retention::Stream { points })
}

/// [`check_run`] for a run that will keep `retention` of its trace (the memory limit depends on
/// it: streaming runs are bounded whatever their length).
pub fn check_run_as(
    plan: &Plan,
    run: &Run,
    fmus: &BTreeMap<String, Fmu>,
    retention: Retention,
) -> Result<(), SetupError> {
    let p = prepare(plan, run, fmus)?;
    p.trace_capacity.check(trace_memory_limit(), retention)
}

/// Execute one run of the plan. `Err` means the plan does not fit the FMUs (nothing ran); a run
/// that starts and then fails returns `Ok` with [`RunResult::failure`] set and the trace so far.
pub fn simulate(plan: &Plan, run: &Run, ctx: &RunContext<'_>) -> Result<RunResult, SetupError> {
    simulate_with(plan, run, ctx, Retention::Whole, |_| {})
}

/// [`simulate`], keeping `retention` of the logged rows and stimulus samples, and calling
/// `on_start` once with the (empty, fully allocated) trace before the first FMI call: the hook
/// through which the MCAP writer thread shares the trace's buffers while the loop fills them
/// ([`crate::mcap_log::BackgroundWriter`]; with [`Retention::Stream`] it must release what it
/// wrote, or the loop waits for it). An `Err` is returned only before `on_start` is called.
pub fn simulate_with(
    plan: &Plan,
    run: &Run,
    ctx: &RunContext<'_>,
    retention: Retention,
    on_start: impl FnOnce(&Trace),
) -> Result<RunResult, SetupError> {
    simulate_reusing(plan, run, ctx, retention, on_start, None)
}

/// [`simulate_with`], taking instances from `reuse` and giving them back after the run.
pub fn simulate_reusing(
    plan: &Plan,
    run: &Run,
    ctx: &RunContext<'_>,
    retention: Retention,
    on_start: impl FnOnce(&Trace),
    mut reuse: Option<&mut dyn ReuseHook>,
) -> Result<RunResult, SetupError> {
    let mut p = prepare(plan, run, ctx.fmus)?;
    p.trace_capacity.check(trace_memory_limit(), retention)?;
    p.trace_capacity.reserve(&mut p.trace, retention)?;
    p.record_rows = retention != Retention::Discard || p.trace_capacity.logged_strings > 0;
    // Once `record_rows` is known: whether each link records its samples.
    p.split_step_targets();
    on_start(&p.trace);
    let mut insts: Vec<Instance> = Vec::with_capacity(p.names.len());
    let mut warnings = StepWarnings::new(p.names.len());
    let mut failure = None;
    let mut terminated = None;
    let mut interrupted = false;
    let mut initialized = false;
    let mut loop_start = None;
    let outcome = run_instances(
        plan,
        ctx,
        &mut p,
        &mut insts,
        &mut warnings,
        &mut initialized,
        &mut interrupted,
        &mut loop_start,
        reuse.as_deref_mut(),
    );
    // The metrics' last points, however the run ended (inside the loop's span: it is the
    // loop's work, deferred).
    p.metric_block.flush(&mut p.trace.metrics);
    let loop_span = loop_start.map(|s| s..Instant::now());
    match outcome {
        Ok(t) => terminated = t,
        Err(e) => failure = Some(e),
    }
    // Terminate (unless the failing instance reported Error/Fatal, or is inside an asynchronous
    // step) and free, declaration order.
    let broken_instance = match &failure {
        Some(RunFailure::Fmi(e)) if e.status >= fmi2_import::Status::Error => {
            Some(e.instance.clone())
        }
        Some(RunFailure::Pending(e)) => Some(e.instance.clone()),
        _ => None,
    };
    let mut clean = initialized && failure.is_none() && !interrupted && terminated.is_none();
    for inst in insts.iter_mut() {
        let broken = broken_instance.as_deref() == Some(inst.name());
        if initialized && !broken && !inst.is_fatal() {
            clean &= inst.terminate().is_ok();
        }
    }
    for inst in insts.iter_mut() {
        p.trace.messages.extend(inst.take_messages());
    }
    match reuse {
        Some(r) => r.give_back(insts, clean),
        None => drop(insts),
    }
    p.trace.messages.extend(warnings.records(&p.names));
    p.trace.messages.extend(string_notes(&p, ctx.fmus));
    p.trace.messages.sort_by(|a, b| a.time.total_cmp(&b.time));
    Ok(RunResult {
        run: run.name.clone(),
        trace: p.trace,
        failure,
        interrupted,
        terminated,
        loop_span,
    })
}
