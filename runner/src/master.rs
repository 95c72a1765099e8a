//! The co-simulation master: one [`dipc_plan::Run`] of a plan over loaded FMUs, exactly as
//! specified in `docs/master-algorithm.md` (the fmpy referee replicates that document).
//!
//! [`simulate`] resolves the plan against the modelDescriptions (type and causality checks),
//! preallocates every buffer (value references, values, metric accumulators, decimated log rows,
//! stimulus samples: whole, or rings the MCAP writer releases, per [`Retention`]), initializes
//! the instances and then runs the step loop, which neither allocates nor locks. The result is a
//! [`Trace`]; [`crate::mcap_log`] writes it while it grows.
//!
//! Parts: `io` holds the typed value buffers (Strings in fixed-size buffers, so the loop copies
//! bytes and never allocates); `steps` maps each fmi2DoStep status to going on, a
//! [`Termination`] (the FMU asked to end: the run ends cleanly) or a [`RunFailure`], and turns
//! what the loop only counted (warnings, cut Strings) into `/log` records after the run;
//! `recycle` is the hook through which instances outlive a run (reuse across a sweep); `fast`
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
mod io;
mod metric_block;
mod recycle;
mod steps;
mod timing;
use capacity::{trace_memory_limit, TraceCapacity};
pub use capacity::{STRING_LOG_BYTES, STRING_LOG_ENTRIES, TRACE_MEMORY_LIMIT};
use io::IoBuf;
pub use io::STRING_CAPACITY;
use metric_block::MetricBlock;
pub use recycle::Recycle;
pub use steps::Termination;
use steps::{step_instance, string_notes, StepWarnings, Stepped};
pub use timing::timing_warnings;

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

fn kind_of(b: BaseType) -> Option<Kind> {
    Some(match b {
        BaseType::Real => Kind::Real,
        BaseType::Integer | BaseType::Enumeration => Kind::Int,
        BaseType::Boolean => Kind::Bool,
        BaseType::String => Kind::Str,
    })
}

#[derive(Debug, Clone, Copy)]
struct Slot {
    inst: usize,
    kind: Kind,
    idx: usize,
}

#[derive(Debug)]
enum Drive {
    Connection {
        src: Slot,
        gain: f64,
        offset: f64,
        noise: Option<usize>,
    },
    SetStimulus(usize),
    Held,
}

#[derive(Debug)]
struct Target {
    var: VarRef,
    inst: usize,
    kind: Kind,
    slot: usize,
    drive: Drive,
    adds: Vec<usize>,
    held: f64,
    record: Option<usize>,
}

/// One logged variable of an instance channel.
#[derive(Debug, Clone)]
pub struct LoggedVar {
    pub name: String,
    pub kind: Kind,
    pub unit: Option<String>,
    pub description: Option<String>,
}

/// The logged (decimated) rows of one instance.
#[derive(Debug, Clone)]
pub struct LoggedInstance {
    pub instance: String,
    pub model_name: String,
    pub vars: Vec<LoggedVar>,
    /// Row-major, `vars.len()` values per logged point (integers and booleans stored as f64;
    /// a String as the index of its value in `strings`, NaN when it could not be kept);
    /// shared with the MCAP writer thread while the run goes on.
    pub rows: Arc<Column>,
    /// Per variable, the values of a String variable, stored when they change (`None` for the
    /// other types).
    pub strings: Vec<Option<Arc<StringColumn>>>,
}

impl LoggedInstance {
    /// Logged String value `e` of variable `j` (a row's value for it), `None` if not kept.
    pub fn string(&self, j: usize, e: f64) -> Option<String> {
        let col = self.strings.get(j)?.as_ref()?;
        if e.is_nan() || e < 0.0 || e as usize >= col.len() {
            return None;
        }
        let mut out = Vec::new();
        col.read_into(e as usize, &mut out);
        Some(String::from_utf8_lossy(&out).into_owned())
    }
}

/// One metric of the plan, evaluated while the run goes on from its signal's full-rate values at
/// points `0 ..= completed` (in bounded memory: [`Accumulator`]; fed a block of points at a time,
/// complete when the run has ended).
#[derive(Debug, Clone)]
pub struct MetricTrace {
    pub var: VarRef,
    pub accumulator: Accumulator,
    /// A `recovered` metric's further signals (`Metric::recovery_bounds`), in plan order.
    pub bounds: Vec<BoundTrace>,
    /// Its signal in the [`MetricBlock`].
    signal: usize,
}

/// One further signal of a `recovered` metric, with the accumulator of its own verdict.
#[derive(Debug, Clone)]
pub struct BoundTrace {
    pub accumulator: Accumulator,
    signal: usize,
}

/// The exact samples applied to one input target, points `0 .. completed`.
#[derive(Debug, Clone)]
pub struct StimulusTrace {
    pub target: VarRef,
    /// The stimulus/noise part added by the master (see the algorithm document).
    pub values: Arc<Column>,
    /// The value passed to fmi2SetReal (pushed after `values`: its length is what is complete).
    pub applied: Arc<Column>,
}

/// Everything a run produced, in memory.
#[derive(Debug, Clone)]
pub struct Trace {
    pub start: f64,
    pub step: f64,
    pub n_steps: u64,
    /// The times of the communication points (a shorter final step ends at stop).
    pub grid: Grid,
    /// Index of the last communication point whose outputs were read (`None`: initialization
    /// did not complete).
    pub completed: Option<u64>,
    pub decimation: u32,
    /// Indices k of the logged rows, shared by all instances (as f64, exact below 2^53), pushed
    /// after the rows' values: its length is the number of complete rows.
    pub logged_k: Arc<Column>,
    pub instances: Vec<LoggedInstance>,
    /// The plan's metrics, in plan order.
    pub metrics: Vec<MetricTrace>,
    pub stimuli: Vec<StimulusTrace>,
    pub messages: Vec<LogRecord>,
}

impl Trace {
    /// `t_k` exactly as the master computes it.
    pub fn time(&self, k: u64) -> f64 {
        self.grid.point(k)
    }
    /// Full-rate times `t_0 ..= t_completed`.
    pub fn times(&self) -> Vec<f64> {
        match self.completed {
            Some(c) => (0..=c).map(|k| self.time(k)).collect(),
            None => Vec::new(),
        }
    }
    /// Tell the loop that nobody reads the rows and samples (e.g. the MCAP file could not be
    /// created): streaming pushes then never wait for a reader.
    pub fn close_columns(&self) {
        self.logged_k.close();
        for i in &self.instances {
            i.rows.close();
        }
        for s in &self.stimuli {
            s.values.close();
            s.applied.close();
        }
    }

    /// Each metric's value over the points that ran (plan order).
    pub fn metric_values(&self) -> Vec<(String, Result<f64, MetricError>)> {
        self.metrics
            .iter()
            .map(|m| {
                // Recovered only if every bound recovered: the minimum of the 1/0 verdicts.
                let value = m.accumulator.finish().and_then(|own| {
                    m.bounds
                        .iter()
                        .try_fold(own, |all, b| Ok(all.min(b.accumulator.finish()?)))
                });
                (m.accumulator.name().to_string(), value)
            })
            .collect()
    }
    /// Logged values of `instance.variable` at the logged points (`None` also when the trace
    /// kept no whole rows: [`Retention::Stream`] or [`Retention::Discard`]).
    pub fn logged(&self, instance: &str, variable: &str) -> Option<Vec<f64>> {
        if self.logged_k.is_ring() || self.logged_k.capacity() == 0 {
            return None;
        }
        let li = self.instances.iter().find(|i| i.instance == instance)?;
        let j = li.vars.iter().position(|v| v.name == variable)?;
        let w = li.vars.len();
        Some(
            (0..self.logged_k.len())
                .map(|r| li.rows.get(r * w + j))
                .collect(),
        )
    }
}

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

fn lookup<'m>(
    md: &'m ModelDescription,
    instance: &str,
    variable: &str,
) -> Result<&'m ScalarVariable, SetupError> {
    md.variable(variable).ok_or_else(|| {
        let mut names: Vec<&str> = md
            .variables()
            .iter()
            .filter(|v| matches!(v.causality(), Causality::Input | Causality::Output))
            .map(|v| v.name.as_str())
            .collect();
        names.truncate(20);
        SetupError::UnknownVariable {
            instance: instance.to_string(),
            model: md.model_name.clone(),
            variable: variable.to_string(),
            hint: if names.is_empty() {
                String::new()
            } else {
                format!("; its inputs and outputs are: {}", names.join(", "))
            },
        }
    })
}

fn start_value(v: &ScalarVariable) -> f64 {
    if let Some(r) = &v.real {
        return r.start.unwrap_or(0.0);
    }
    if let Some(i) = &v.integer {
        return i.start.unwrap_or(0) as f64;
    }
    if let Some(e) = &v.enumeration {
        return e.start.unwrap_or(0) as f64;
    }
    if let Some(b) = &v.boolean {
        return if b.start.unwrap_or(false) { 1.0 } else { 0.0 };
    }
    0.0
}

/// The driver already on an input, for [`binding::one_driver`] (the plan gives no places).
fn driver_of(d: &Drive) -> Option<(Driver, Option<String>)> {
    match d {
        Drive::Held => None,
        Drive::Connection { .. } => Some((Driver::Connection, None)),
        Drive::SetStimulus(_) => Some((Driver::Stimulus, None)),
    }
}

/// Everything resolved and preallocated for one run.
struct Prepared {
    names: Vec<String>,
    outs: Vec<IoBuf>,
    ins: Vec<IoBuf>,
    targets: Vec<Target>,
    targets_of: Vec<Vec<usize>>,
    stim_sources: Vec<SignalSource>,
    stim_samples: Vec<f64>,
    noise_sources: Vec<NoiseSource>,
    noise_samples: Vec<f64>,
    event_target: Vec<usize>,
    schedule: EventSchedule,
    /// Target index of each connection, plan order.
    conn_targets: Vec<usize>,
    /// Connections in initialization order (indices into `plan.connections`); passes.
    init_order: Vec<usize>,
    init_passes: usize,
    assignments: Vec<(usize, u32, BaseType, Value)>,
    trace: Trace,
    log_slots: Vec<Vec<(Kind, usize)>>,
    /// Per instance, when every logged variable is a Real (the usual case): their `r_val`
    /// slots, so that a row is pushed in one [`Column::push_row`].
    log_real_slots: Vec<Option<Box<[usize]>>>,
    trace_capacity: TraceCapacity,
    /// The metrics' signals of the points not yet handed to their accumulators.
    metric_block: MetricBlock,
    /// Whether logged rows are recorded at all: not when the trace keeps nothing
    /// ([`Retention::Discard`]: a run without MCAP or trace) and no String is logged (a String
    /// log can still run out of room and say so), so that such a run does not spend its steps
    /// pushing rows into columns that drop them.
    record_rows: bool,
    /// The targets as the step loop sets them ([`fast::StepTargets`], split once `record_rows`
    /// is known).
    step_targets: fast::StepTargets,
}

fn prepare(plan: &Plan, run: &Run, fmus: &BTreeMap<String, Fmu>) -> Result<Prepared, SetupError> {
    let n_steps = plan.step_count();
    let names: Vec<String> = plan.instances.iter().map(|i| i.name.clone()).collect();
    let index_of = |inst: &str| names.iter().position(|n| n == inst);
    let mut mds = Vec::with_capacity(names.len());
    for n in &names {
        mds.push(
            fmus.get(n)
                .ok_or_else(|| SetupError::NoFmu(n.clone()))?
                .description(),
        );
    }
    fixed_step_fmus_fit(plan, &names, &mds)?;
    let resolve = |v: &VarRef| -> Result<(usize, &ScalarVariable), SetupError> {
        let i = index_of(&v.instance).ok_or_else(|| {
            SetupError::Plan(format!("`{v}` names an instance that is not declared"))
        })?;
        Ok((i, lookup(mds[i], &v.instance, &v.variable)?))
    };
    let mut outs: Vec<IoBuf> = names.iter().map(|_| IoBuf::default()).collect();
    let mut ins: Vec<IoBuf> = names.iter().map(|_| IoBuf::default()).collect();

    // Parameters then overrides, in order.
    let mut assignments = Vec::new();
    let mut assigned: BTreeMap<VarRef, f64> = BTreeMap::new();
    for a in plan.parameters.iter().chain(run.overrides.iter()) {
        let (i, sv) = resolve(&a.target)?;
        let value = binding::assigned_value(&a.target, sv, &a.value)?;
        let bt = binding::base_type(&a.target, sv)?;
        let num = match &value {
            Value::Real(x) => *x,
            Value::Integer(x) => *x as f64,
            Value::Boolean(b) => *b as i32 as f64,
            Value::String(_) => 0.0,
        };
        assigned.insert(a.target.clone(), num);
        assignments.push((i, sv.value_reference, bt, value));
    }

    // Input targets.
    let mut targets: Vec<Target> = Vec::new();
    let mut target_index: BTreeMap<VarRef, usize> = BTreeMap::new();
    // The input's slot; the caller has applied the binding rules, which give `kind`.
    let mut get_target = |v: &VarRef,
                          kind: Kind,
                          targets: &mut Vec<Target>,
                          ins: &mut Vec<IoBuf>|
     -> Result<usize, SetupError> {
        if let Some(&t) = target_index.get(v) {
            return Ok(t);
        }
        let (i, sv) = resolve(v)?;
        let slot = ins[i].slot(kind, sv.value_reference);
        targets.push(Target {
            var: v.clone(),
            inst: i,
            kind,
            slot,
            drive: Drive::Held,
            adds: Vec::new(),
            held: assigned.get(v).copied().unwrap_or_else(|| start_value(sv)),
            record: None,
        });
        target_index.insert(v.clone(), targets.len() - 1);
        Ok(targets.len() - 1)
    };

    let mut noise_sources = Vec::new();
    let mut conn_targets = Vec::new();
    for c in &plan.connections {
        let (fi, fsv) = resolve(&c.from)?;
        let (_ti, tsv) = resolve(&c.to)?;
        let bt = binding::connection(c, fsv, tsv)?;
        let kind = kind_of(bt).ok_or_else(|| {
            SetupError::Plan(format!(
                "internal: connection {} -> {} of type {bt} passed the binding rules",
                c.from, c.to
            ))
        })?;
        let t = get_target(&c.to, kind, &mut targets, &mut ins)?;
        binding::one_driver(&c.to, Driver::Connection, driver_of(&targets[t].drive))?;
        let src = Slot {
            inst: fi,
            kind,
            idx: outs[fi].slot(kind, fsv.value_reference),
        };
        let noise = match &c.noise {
            Some(n) => {
                noise_sources.push(NoiseSource::new(
                    n,
                    NoiseSourceId::connection(&c.to),
                    run.seed_offset,
                )?);
                Some(noise_sources.len() - 1)
            }
            None => None,
        };
        targets[t].drive = Drive::Connection {
            src,
            gain: c.gain,
            offset: c.offset,
            noise,
        };
        conn_targets.push(t);
    }
    let mut stim_sources = Vec::new();
    for s in &plan.stimuli {
        let sv = resolve(&s.target)?.1;
        let bt = binding::stimulus_drivable(&s.target, sv, &s.signal, s.mode)?;
        let (kind, cells) = match bt {
            BaseType::Real => (Kind::Real, Cells::Real),
            BaseType::Boolean => (Kind::Bool, Cells::Boolean),
            _ => (Kind::Int, Cells::Integer),
        };
        let t = get_target(&s.target, kind, &mut targets, &mut ins)?;
        let source = SignalSource::for_input(&s.signal, &s.target, run.seed_offset, cells)?;
        stim_sources.push(source);
        let si = stim_sources.len() - 1;
        match s.mode {
            StimulusMode::Add => targets[t].adds.push(si),
            StimulusMode::Set => {
                binding::one_driver(&s.target, Driver::Stimulus, driver_of(&targets[t].drive))?;
                targets[t].drive = Drive::SetStimulus(si);
            }
        }
    }
    let mut event_target = Vec::new();
    for e in &plan.events {
        let sv = resolve(&e.target)?.1;
        let kind = events::event_kind(e, sv)?;
        let known = targets.iter().any(|t| t.var == e.target);
        let t = get_target(&e.target, kind, &mut targets, &mut ins)?;
        binding::one_driver(&e.target, Driver::Event, driver_of(&targets[t].drive))?;
        if let Value::String(s) = &e.value {
            fits_string_buffer(s, &e.target, "an event's value")?;
        }
        if kind == Kind::Str && !known {
            let assigned = plan.parameters.iter().chain(&run.overrides);
            let s = events::initial_string(sv, assigned.map(|a| (&a.target, &a.value)), &e.target);
            fits_string_buffer(s, &e.target, "the value held before its first event")?;
            ins[targets[t].inst].s_val[targets[t].slot].store(s.as_bytes());
        }
        event_target.push(t);
    }
    let schedule = EventSchedule::on(&plan.events, &plan.simulation)?;
    let mut targets_of: Vec<Vec<usize>> = names.iter().map(|_| Vec::new()).collect();
    for (ti, t) in targets.iter().enumerate() {
        targets_of[t.inst].push(ti);
    }

    // Stimulus recording: targets with stimuli or a noisy connection.
    let mut stimuli = Vec::new();
    for t in targets.iter_mut() {
        let noisy = matches!(t.drive, Drive::Connection { noise: Some(_), .. });
        if noisy || matches!(t.drive, Drive::SetStimulus(_)) || !t.adds.is_empty() {
            stimuli.push(StimulusTrace {
                target: t.var.clone(),
                values: Default::default(),
                applied: Default::default(),
            });
            t.record = Some(stimuli.len() - 1);
        }
    }

    // Logged variables.
    let decimation = plan.logging.decimation.max(1);
    let n_rows = (n_steps / decimation as u64) as usize + 1;
    let mut per_inst: Vec<Vec<&ScalarVariable>> = names.iter().map(|_| Vec::new()).collect();
    if !plan.logging.writes_file() {
        // `log none`: no logged rows; the metrics read their own full-rate signals below.
    } else if plan.logging.variables.is_empty() {
        for (i, md) in mds.iter().enumerate() {
            for v in md.variables() {
                if v.causality() == Causality::Output && binding::is_loggable(v) {
                    per_inst[i].push(v);
                }
            }
        }
    } else {
        for v in &plan.logging.variables {
            let (i, sv) = resolve(v)?;
            binding::loggable(v, sv)?;
            if !per_inst[i].iter().any(|x| x.name == sv.name) {
                per_inst[i].push(sv);
            }
        }
    }
    let mut instances = Vec::new();
    let mut log_slots = Vec::new();
    for (i, vars) in per_inst.iter().enumerate() {
        let mut lv = Vec::new();
        let mut slots = Vec::new();
        for sv in vars {
            let kind = sv.base_type().and_then(kind_of).expect("filtered above");
            let slot = outs[i].slot(kind, sv.value_reference);
            slots.push((kind, slot));
            lv.push(LoggedVar {
                name: sv.name.clone(),
                kind,
                unit: sv.unit(mds[i]).map(str::to_string),
                description: sv.description.clone(),
            });
        }
        instances.push(LoggedInstance {
            instance: names[i].clone(),
            model_name: mds[i].model_name.clone(),
            rows: Default::default(),
            strings: Vec::new(),
            vars: lv,
        });
        log_slots.push(slots);
    }
    // Metrics, fed at full rate (a block of points at a time: `metric_block`).
    let mut metrics: Vec<MetricTrace> = Vec::new();
    let mut metric_block = MetricBlock::new();
    let points = usize::try_from(n_steps)
        .unwrap_or(usize::MAX)
        .saturating_add(1);
    for m in &plan.metrics {
        let (i, sv) = resolve(&m.signal)?;
        binding::metric_signal(&m.signal, sv)?;
        let idx = outs[i].slot(Kind::Real, sv.value_reference);
        // `recovered` also bounds further signals: one accumulator each, the verdict their min.
        let mut bounds = Vec::new();
        for (bound_var, bound_metric) in m.recovery_bounds() {
            let (bi, bsv) = resolve(&bound_var)?;
            binding::metric_signal(&bound_var, bsv)?;
            let bidx = outs[bi].slot(Kind::Real, bsv.value_reference);
            bounds.push(BoundTrace {
                accumulator: Accumulator::new(&bound_metric, points, Some(plan.simulation.step)),
                signal: metric_block.signal(bi, bidx),
            });
        }
        metrics.push(MetricTrace {
            var: m.signal.clone(),
            accumulator: Accumulator::new(m, points, Some(plan.simulation.step)),
            bounds,
            signal: metric_block.signal(i, idx),
        });
    }
    metric_block.allocate();
    let trace_capacity = TraceCapacity {
        n_steps,
        n_rows: n_rows as u64,
        stimuli: stimuli.len() as u64,
        logged_values: instances.iter().map(|i| i.vars.len() as u64).sum(),
        logged_strings: instances
            .iter()
            .flat_map(|i| &i.vars)
            .filter(|v| v.kind == Kind::Str)
            .count() as u64,
    };

    let (init_order, init_passes) = init_order(plan, &mds, &conn_targets, &targets, &names);
    Ok(Prepared {
        names,
        outs,
        ins,
        stim_samples: vec![0.0; stim_sources.len()],
        stim_sources,
        noise_samples: vec![0.0; noise_sources.len()],
        noise_sources,
        targets,
        targets_of,
        event_target,
        schedule,
        conn_targets,
        init_order,
        init_passes,
        assignments,
        trace: Trace {
            start: plan.simulation.start,
            step: plan.simulation.step,
            n_steps,
            grid: plan.simulation.grid(),
            completed: None,
            decimation,
            logged_k: Default::default(),
            instances,
            metrics,
            stimuli,
            messages: Vec::new(),
        },
        log_real_slots: log_slots
            .iter()
            .map(|slots| {
                slots
                    .iter()
                    .map(|&(kind, slot)| (kind == Kind::Real).then_some(slot))
                    .collect()
            })
            .collect(),
        log_slots,
        trace_capacity,
        metric_block,
        record_rows: true,
        step_targets: Default::default(),
    })
}

/// Dependencies of an output at initialization: `Some(inputs' value references)` when known.
fn init_dependencies(md: &ModelDescription, sv: &ScalarVariable) -> Option<Vec<u32>> {
    let index = md
        .variables()
        .iter()
        .position(|v| std::ptr::eq(v, sv))
        .map(|p| p as u32 + 1)?;
    let listed = md
        .model_structure
        .initial_unknowns
        .as_ref()
        .and_then(|u| u.unknowns.iter().find(|u| u.index == index));
    match listed {
        Some(u) => match &u.dependencies {
            Some(deps) => {
                let mut out = Vec::new();
                for d in deps.split_whitespace() {
                    let i: usize = d.parse().ok()?;
                    out.push(md.variables().get(i.checked_sub(1)?)?.value_reference);
                }
                Some(out)
            }
            // No attribute: depends on all knowns (every input).
            None => Some(
                md.variables()
                    .iter()
                    .filter(|v| v.causality() == Causality::Input)
                    .map(|v| v.value_reference)
                    .collect(),
            ),
        },
        None if sv.initial == Some(Initial::Exact) => Some(Vec::new()),
        None => None,
    }
}

/// Topological order of connections by InitialUnknowns dependencies, or plan order repeated.
fn init_order(
    plan: &Plan,
    mds: &[&ModelDescription],
    conn_targets: &[usize],
    targets: &[Target],
    names: &[String],
) -> (Vec<usize>, usize) {
    let n = plan.connections.len();
    let fallback = ((0..n).collect(), n.max(1));
    // deps[c] = connections that must be propagated before c.
    let mut deps: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (c, conn) in plan.connections.iter().enumerate() {
        let Some(fi) = names.iter().position(|x| *x == conn.from.instance) else {
            return fallback;
        };
        let Some(sv) = mds[fi].variable(&conn.from.variable) else {
            return fallback;
        };
        let Some(inputs) = init_dependencies(mds[fi], sv) else {
            return fallback;
        };
        for (c2, &t2) in conn_targets.iter().enumerate() {
            let t = &targets[t2];
            if t.inst == fi {
                let vr = mds[fi].variable(&t.var.variable).map(|v| v.value_reference);
                if vr.is_some_and(|vr| inputs.contains(&vr)) {
                    deps[c].push(c2);
                }
            }
        }
    }
    // Kahn, stable in plan order.
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let next = (0..n).find(|&c| !done[c] && deps[c].iter().all(|&d| done[d]));
        match next {
            Some(c) => {
                done[c] = true;
                order.push(c);
            }
            None => return fallback, // algebraic loop
        }
    }
    (order, 1)
}

/// A run whose span is not a whole number of steps ends with a shorter step, which hands every
/// FMU a second step size: refused, naming the capability and the stop times that would fit,
/// when an FMU says it cannot change its communication step (the attribute absent means false).
fn fixed_step_fmus_fit(
    plan: &Plan,
    names: &[String],
    mds: &[&ModelDescription],
) -> Result<(), SetupError> {
    if !plan.simulation.grid().needs_variable_step() {
        return Ok(());
    }
    let fixed: Vec<&str> = names
        .iter()
        .zip(mds)
        .filter(|(_, md)| {
            let cs = md.co_simulation.as_ref();
            !cs.and_then(|c| c.can_handle_variable_communication_step_size)
                .unwrap_or(false)
        })
        .map(|(n, _)| n.as_str())
        .collect();
    if fixed.is_empty() {
        return Ok(());
    }
    let why = plan.simulation.whole_steps().err().unwrap_or_default();
    Err(SetupError::Plan(format!(
        "{why}: the run would end with a shorter step, and {} cannot change its communication \
         step (canHandleVariableCommunicationStepSize is not true in its modelDescription)",
        fixed
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    )))
}

/// An event-driven String input is held in a buffer of [`STRING_CAPACITY`] bytes allocated
/// before the run (the loop does not allocate); a longer value known before the run is refused
/// here rather than cut silently.
fn fits_string_buffer(s: &str, target: &VarRef, what: &str) -> Result<(), SetupError> {
    if s.len() <= STRING_CAPACITY {
        return Ok(());
    }
    Err(SetupError::Plan(format!(
        "`{target}`: {what} is a String of {} bytes; the master holds at most {STRING_CAPACITY} \
         bytes of an event-driven String input and would cut it: use a shorter value",
        s.len()
    )))
}

fn set_assignment(inst: &mut Instance, vr: u32, value: &Value) -> Result<(), FmiError> {
    match value {
        Value::Real(x) => inst.set_real(&[vr], &[*x]).map(drop),
        Value::Integer(x) => inst.set_integer(&[vr], &[*x]).map(drop),
        Value::Boolean(b) => inst.set_boolean(&[vr], &[*b as i32]).map(drop),
        Value::String(s) => inst.set_string(vr, s).map(drop),
    }
}

/// Target value `u_k` and its random/stimulus part, per the algorithm document.
#[inline(always)]
fn target_value(t: &Target, outs: &[IoBuf], stim: &[f64], noise: &[f64]) -> (f64, f64) {
    let (base, mut random) = match t.drive {
        Drive::Connection {
            src,
            gain,
            offset,
            noise: nz,
        } => {
            let y = outs[src.inst].get(src.kind, src.idx);
            if t.kind != Kind::Real {
                return (y, 0.0);
            }
            match nz {
                Some(n) => ((gain * y + offset) + noise[n], noise[n]),
                None => (gain * y + offset, 0.0),
            }
        }
        Drive::SetStimulus(s) => (stim[s], stim[s]),
        Drive::Held => (t.held, 0.0),
    };
    let mut u = base;
    for &a in &t.adds {
        u += stim[a];
        random += stim[a];
    }
    (u, random)
}

impl Prepared {
    fn draw(&mut self, t: f64) {
        for (s, out) in self
            .stim_sources
            .iter_mut()
            .zip(self.stim_samples.iter_mut())
        {
            *out = s.sample(t);
        }
        for (n, out) in self
            .noise_sources
            .iter_mut()
            .zip(self.noise_samples.iter_mut())
        {
            *out = n.next();
        }
    }

    /// Compute and set all input targets of instance `i`; `record` stores the stimulus samples.
    /// Inlined: the step loop calls it with constant flags, and their branches fold away.
    #[inline(always)]
    fn set_inputs(
        &mut self,
        i: usize,
        inst: &mut Instance,
        record: bool,
        only_unconnected: bool,
    ) -> Result<(), FmiError> {
        // In the loop, the plain Real connections from their table, the rest one by one.
        let general = if only_unconnected {
            &self.targets_of[i]
        } else {
            self.set_links(i);
            &self.step_targets[i].other
        };
        let ins = &mut self.ins[i];
        for &ti in general {
            let t = &self.targets[ti];
            if only_unconnected && matches!(t.drive, Drive::Connection { .. }) {
                continue;
            }
            let (u, random) = target_value(t, &self.outs, &self.stim_samples, &self.noise_samples);
            match t.kind {
                Kind::Real => ins.r_val[t.slot] = u,
                Kind::Int => ins.i_val[t.slot] = u as i32,
                Kind::Bool => ins.b_val[t.slot] = (u != 0.0) as i32,
                // Strings are only connected (plan checks): copy the source's current value.
                Kind::Str => {
                    if let Drive::Connection { src, .. } = t.drive {
                        let value = self.outs[src.inst].s_val[src.idx].as_bytes();
                        ins.s_val[t.slot].store(value);
                    }
                }
            }
            // (A trace that keeps nothing drops the samples anyway: skip the pushes.)
            if record && self.record_rows {
                if let Some(r) = t.record {
                    // Capacity is the step count: a full column cannot happen here.
                    let st = &self.trace.stimuli[r];
                    let pushed = st.values.push(random) & st.applied.push(u);
                    debug_assert!(pushed, "stimulus columns sized for the run");
                }
            }
        }
        if only_unconnected {
            // Set only the unconnected targets, one value at a time (initialization only).
            for &ti in &self.targets_of[i] {
                let t = &self.targets[ti];
                if !matches!(t.drive, Drive::Connection { .. }) {
                    ins.write_one(inst, t.kind, t.slot)?;
                }
            }
            return Ok(());
        }
        ins.write(inst)
    }

    fn read_outputs(
        &mut self,
        i: usize,
        inst: &mut Instance,
        step_from: f64,
        t: f64,
    ) -> Result<(), RunFailure> {
        self.outs[i].read(inst)?;
        // Branch-free over the values (they are all read at every step; a NaN is the rare
        // case, named by the out-of-line `nan_output`).
        let any_nan = self.outs[i]
            .r_val
            .iter()
            .fold(false, |nan, x| nan | x.is_nan());
        if any_nan {
            return Err(self.nan_output(i, inst, step_from, t));
        }
        Ok(())
    }

    fn record_point(&mut self, k: u64) {
        let t = self.trace.time(k);
        self.metric_block
            .record(t, &self.outs, &mut self.trace.metrics);
        if self.record_rows && k.is_multiple_of(self.trace.decimation as u64) {
            for (i, li) in self.trace.instances.iter().enumerate() {
                if let Some(slots) = &self.log_real_slots[i] {
                    let r = &self.outs[i].r_val;
                    let pushed = li.rows.push_row(slots.len(), |j| r[slots[j]]);
                    debug_assert!(pushed, "row columns sized for the run");
                    continue;
                }
                for (j, &(kind, slot)) in self.log_slots[i].iter().enumerate() {
                    let x = match (kind, &li.strings[j]) {
                        (Kind::Str, Some(col)) => {
                            log_string(col, self.outs[i].s_val[slot].as_bytes(), k)
                        }
                        _ => self.outs[i].get(kind, slot),
                    };
                    let pushed = li.rows.push(x);
                    debug_assert!(pushed, "row columns sized for the run");
                }
            }
            // Last: publishes the complete row to the MCAP writer thread.
            let pushed = self.trace.logged_k.push(k as f64);
            debug_assert!(pushed, "logged_k sized for the run");
        }
        self.trace.completed = Some(k);
    }

    fn propagate_connection(&mut self, c: usize, insts: &mut [Instance]) -> Result<(), FmiError> {
        let ti = self.conn_targets[c];
        let (src, kind) = match self.targets[ti].drive {
            Drive::Connection { src, .. } => (src, self.targets[ti].kind),
            _ => return Ok(()),
        };
        // Read the source value now (initialization mode).
        self.outs[src.inst].read_one(&mut insts[src.inst], src.kind, src.idx)?;
        let t = &self.targets[ti];
        let (u, _) = target_value(t, &self.outs, &self.stim_samples, &self.noise_samples);
        let ins = &mut self.ins[t.inst];
        match kind {
            Kind::Real => ins.r_val[t.slot] = u,
            Kind::Int => ins.i_val[t.slot] = u as i32,
            Kind::Bool => ins.b_val[t.slot] = (u != 0.0) as i32,
            Kind::Str => ins.s_val[t.slot].store(self.outs[src.inst].s_val[src.idx].as_bytes()),
        }
        ins.write_one(&mut insts[t.inst], kind, t.slot)
    }
}

/// The row value of a logged String: the index of `value` in `col`, stored anew only when it
/// differs from the last one; NaN from the first value that found no room on (point `k`).
#[inline]
fn log_string(col: &StringColumn, value: &[u8], k: u64) -> f64 {
    if col.refused_at().is_some() {
        return f64::NAN;
    }
    let n = col.len();
    if n > 0 && col.equals(n - 1, value) {
        return (n - 1) as f64;
    }
    col.push(value).map_or_else(
        || {
            col.note_refused_point(k);
            f64::NAN
        },
        |e| e as f64,
    )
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
    simulate_recycling(plan, run, ctx, retention, on_start, None)
}

/// [`simulate_with`], taking instances from `recycle` and giving them back after the run.
pub fn simulate_recycling(
    plan: &Plan,
    run: &Run,
    ctx: &RunContext<'_>,
    retention: Retention,
    on_start: impl FnOnce(&Trace),
    mut recycle: Option<&mut dyn Recycle>,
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
        recycle.as_deref_mut(),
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
    match recycle {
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

/// Initialize, then step until the stop time, an interrupt, a failure (`Err`) or a termination
/// request (`Ok(Some)`). `loop_start` is set when the step loop begins.
///
/// Initialization, which runs once, and the step loop of each algorithm are separate functions,
/// so that the code run at every step is not spread among the rest: together they were one
/// 16 KiB function of which a Gauss–Seidel step used ~2 KiB (docs/performance.md, "Session 7").
/// Out of line: the profiling commands of docs/performance.md collect inside this function.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn run_instances(
    plan: &Plan,
    ctx: &RunContext<'_>,
    p: &mut Prepared,
    insts: &mut Vec<Instance>,
    warnings: &mut StepWarnings,
    initialized: &mut bool,
    interrupted: &mut bool,
    loop_start: &mut Option<Instant>,
    recycle: Option<&mut (dyn Recycle + '_)>,
) -> Result<Option<Termination>, RunFailure> {
    initialize_instances(plan, ctx, p, insts, initialized, recycle)?;
    // The step loop: no allocation, no lock (see tests/no_alloc.rs).
    *loop_start = Some(Instant::now());
    match plan.simulation.algorithm {
        Algorithm::GaussSeidel => step_loop::<false>(ctx, p, insts, warnings, interrupted),
        Algorithm::Jacobi => step_loop::<true>(ctx, p, insts, warnings, interrupted),
    }
}

/// Instantiate (or take reused instances), set the start values, initialize, and record point 0.
#[inline(never)]
fn initialize_instances(
    plan: &Plan,
    ctx: &RunContext<'_>,
    p: &mut Prepared,
    insts: &mut Vec<Instance>,
    initialized: &mut bool,
    mut recycle: Option<&mut (dyn Recycle + '_)>,
) -> Result<(), RunFailure> {
    let sim = &plan.simulation;
    let start = sim.start;
    for (i, name) in p.names.iter().enumerate() {
        let inst = match recycle.as_deref_mut().and_then(|r| r.take(i, name)) {
            Some(reused) => reused,
            None => ctx.fmus[name].instantiate(name, ctx.instantiate)?,
        };
        insts.push(inst);
    }
    for (i, vr, _, value) in &p.assignments {
        set_assignment(&mut insts[*i], *vr, value)?;
    }
    for inst in insts.iter_mut() {
        inst.setup_experiment(sim.tolerance, start, Some(sim.stop))?;
    }
    for inst in insts.iter_mut() {
        inst.enter_initialization_mode()?;
    }
    p.draw(start);
    p.apply_events(0);
    for (i, inst) in insts.iter_mut().enumerate() {
        p.set_inputs(i, inst, false, true)?;
    }
    for _ in 0..p.init_passes {
        for oi in 0..p.init_order.len() {
            let c = p.init_order[oi];
            p.propagate_connection(c, insts)?;
        }
    }
    for inst in insts.iter_mut() {
        inst.exit_initialization_mode()?;
    }
    *initialized = true;
    for (i, inst) in insts.iter_mut().enumerate() {
        p.read_outputs(i, inst, start, start)?;
    }
    p.record_point(0);
    Ok(())
}

/// [`step_instance`], keeping a termination request in `ended` (the first one counts) and
/// returning one whose step stopped short of `t + h`: the run then ends at `t` at once.
#[inline(always)]
fn step_keeping_end(
    inst: &mut Instance,
    i: usize,
    t: f64,
    h: f64,
    warnings: &mut StepWarnings,
    ended: &mut Option<Termination>,
) -> Result<Option<Termination>, RunFailure> {
    if let Stepped::Ended(e) = step_instance(inst, i, t, h, warnings)? {
        if !e.step_completed {
            return Ok(Some(e));
        }
        ended.get_or_insert(e);
    }
    Ok(None)
}

/// The steps from the start to the stop time, Gauss–Seidel (`JACOBI = false`: each instance
/// sees the outputs its predecessors just computed) or Jacobi (all inputs set from the previous
/// point, then every instance steps).
#[inline(never)]
fn step_loop<const JACOBI: bool>(
    ctx: &RunContext<'_>,
    p: &mut Prepared,
    insts: &mut [Instance],
    warnings: &mut StepWarnings,
    interrupted: &mut bool,
) -> Result<Option<Termination>, RunFailure> {
    let (grid, n) = (p.trace.grid, p.trace.n_steps);
    for k in 0..n {
        if ctx.interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
            *interrupted = true;
            break;
        }
        let t = grid.point(k);
        let t_next = grid.point(k + 1);
        // The step handed to fmi2DoStep is the distance between the two points, not the plan's
        // step: t + h_k then lands on t_next exactly (the subtraction of two neighbouring
        // points is exact), as with fmpy's simulate_fmu, which passes the same difference.
        let h_k = t_next - t;
        if k > 0 {
            p.draw(t);
            p.apply_events(k);
        }
        // A termination request whose step reached t_next: the point k + 1 is still completed
        // (the other instances finish their step), then the run ends. One that stopped short
        // ends the run at t_k at once.
        let mut ended: Option<Termination> = None;
        if JACOBI {
            for (i, inst) in insts.iter_mut().enumerate() {
                p.set_inputs(i, inst, true, false)?;
            }
            for (i, inst) in insts.iter_mut().enumerate() {
                if let Some(e) = step_keeping_end(inst, i, t, h_k, warnings, &mut ended)? {
                    return Ok(Some(e));
                }
            }
            for (i, inst) in insts.iter_mut().enumerate() {
                p.read_outputs(i, inst, t, t_next)?;
            }
        } else {
            for (i, inst) in insts.iter_mut().enumerate() {
                p.set_inputs(i, inst, true, false)?;
                if let Some(e) = step_keeping_end(inst, i, t, h_k, warnings, &mut ended)? {
                    return Ok(Some(e));
                }
                p.read_outputs(i, inst, t, t_next)?;
            }
        }
        p.record_point(k + 1);
        if let Some(pr) = ctx.progress {
            pr.store(k + 1, Ordering::Relaxed);
        }
        if ended.is_some() {
            return Ok(ended);
        }
    }
    Ok(None)
}
