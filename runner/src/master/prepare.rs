//! Resolution: a plan's run bound to the loaded FMUs' modelDescriptions (value references, base
//! types, drives of every input, log slots), and every buffer the run needs allocated, before
//! any FMI call ([`Prepared`]).

use super::*;

pub(super) fn kind_of(b: BaseType) -> Option<Kind> {
    Some(match b {
        BaseType::Real => Kind::Real,
        BaseType::Integer | BaseType::Enumeration => Kind::Int,
        BaseType::Boolean => Kind::Bool,
        BaseType::String => Kind::Str,
    })
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Slot {
    pub(super) inst: usize,
    pub(super) kind: Kind,
    pub(super) idx: usize,
}

#[derive(Debug)]
pub(super) enum Drive {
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
pub(super) struct Target {
    pub(super) var: VarRef,
    pub(super) inst: usize,
    pub(super) kind: Kind,
    pub(super) slot: usize,
    pub(super) drive: Drive,
    pub(super) adds: Vec<usize>,
    pub(super) held: f64,
    pub(super) record: Option<usize>,
}

pub(super) fn lookup<'m>(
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

pub(super) fn start_value(v: &ScalarVariable) -> f64 {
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
pub(super) fn driver_of(d: &Drive) -> Option<(Driver, Option<String>)> {
    match d {
        Drive::Held => None,
        Drive::Connection { .. } => Some((Driver::Connection, None)),
        Drive::SetStimulus(_) => Some((Driver::Stimulus, None)),
    }
}

/// Everything resolved and preallocated for one run.
pub(super) struct Prepared {
    pub(super) names: Vec<String>,
    pub(super) outs: Vec<IoBuf>,
    pub(super) ins: Vec<IoBuf>,
    pub(super) targets: Vec<Target>,
    pub(super) targets_of: Vec<Vec<usize>>,
    pub(super) stim_sources: Vec<SignalSource>,
    pub(super) stim_samples: Vec<f64>,
    pub(super) noise_sources: Vec<NoiseSource>,
    pub(super) noise_samples: Vec<f64>,
    pub(super) event_target: Vec<usize>,
    pub(super) schedule: EventSchedule,
    /// Target index of each connection, plan order.
    pub(super) conn_targets: Vec<usize>,
    /// Connections in initialization order (indices into `plan.connections`); passes.
    pub(super) init_order: Vec<usize>,
    pub(super) init_passes: usize,
    pub(super) assignments: Vec<(usize, u32, BaseType, Value)>,
    pub(super) trace: Trace,
    pub(super) log_slots: Vec<Vec<(Kind, usize)>>,
    /// Per instance, when every logged variable is a Real (the usual case): their `r_val`
    /// slots, so that a row is pushed in one [`Column::push_row`].
    pub(super) log_real_slots: Vec<Option<Box<[usize]>>>,
    pub(super) trace_capacity: TraceCapacity,
    /// The metrics' signals of the points not yet handed to their accumulators.
    pub(super) metric_block: MetricBlock,
    /// Whether logged rows are recorded at all: not when the trace keeps nothing
    /// ([`Retention::Discard`]: a run without MCAP or trace) and no String is logged (a String
    /// log can still run out of room and say so), so that such a run does not spend its steps
    /// pushing rows into columns that drop them.
    pub(super) record_rows: bool,
    /// The targets as the step loop sets them ([`fast::StepTargets`], split once `record_rows`
    /// is known).
    pub(super) step_targets: fast::StepTargets,
}

pub(super) fn prepare(
    plan: &Plan,
    run: &Run,
    fmus: &BTreeMap<String, Fmu>,
) -> Result<Prepared, SetupError> {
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

/// A run whose span is not a whole number of steps ends with a shorter step, which hands every
/// FMU a second step size: refused, naming the capability and the stop times that would fit,
/// when an FMU says it cannot change its communication step (the attribute absent means false).
pub(super) fn fixed_step_fmus_fit(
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
pub(super) fn fits_string_buffer(s: &str, target: &VarRef, what: &str) -> Result<(), SetupError> {
    if s.len() <= STRING_CAPACITY {
        return Ok(());
    }
    Err(SetupError::Plan(format!(
        "`{target}`: {what} is a String of {} bytes; the master holds at most {STRING_CAPACITY} \
         bytes of an event-driven String input and would cut it: use a shorter value",
        s.len()
    )))
}
