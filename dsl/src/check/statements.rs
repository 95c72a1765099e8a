//! Statements: the simulation settings, each statement lowered into [`Lowered`], and the event
//! times checked against the communication grid.

use super::{
    assign, fmt_num, suggest, tidy, Checker, Errs, Located, Lowered, PendingExpect, Target,
    MAX_EVENTS, MAX_RUNS, R,
};
use crate::ast::{self, AssignOp, CallArg, ExpectSubject, Span, Stmt};
use crate::diag::{truncate, Diagnostic};
use crate::units;
use dipc_plan as plan;
use dipc_plan::binding::{self, Driver};

fn action(op: AssignOp) -> plan::EventAction {
    match op {
        AssignOp::Set => plan::EventAction::Set,
        AssignOp::Add => plan::EventAction::Add,
    }
}

impl Checker<'_, '_> {
    /// An event's value in its input's base type ([`binding::event_target`] first, so a `+=` on
    /// a Boolean, enumeration or String is reported at the target): a Real takes a quantity in
    /// the input's unit (a difference for `+=`), the other types what `set` takes for them.
    fn event_value(
        &self,
        f: usize,
        target: &ast::VarPath,
        v: &super::Var,
        op: AssignOp,
        value: &ast::Value,
    ) -> R<plan::Value> {
        if let Err(e) = binding::event_target(&v.vref, &v.sv, action(op)) {
            if matches!(e, binding::BindingError::NotInput { .. }) {
                // The message and the hint listing the inputs.
                self.check_drivable(f, target.span, v, Driver::Event)?;
            }
            let d = self.err(f, target.span, e.to_string());
            return Err(vec![match e {
                binding::BindingError::AddToNonNumber { .. } => {
                    d.with_hint("`+=` adds a number; set a Boolean, enumeration or String with `=`")
                }
                _ => d,
            }]);
        }
        match (v.sv.base_type(), value) {
            (Some(fmi2_md::BaseType::Real), ast::Value::Quantity(q)) => Ok(plan::Value::Real(
                self.number(f, q, &self.event_value_target(v, op))?,
            )),
            _ => self.value_for(f, v, value),
        }
    }

    /// The last `simulate` wins; without one, the first FMU's DefaultExperiment.
    pub(super) fn simulation(&mut self, stmts: &[Located]) -> Option<plan::Simulation> {
        let last = stmts
            .iter()
            .rev()
            .find(|s| matches!(s.stmt.node, Stmt::Simulate { .. }));
        let Some(s) = last else {
            let de = self.instances.iter().find_map(|i| {
                let de = i.md.as_ref()?.default_experiment.clone()?;
                Some((i.name.clone(), de))
            });
            let mut message =
                "no `simulate` statement, and no FMU gives a DefaultExperiment".into();
            let mut hint = "add e.g. `simulate from 0 s to 120 s step 1 ms`".to_string();
            if let Some((inst, de)) = de {
                match (de.stop_time, de.step_size) {
                    (Some(stop), Some(step)) => {
                        return Some(plan::Simulation {
                            start: de.start_time.unwrap_or(0.0),
                            stop,
                            step,
                            algorithm: plan::Algorithm::GaussSeidel,
                            tolerance: None,
                        });
                    }
                    // Say what is missing rather than that nothing is there.
                    (Some(stop), None) => {
                        message = format!(
                            "no `simulate` statement, and the DefaultExperiment of `{inst}` gives \
                             a stop time ({stop} s) but no step size"
                        );
                        hint = format!("add e.g. `simulate to {stop} s step 1 ms`");
                    }
                    (None, Some(step)) => {
                        message = format!(
                            "no `simulate` statement, and the DefaultExperiment of `{inst}` gives \
                             a step size ({step} s) but no stop time"
                        );
                        hint = format!("add e.g. `simulate to 10 s step {step} s`");
                    }
                    (None, None) => {
                        message = format!(
                            "no `simulate` statement, and the DefaultExperiment of `{inst}` gives \
                             neither a stop time nor a step size"
                        );
                    }
                }
            }
            let file = self
                .files
                .first()
                .map(|f| f.name.clone())
                .unwrap_or_default();
            if self.diags.is_empty() {
                self.diags
                    .push(Diagnostic::file_error(file, message).with_hint(hint));
            }
            return None;
        };
        let Stmt::Simulate {
            from,
            to,
            step,
            tolerance,
            using,
        } = &s.stmt.node
        else {
            unreachable!("filtered above")
        };
        let f = s.file;
        let time = Target::time();
        let r = (|| -> R<plan::Simulation> {
            let start = match from {
                Some(q) => self.number(f, q, &time)?,
                None => 0.0,
            };
            let stop = self.number(f, to, &time)?;
            let step = match step {
                Some(q) => self.number(f, q, &time)?,
                None => self
                    .instances
                    .iter()
                    .find_map(|i| i.md.as_ref()?.default_experiment.as_ref()?.step_size)
                    .ok_or_else(|| {
                        vec![self
                            .err(f, s.stmt.span, "no communication step given")
                            .with_hint("add `step 1 ms`")]
                    })?,
            };
            let algorithm = match using.as_ref().map(|u| u.node.as_str()) {
                None | Some("gauss_seidel") => plan::Algorithm::GaussSeidel,
                Some("jacobi") => plan::Algorithm::Jacobi,
                Some(other) => {
                    let u = using.as_ref().expect("matched Some");
                    let d = self.err(
                        f,
                        u.span,
                        format!("unknown master algorithm `{}`", truncate(other, 40)),
                    );
                    return Err(vec![suggest(d, other, ["gauss_seidel", "jacobi"], || {
                        "use `gauss_seidel` or `jacobi`".into()
                    })]);
                }
            };
            if !(step > 0.0) {
                return Err(vec![self.err(f, s.stmt.span, "the step must be > 0")]);
            }
            if !(stop > start) {
                return Err(vec![self.err(
                    f,
                    to.span,
                    "the stop time must be after the start time",
                )]);
            }
            if (stop - start) / step > 1.0e10 {
                return Err(vec![self.err(
                    f,
                    s.stmt.span,
                    "more than 10^10 communication steps: is the step unit right?",
                )]);
            }
            let tolerance = match tolerance {
                Some(q) => {
                    let dimensionless = Target::of_dim(units::DIMENSIONLESS, "a tolerance");
                    let tol = self.number(f, q, &dimensionless)?;
                    if !(tol > 0.0) {
                        return Err(vec![self
                            .err(
                                f,
                                q.span,
                                format!(
                                    "the tolerance must be finite and > 0, got {}",
                                    fmt_num(tol)
                                ),
                            )
                            .with_hint(
                                "it is the FMUs' relative tolerance, a plain number: e.g. \
                                 `tolerance 1e-6`",
                            )]);
                    }
                    Some(tol)
                }
                None => None,
            };
            // A span that is not a whole number of steps is fine: the run ends with one shorter
            // step (`dipc_plan::Simulation::grid`), as other masters end such a run.
            Ok(plan::Simulation {
                start,
                stop,
                step,
                algorithm,
                tolerance,
            })
        })();
        match r {
            Ok(sim) => Some(sim),
            Err(e) => {
                self.report(e);
                None
            }
        }
    }

    /// One statement into `low`. `sim` is `None` when the simulation is broken (already
    /// reported): the rest is still checked, but not against the time grid.
    pub(super) fn statement(
        &self,
        s: &Located,
        sim: Option<&plan::Simulation>,
        low: &mut Lowered,
    ) -> R<()> {
        let f = s.file;
        match &s.stmt.node {
            Stmt::Include { .. } | Stmt::Fmu { .. } | Stmt::Simulate { .. } => {}
            Stmt::Set(set) => {
                let a = self.set(f, set)?;
                assign(&mut low.parameters, a);
            }
            Stmt::Connect { from, to, options } => {
                for c in self.connect(f, from, to, options, &mut low.noise_sources)? {
                    low.connections.push((c, f, s.stmt.span));
                }
            }
            Stmt::Stimulus {
                target,
                all_inputs: true,
                op,
                signal,
            } => {
                for st in self.all_inputs_table(f, target, *op, signal)? {
                    low.stimuli.push((st, f, s.stmt.span));
                }
            }
            Stmt::Stimulus {
                target,
                all_inputs: false,
                op,
                signal,
            } => {
                let v = self.var(f, target)?;
                let table = signal.name.node == "table";
                self.check_stimulus_target(f, target.span, &v, table)?;
                let sig = self.signal(f, signal, &v, &mut low.noise_sources)?;
                let st = plan::Stimulus {
                    target: v.vref.clone(),
                    signal: sig,
                    mode: match op {
                        AssignOp::Set => plan::StimulusMode::Set,
                        AssignOp::Add => plan::StimulusMode::Add,
                    },
                };
                self.check_stimulus_binding(f, target.span, signal, &v, &st)?;
                low.stimuli.push((st, f, s.stmt.span));
            }
            Stmt::At {
                times,
                target,
                op,
                value,
            } => {
                let v = self.var(f, target)?;
                let val = self.event_value(f, target, &v, *op, value)?;
                let mut ts = Vec::new();
                for t in times {
                    let x = self.number(f, t, &Target::time())?;
                    if let Some(e) = sim.and_then(|sim| sim.grid_index(x).err()) {
                        return Err(vec![self.grid_error(f, t.span, &e, "event time", "")]);
                    }
                    ts.push(x);
                }
                low.events.push((
                    plan::Event {
                        target: v.vref,
                        action: action(*op),
                        value: val,
                        when: plan::EventTimes::At(ts),
                    },
                    f,
                    target.span,
                ));
            }
            Stmt::Every {
                period,
                from,
                target,
                op,
                value,
            } => {
                let v = self.var(f, target)?;
                let val = self.event_value(f, target, &v, *op, value)?;
                let p = self.number(f, period, &Target::time())?;
                if !(p > 0.0) {
                    return Err(vec![self.err(f, period.span, "the period must be > 0")]);
                }
                let first = match from {
                    Some(q) => self.number(f, q, &Target::time())?,
                    None => sim.map(|s| s.start).unwrap_or(0.0) + p,
                };
                if let Some(sim) = sim.filter(|s| (s.stop - first) / p > MAX_EVENTS as f64) {
                    return Err(vec![self.err(
                        f,
                        period.span,
                        format!(
                            "every {} s from {} s to {} s is more than {MAX_EVENTS} events: is \
                             the period's unit right?",
                            fmt_num(p),
                            fmt_num(first),
                            fmt_num(sim.stop)
                        ),
                    )]);
                }
                let when = plan::EventTimes::Every { first, period: p };
                if let Some((i, e)) = sim.and_then(|sim| sim.event_points(&when, |_| {}).err()) {
                    // The first time is the `from` value when written, else start + period.
                    let at = match from {
                        Some(q) if i == 0 && !matches!(e, plan::GridError::Period { .. }) => q.span,
                        _ => period.span,
                    };
                    let (what, note) = if i == 0 {
                        ("first event time", String::new())
                    } else {
                        ("event time", format!(" (first + {i}·period)"))
                    };
                    let mut d = self.grid_error(f, at, &e, what, &note);
                    if i > 0 {
                        d = d.with_hint("the period must be a whole number of steps");
                    }
                    return Err(vec![d]);
                }
                low.events.push((
                    plan::Event {
                        target: v.vref,
                        action: action(*op),
                        value: val,
                        when,
                    },
                    f,
                    target.span,
                ));
            }
            Stmt::Log {
                none,
                file,
                patterns,
                every,
            } => {
                let mut variables = Vec::new();
                let mut errs = Vec::new();
                for p in patterns {
                    match self.log_pattern(f, p) {
                        Ok(vs) => {
                            for v in vs {
                                if !variables.contains(&v) {
                                    variables.push(v);
                                }
                            }
                        }
                        Err(e) => errs.extend(e),
                    }
                }
                let decimation = match every {
                    Some(n) if n.node == 0 || n.node > u32::MAX as u64 => {
                        errs.push(self.err(
                            f,
                            n.span,
                            "log every n: n must be between 1 and 2^32-1",
                        ));
                        1
                    }
                    Some(n) => n.node as u32,
                    None => 1,
                };
                if let Some(fl) = file {
                    if fl.node.is_empty() {
                        errs.push(self.err(f, fl.span, "the log file name is empty"));
                    } else if fl.node.contains('\0') {
                        errs.push(self.err(
                            f,
                            fl.span,
                            "the log file name contains a NUL character",
                        ));
                    }
                }
                if !errs.is_empty() {
                    return Err(errs);
                }
                low.logging = Some(plan::Logging {
                    output: if none.is_some() {
                        plan::LogOutput::None
                    } else {
                        plan::LogOutput::Mcap
                    },
                    file: file
                        .as_ref()
                        .map(|f| f.node.clone())
                        .unwrap_or_else(|| plan::DEFAULT_MCAP_FILE.into()),
                    variables,
                    decimation,
                });
            }
            Stmt::Metric { name, call } => {
                if let Some((_, _, pf, ps)) = low.metrics.iter().find(|m| m.0.name == name.node) {
                    let (l, _) = self.files[*pf].line_col(ps.start);
                    return Err(vec![self
                        .err(
                            f,
                            name.span,
                            format!("metric `{}` is defined twice", name.node),
                        )
                        .with_hint(format!(
                            "the first definition is at {}:{l}",
                            self.files[*pf].name
                        ))]);
                }
                let (m, t) = self
                    .metric(f, name.node.clone(), call, sim)
                    .inspect_err(|_| {
                        low.failed_metrics.insert(name.node.clone());
                    })?;
                low.metrics.push((m, t, f, name.span));
            }
            Stmt::Expect {
                subject,
                op,
                value,
                runs,
            } => {
                let (metric, metric_span, aggregate) = match subject {
                    ExpectSubject::Metric(id) => (id.node.clone(), id.span, None),
                    ExpectSubject::Aggregate { function, metric } => (
                        metric.node.clone(),
                        metric.span,
                        // The grammar admits only the functions `from_name` knows.
                        plan::Aggregate::from_name(&function.node),
                    ),
                    ExpectSubject::Call(call)
                        if plan::Aggregate::from_name(&call.name.node).is_some() =>
                    {
                        return Err(vec![self
                            .err(
                                f,
                                call.span,
                                format!(
                                    "`{}(...)` takes the name of a metric, not a signal or options",
                                    call.name.node
                                ),
                            )
                            .with_hint(format!(
                                "define it first, e.g. `metric ts1 = settling_time(plant.theta1)`, \
                                 then write `expect {}(ts1) < ...`",
                                call.name.node
                            ))]);
                    }
                    ExpectSubject::Call(call) => {
                        let signal = call
                            .args
                            .iter()
                            .find_map(|a| match a {
                                CallArg::Var(v) => Some(v.variable.node.clone()),
                                _ => None,
                            })
                            .unwrap_or_default();
                        let base = format!("{}_{}", call.name.node, signal);
                        let mut name = base.clone();
                        let mut k = 2;
                        while low.metrics.iter().any(|m| m.0.name == name) {
                            name = format!("{base}_{k}");
                            k += 1;
                        }
                        let (m, t) = self.metric(f, name.clone(), call, sim)?;
                        low.metrics.push((m, t, f, call.span));
                        (name, call.span, None)
                    }
                };
                low.expects.push(PendingExpect {
                    file: f,
                    span: s.stmt.span,
                    metric,
                    metric_span,
                    aggregate,
                    op: op.node,
                    value: value.clone(),
                    runs: runs.clone(),
                });
            }
            Stmt::Plot {
                title,
                signals,
                runs,
            } => {
                let p = self.plot(f, title, signals, runs)?;
                low.plots.push(p);
            }
            Stmt::Variant { name, body } => {
                if let Some((prev, pf, _)) = low.variants.iter().find(|v| v.0.node == name.node) {
                    let (l, _) = self.files[*pf].line_col(prev.span.start);
                    return Err(vec![self
                        .err(
                            f,
                            name.span,
                            format!("variant `{}` is defined twice", name.node),
                        )
                        .with_hint(format!(
                            "the first is at {}:{l}",
                            self.files[*pf].name
                        ))]);
                }
                let mut overrides = Vec::new();
                let mut errs = Vec::new();
                for item in body {
                    if let ast::BlockItem::Set(set) = item {
                        match self.set(f, &set.node) {
                            Ok(a) => assign(&mut overrides, a),
                            Err(e) => errs.extend(e),
                        }
                    }
                }
                if !errs.is_empty() {
                    return Err(errs);
                }
                low.variants.push((name.clone(), f, overrides));
            }
            Stmt::Sweep { axes } => {
                let mut errs = Vec::new();
                for a in axes {
                    let group = low.axes.last().map_or(0, |b| b.group + 1);
                    match self.tied_axis(f, a, group) {
                        Ok(members) => {
                            let paths = std::iter::once(&a.target).chain(&a.tied);
                            for (ax, p) in members.into_iter().zip(paths) {
                                if low.axes.iter().any(|b| b.target == ax.target) {
                                    errs.push(self.err(
                                        f,
                                        p.span,
                                        format!("`{}` is swept twice", ax.target),
                                    ));
                                } else {
                                    low.axes.push(ax);
                                }
                            }
                        }
                        Err(e) => errs.extend(e),
                    }
                }
                if !errs.is_empty() {
                    return Err(errs);
                }
            }
            Stmt::Repeat { first, last } => {
                let errs: Errs = [first, last]
                    .into_iter()
                    .filter_map(|n| self.uint(f, n, "the seed").err())
                    .flatten()
                    .collect();
                if !errs.is_empty() {
                    return Err(errs);
                }
                if first.node > last.node {
                    return Err(vec![self.err(
                        f,
                        s.stmt.span,
                        "the first seed is after the last",
                    )]);
                }
                if last.node - first.node >= MAX_RUNS as u64 {
                    return Err(vec![self.err(
                        f,
                        s.stmt.span,
                        format!("more than {MAX_RUNS} seeds"),
                    )]);
                }
                low.seeds = Some((first.node, last.node));
            }
        }
        Ok(())
    }

    /// "the {what} T s{note} is …": an event time the runner would refuse (see
    /// [`plan::Simulation::grid_index`]).
    pub(super) fn grid_error(
        &self,
        f: usize,
        span: Span,
        e: &plan::GridError,
        what: &str,
        note: &str,
    ) -> Diagnostic {
        let s = |x: f64| fmt_num(tidy(x));
        match *e {
            plan::GridError::Outside { time, start, stop } => self.err(
                f,
                span,
                format!(
                    "the {what} {} s{note} is outside the simulation [{}, {}] s",
                    s(time),
                    s(start),
                    s(stop)
                ),
            ),
            plan::GridError::OffGrid { time, below, above } => self
                .err(
                    f,
                    span,
                    format!(
                        "the {what} {} s{note} is not a communication point",
                        s(time)
                    ),
                )
                .with_hint(format!(
                    "events happen at communication points; the nearest are {} s and {} s",
                    s(below),
                    s(above)
                )),
            plan::GridError::Period { period, step } => self.err(
                f,
                span,
                format!(
                    "the period {} s is shorter than one communication step ({} s)",
                    s(period),
                    s(step)
                ),
            ),
        }
    }

    pub(super) fn set(&self, f: usize, set: &ast::SetStmt) -> R<plan::Assignment> {
        let v = self.var(f, &set.target)?;
        self.check_settable(f, &set.target, &v)?;
        let value = self.value_for(f, &v, &set.value)?;
        Ok(plan::Assignment {
            target: v.vref,
            value,
        })
    }
}
