//! Signals and connections: stimulus signals and noise levels, `connect` (patterns expanded
//! pairwise, units folded into gain and offset), `log` patterns, and the one-driver-per-input
//! conflicts between connections, stimuli and events.

use super::{shown, var_list, Checker, Errs, Lowered, Target, Var, R};
use crate::ast::{self, ConnOption, Span, Spanned};
use crate::diag::truncate;
use crate::units::{self, DIMENSIONLESS};
use dipc_plan as plan;
use dipc_plan::binding::{self, BindingError, Driver};
use dipc_plan::pattern::{glob, is_glob};
use fmi2_md::{BaseType, Causality, ScalarVariable};
use std::collections::BTreeMap;

/// For a pattern with one `*`: the part of `name` the star stands for.
fn star_capture<'n>(pattern: &str, name: &'n str) -> Option<&'n str> {
    let (pre, post) = pattern.split_once('*')?;
    if name.len() >= pre.len() + post.len() && name.starts_with(pre) && name.ends_with(post) {
        Some(&name[pre.len()..name.len() - post.len()])
    } else {
        None
    }
}

impl Checker<'_, '_> {
    /// Stimuli drive Real inputs ([`binding::drivable`]); events use it for its input rule and hint.
    pub(super) fn check_drivable(&self, file: usize, span: Span, v: &Var, by: Driver) -> R<()> {
        binding::drivable(&v.vref, &v.sv, by).map_err(|e| {
            let d = self.err(file, span, e.to_string());
            vec![match e {
                BindingError::NotInput { .. } => d.with_hint(format!(
                    "inputs of `{}`: {}",
                    v.vref.instance,
                    var_list(self.md(v), |sv| sv.causality() == Causality::Input)
                )),
                _ => d,
            }]
        })
    }

    /// What a stimulus may target: an input ([`binding::drivable`]'s rule and hint) that is a
    /// Real, or for a `table` also an Integer, Boolean or enumeration (held between rows; the
    /// rest of that rule, [`binding::stimulus_drivable`], needs the signal:
    /// [`Checker::check_stimulus_binding`]). The other signals are Real functions of time.
    pub(super) fn check_stimulus_target(
        &self,
        file: usize,
        span: Span,
        v: &Var,
        table: bool,
    ) -> R<()> {
        match binding::drivable(&v.vref, &v.sv, Driver::Stimulus) {
            Err(BindingError::NotRealInput { .. }) | Ok(()) => {}
            Err(_) => return self.check_drivable(file, span, v, Driver::Stimulus),
        }
        let ty = v.sv.base_type();
        let discrete = matches!(
            ty,
            Some(BaseType::Integer | BaseType::Boolean | BaseType::Enumeration)
        );
        if ty == Some(BaseType::Real) || (table && discrete) {
            return Ok(());
        }
        let Some(_) = ty else {
            let e = BindingError::Untyped {
                var: v.vref.clone(),
            };
            return Err(vec![self.err(file, span, e.to_string())]);
        };
        let e = BindingError::NotRealInput {
            var: v.vref.clone(),
            by: Driver::Stimulus,
            ty: binding::type_phrase(&v.sv),
        };
        let d = self.err(file, span, e.to_string());
        Err(vec![if discrete {
            d.with_hint(
                "a `table` also drives Integer, Boolean and enumeration inputs (held between \
                 rows), and events (`at`, `every`) set inputs of every type",
            )
        } else {
            d.with_hint("a String input takes events (`at`, `every`), not stimuli")
        }])
    }

    /// A stimulus signal for the input `v` (checked by [`Checker::check_stimulus_target`]).
    pub(super) fn signal(
        &self,
        file: usize,
        call: &ast::Call,
        v: &Var,
        noise_sources: &mut u64,
    ) -> R<plan::Signal> {
        const SIGNALS: [&str; 7] = [
            "constant", "step", "ramp", "sine", "pulse", "noise", "table",
        ];
        let t = &self.target_of(v);
        let time = Target::time();
        let per_second = Target {
            dim: t
                .dim
                .map(|d| units::sub(&d, &time.dim.expect("s has a dim"))),
            factor: t.factor,
            offset: 0.0,
            label: format!("{} per second", t.label),
            unit: None,
        };
        let hz = Target::of_dim(units::lookup("Hz").expect("Hz").dim, "a frequency");
        let rad = Target::of_dim(units::lookup("rad").expect("rad").dim, "a phase");
        let allowed: &[&str] = match call.name.node.as_str() {
            "constant" => &["value"],
            "step" => &["time", "before", "after"],
            "ramp" => &["start", "slope", "stop"],
            "sine" => &["amplitude", "freq", "phase", "offset"],
            "pulse" => &["amplitude", "period", "width", "start"],
            "noise" => &["std", "snr", "power", "seed"],
            "table" => return self.table(file, call, v),
            other => {
                return Err(vec![self.unknown_name(
                    file,
                    call.name.span,
                    "signal",
                    other,
                    &SIGNALS,
                )]);
            }
        };
        let a = self.args(file, call, allowed)?;
        self.no_vars(file, call, &a)?;
        let opt = |key: &str, t: &Target, default: f64| -> R<f64> {
            match a.named.get(key) {
                Some(q) => self.number(file, q, t),
                None => Ok(default),
            }
        };
        let req = |key: &str, t: &Target| -> R<f64> {
            let q = self.required(file, call, &a, key)?;
            self.number(file, q, t)
        };
        Ok(match call.name.node.as_str() {
            "constant" => plan::Signal::Constant {
                value: req("value", t)?,
            },
            "step" => plan::Signal::Step {
                time: req("time", &time)?,
                before: opt("before", t, 0.0)?,
                after: req("after", t)?,
            },
            "ramp" => plan::Signal::Ramp {
                start: opt("start", &time, 0.0)?,
                slope: req("slope", &per_second)?,
                stop: match a.named.get("stop") {
                    Some(q) => Some(self.number(file, q, &time)?),
                    None => None,
                },
            },
            "sine" => plan::Signal::Sine {
                amplitude: req("amplitude", t)?,
                freq_hz: req("freq", &hz)?,
                phase: opt("phase", &rad, 0.0)?,
                offset: opt("offset", t, 0.0)?,
            },
            "pulse" => {
                // Without a period: one pulse.
                let period = match a.named.get("period") {
                    Some(q) => Some(self.number(file, q, &time)?),
                    None => None,
                };
                let width = req("width", &time)?;
                if !(width > 0.0 && period.is_none_or(|p| p > 0.0 && width <= p)) {
                    return Err(vec![self.err(
                        file,
                        call.span,
                        "a pulse needs 0 < width <= period",
                    )]);
                }
                plan::Signal::PulseTrain {
                    amplitude: req("amplitude", t)?,
                    period,
                    width,
                    start: opt("start", &time, 0.0)?,
                }
            }
            _ => {
                let level = self.noise_level(
                    file,
                    call.span,
                    a.named.get("std").copied(),
                    a.named
                        .get("snr")
                        .copied()
                        .zip(a.named.get("power").copied()),
                    t,
                )?;
                *noise_sources += 1;
                let seed = match a.named.get("seed") {
                    Some(q) => self.seed(file, q)?,
                    None => *noise_sources,
                };
                plan::Signal::Noise(plan::Noise { level, seed })
            }
        })
    }

    pub(super) fn noise_level(
        &self,
        file: usize,
        span: Span,
        std: Option<&ast::Quantity>,
        snr: Option<(&ast::Quantity, &ast::Quantity)>,
        t: &Target,
    ) -> R<plan::NoiseLevel> {
        match (std, snr) {
            (Some(q), None) => {
                let s = self.number(file, q, &t.delta())?;
                if s < 0.0 {
                    return Err(vec![self.err(file, q.span, "a standard deviation is >= 0")]);
                }
                Ok(plan::NoiseLevel::Std(s))
            }
            (None, Some((snr, power))) => {
                if let Some(u) = &snr.unit {
                    if u.node != "dB" {
                        return Err(vec![self
                            .err(file, u.span, format!("an SNR is in `dB`, not `{}`", u.node))
                            .with_hint("write e.g. `snr 40 dB`")]);
                    }
                }
                let snr_db = snr.expr.eval();
                let squared = Target {
                    dim: t.dim.map(|d| units::scale(&d, 2)),
                    factor: t.factor * t.factor,
                    offset: 0.0,
                    label: format!("the signal power of {} (its unit squared)", t.label),
                    unit: None,
                };
                let signal_power = self.number(file, power, &squared)?;
                if !snr_db.is_finite() || signal_power < 0.0 {
                    return Err(vec![self.err(
                        file,
                        span,
                        "noise needs a finite SNR and a signal power >= 0",
                    )]);
                }
                Ok(plan::NoiseLevel::Snr {
                    snr_db,
                    signal_power,
                })
            }
            _ => Err(vec![self
                .err(
                    file,
                    span,
                    "noise needs either `std` or both `snr` and `power`",
                )
                .with_hint(
                    "e.g. `noise std 0.01 rad` or `noise snr 40 dB power 0.01`",
                )]),
        }
    }

    /// The variables a `log` (or `plot`) entry names: one exact name (any causality), or the
    /// matches of a pattern, in the FMU's order. A pattern matches inputs and outputs; one with
    /// `**` matches every variable whatever its causality (locals, derivatives, parameters, …),
    /// but the independent variable (time, which every logged row has).
    pub(super) fn log_pattern(&self, f: usize, p: &ast::VarPath) -> R<Vec<plan::VarRef>> {
        if !is_glob(&p.variable.node) {
            let v = self.var(f, p)?;
            binding::loggable(&v.vref, &v.sv)
                .map_err(|e| vec![self.err(f, p.span, e.to_string())])?;
            return Ok(vec![v.vref]);
        }
        let inst = self.instance(f, &p.instance)?;
        let Some(md) = &self.instances[inst].md else {
            return Ok(vec![]);
        };
        let every = p.variable.node.contains("**");
        let in_out =
            |v: &ScalarVariable| matches!(v.causality(), Causality::Input | Causality::Output);
        let any = |v: &ScalarVariable| v.causality() != Causality::Independent;
        let matching = |keep: &dyn Fn(&ScalarVariable) -> bool| -> Vec<&ScalarVariable> {
            md.variables()
                .iter()
                .filter(|v| keep(v))
                .filter(|v| binding::is_loggable(v))
                .filter(|v| glob(&p.variable.node, &v.name))
                .collect()
        };
        let found = matching(if every { &any } else { &in_out });
        if found.is_empty() {
            let pattern = truncate(&crate::fmt::variable(&p.variable.node, true), 60);
            if every {
                return Err(vec![self
                    .err(
                        f,
                        p.variable.span,
                        format!("no variable of `{}` matches `{pattern}`", p.instance.node),
                    )
                    .with_hint(format!("its variables: {}", var_list(md, any)))]);
            }
            let mut hint = format!("its inputs and outputs: {}", var_list(md, in_out));
            // Derivatives and states are locals: say that `**` reaches them.
            let others = matching(&any);
            if !others.is_empty() {
                let names: Vec<String> = others
                    .iter()
                    .take(3)
                    .map(|v| format!("`{}`", shown(&v.name)))
                    .collect();
                let more = if others.len() > 3 { ", …" } else { "" };
                let wider = p.variable.node.replacen('*', "**", 1);
                let example = if wider.contains("**") {
                    format!(
                        "`{}.{}`",
                        p.instance.node,
                        crate::fmt::variable(&wider, true)
                    )
                } else {
                    format!("`{}.**`", p.instance.node)
                };
                hint.push_str(&format!(
                    "; it would match {}{more}, of other causalities: a pattern with `**` \
                     matches every variable whatever its causality, e.g. {example}",
                    names.join(", ")
                ));
            }
            return Err(vec![self
                .err(
                    f,
                    p.variable.span,
                    format!(
                        "no input or output of `{}` matches `{pattern}`",
                        p.instance.node
                    ),
                )
                .with_hint(hint)]);
        }
        Ok(found
            .into_iter()
            .map(|v| plan::VarRef {
                instance: p.instance.node.clone(),
                variable: v.name.clone(),
            })
            .collect())
    }

    /// A connection statement, patterns expanded pairwise.
    pub(super) fn connect(
        &self,
        f: usize,
        from: &ast::VarPath,
        to: &ast::VarPath,
        options: &[ConnOption],
        noise_sources: &mut u64,
    ) -> R<Vec<plan::Connection>> {
        let (fs, ts) = (
            from.variable.node.matches('*').count(),
            to.variable.node.matches('*').count(),
        );
        let pairs: Vec<(Var, Var)> =
            if fs == 0 && ts == 0 && !is_glob(&from.variable.node) && !is_glob(&to.variable.node) {
                let a = self.var(f, from);
                let b = self.var(f, to);
                match (a, b) {
                    (Ok(a), Ok(b)) => vec![(a, b)],
                    (a, b) => {
                        let mut e = a.err().unwrap_or_default();
                        e.extend(b.err().unwrap_or_default());
                        return Err(e);
                    }
                }
            } else if fs == 1
                && ts == 1
                && !from.variable.node.contains('?')
                && !to.variable.node.contains('?')
            {
                self.pattern_pairs(f, from, to)?
            } else {
                return Err(vec![self
                    .err(
                        f,
                        from.span.start_to(to.span),
                        "a pattern connection has exactly one `*` on each side",
                    )
                    .with_hint("e.g. `connect plant.theta* -> ctrl.y_theta*`")]);
            };
        let mut errs = Vec::new();
        let mut out = Vec::new();
        for (i, (a, b)) in pairs.iter().enumerate() {
            let r = (|| -> R<plan::Connection> {
                let ty = self.check_direction(f, from, to, a, b)?;
                let (ta, tb) = (self.target_of(a), self.target_of(b));
                if let (Some(da), Some(db)) = (ta.dim, tb.dim) {
                    if da != db {
                        return Err(vec![self.err(
                            f,
                            from.span.start_to(to.span),
                            format!(
                                "{} cannot drive {}: {} is not {}",
                                ta.label,
                                tb.label,
                                units::describe(&da),
                                units::describe(&db)
                            ),
                        )]);
                    }
                }
                let mut c = plan::Connection {
                    from: a.vref.clone(),
                    to: b.vref.clone(),
                    gain: 1.0,
                    offset: 0.0,
                    noise: None,
                };
                for o in options {
                    match o {
                        ConnOption::Gain(q) => {
                            c.gain = self.number(f, q, &Target::of_dim(DIMENSIONLESS, "a gain"))?
                        }
                        ConnOption::Offset(q) => c.offset = self.number(f, q, &tb.delta())?,
                        ConnOption::NoiseStd { std, seed, span } => {
                            if let Some(sd) = seed {
                                self.uint(f, sd, "the seed")?;
                            }
                            let level = self.noise_level(f, *span, Some(std), None, &tb)?;
                            c.noise = Some(self.noise(level, seed.as_ref(), i, noise_sources));
                        }
                        ConnOption::NoiseSnr {
                            snr,
                            power,
                            seed,
                            span,
                        } => {
                            if let Some(sd) = seed {
                                self.uint(f, sd, "the seed")?;
                            }
                            let level =
                                self.noise_level(f, *span, None, Some((snr, power)), &tb)?;
                            c.noise = Some(self.noise(level, seed.as_ref(), i, noise_sources));
                        }
                    }
                }
                // The plan copies raw values (`to = gain·from + offset`): when the two ends'
                // units differ (`deg` → `rad`, `degC` → `K`), fold the conversion of `from`
                // into the input's unit into gain and offset. `gain` stays the dimensionless
                // factor the script wrote, applied to the converted value.
                let both = ta.dim.is_some() && tb.dim.is_some();
                if both && (ta.factor != tb.factor || ta.offset != tb.offset) {
                    let k = ta.factor / tb.factor;
                    let k0 = (ta.offset - tb.offset) / tb.factor;
                    c.offset += c.gain * k0;
                    c.gain *= k;
                }
                binding::connection_options(&c, ty)
                    .map_err(|e| vec![self.err(f, from.span.start_to(to.span), e.to_string())])?;
                Ok(c)
            })();
            match r {
                Ok(c) => out.push(c),
                Err(e) => errs.extend(e),
            }
        }
        if errs.is_empty() {
            Ok(out)
        } else {
            Err(errs)
        }
    }

    /// Explicit seeds of a pattern connection count up per match; omitted seeds count noise sources.
    pub(super) fn noise(
        &self,
        level: plan::NoiseLevel,
        seed: Option<&Spanned<u64>>,
        i: usize,
        n: &mut u64,
    ) -> plan::Noise {
        *n += 1;
        plan::Noise {
            level,
            seed: match seed {
                Some(s) => s.node.wrapping_add(i as u64),
                None => *n,
            },
        }
    }

    /// The rules of [`binding::connection`] at the spans they concern: both wrong ends are
    /// reported, and the types only when the ends are right. Returns the connection's type.
    pub(super) fn check_direction(
        &self,
        f: usize,
        from: &ast::VarPath,
        to: &ast::VarPath,
        a: &Var,
        b: &Var,
    ) -> R<BaseType> {
        let mut errs = Vec::new();
        // `connect input -> output`: one error, with the fix, instead of two.
        let swapped = a.sv.causality() == Causality::Input && b.sv.causality() == Causality::Output;
        if let Err(e) = binding::connection_source(&a.vref, &a.sv) {
            let mut d = self.err(f, from.span, e.to_string());
            if swapped {
                d = d.with_hint("the sides are swapped: write `connect output -> input`");
            }
            errs.push(d);
        }
        if !swapped {
            if let Err(e) = binding::driven_input(&b.vref, &b.sv, Driver::Connection) {
                errs.push(self.err(f, to.span, e.to_string()));
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }
        binding::connection_types(&a.vref, &a.sv, &b.vref, &b.sv)
            .map_err(|e| vec![self.err(f, from.span.start_to(to.span), e.to_string())])
    }

    pub(super) fn pattern_pairs(
        &self,
        f: usize,
        from: &ast::VarPath,
        to: &ast::VarPath,
    ) -> R<Vec<(Var, Var)>> {
        let ia = self.instance(f, &from.instance);
        let ib = self.instance(f, &to.instance);
        let (ia, ib) = match (ia, ib) {
            (Ok(a), Ok(b)) => (a, b),
            (a, b) => {
                let mut e = a.err().unwrap_or_default();
                e.extend(b.err().unwrap_or_default());
                return Err(e);
            }
        };
        let (Some(ma), Some(mb)) = (&self.instances[ia].md, &self.instances[ib].md) else {
            return Err(vec![]);
        };
        let mut pairs = Vec::new();
        let mut missing = Vec::new();
        for sv in ma
            .variables()
            .iter()
            .filter(|v| v.causality() == Causality::Output)
        {
            let Some(cap) = star_capture(&from.variable.node, &sv.name) else {
                continue;
            };
            let partner = to.variable.node.replacen('*', cap, 1);
            match mb.variable(&partner) {
                Some(tv) => pairs.push((
                    Var {
                        vref: plan::VarRef {
                            instance: from.instance.node.clone(),
                            variable: sv.name.clone(),
                        },
                        sv: sv.clone(),
                        inst: ia,
                    },
                    Var {
                        vref: plan::VarRef {
                            instance: to.instance.node.clone(),
                            variable: partner,
                        },
                        sv: tv.clone(),
                        inst: ib,
                    },
                )),
                None => missing.push(format!(
                    "`{}.{}` (for `{}.{}`)",
                    to.instance.node,
                    shown(&partner),
                    from.instance.node,
                    shown(&sv.name)
                )),
            }
        }
        if !missing.is_empty() {
            return Err(vec![self
                .err(
                    f,
                    to.variable.span,
                    format!("the pattern matches no variable {}", missing.join(", ")),
                )
                .with_hint(
                    "the `*` part must match pairwise: every matched output needs its partner",
                )]);
        }
        if pairs.is_empty() {
            return Err(vec![self
                .err(
                    f,
                    from.variable.span,
                    format!(
                        "no output of `{}` matches `{}`",
                        from.instance.node,
                        truncate(&crate::fmt::variable(&from.variable.node, true), 60)
                    ),
                )
                .with_hint(format!(
                    "its outputs: {}",
                    var_list(ma, |v| v.causality() == Causality::Output)
                ))]);
        }
        Ok(pairs)
    }

    /// Inputs driven twice (two connections, or a connection and a `=` stimulus) are errors, and
    /// so are events on a driven input (the runner refuses both).
    pub(super) fn conflicts(&self, low: &Lowered) -> Errs {
        let mut errs = Vec::new();
        let mut driven: BTreeMap<&plan::VarRef, (usize, Span, Driver)> = BTreeMap::new();
        // "t.dipc:3": where the first driver of an input is written.
        let place = |f: usize, s: Span| {
            let (l, _) = self.files[f].line_col(s.start);
            format!("{}:{l}", self.files[f].name)
        };
        let previous =
            |d: Option<&(usize, Span, Driver)>| d.map(|&(f, s, w)| (w, Some(place(f, s))));
        let drivers = low
            .connections
            .iter()
            .map(|(c, f, s)| (&c.to, *f, *s, Driver::Connection))
            .chain(
                low.stimuli
                    .iter()
                    .filter(|(s, ..)| s.mode == plan::StimulusMode::Set)
                    .map(|(st, f, s)| (&st.target, *f, *s, Driver::Stimulus)),
            );
        for (target, f, span, by) in drivers {
            match binding::one_driver(target, by, previous(driven.get(target))) {
                Ok(()) => {
                    driven.insert(target, (f, span, by));
                }
                Err(e) => errs.push(self.err(f, span, e.to_string()).with_hint(
                    if by == Driver::Stimulus {
                        "an input has one driver; write `stimulus ... += signal` to add to it"
                    } else {
                        "an input takes one connection; check which patterns match it"
                    },
                )),
            }
        }
        // A noise source is keyed by its target (docs/stimuli.md); `Plan::check` refuses two
        // noise stimuli on one input, so say so here, at the second one.
        let mut noisy: BTreeMap<&plan::VarRef, (usize, Span)> = BTreeMap::new();
        for (st, f, span) in &low.stimuli {
            if !matches!(st.signal, plan::Signal::Noise(_)) {
                continue;
            }
            if let Some(&(pf, ps)) = noisy.get(&st.target) {
                errs.push(
                    self.err(
                        *f,
                        *span,
                        format!(
                            "`{}` already has the noise stimulus at {}",
                            st.target,
                            place(pf, ps)
                        ),
                    )
                    .with_hint(
                        "use one noise with std = sqrt(std1² + std2²): the sum of independent \
                         Gaussian noises",
                    ),
                );
            } else {
                noisy.insert(&st.target, (*f, *span));
            }
        }
        for (e, f, span) in &low.events {
            let prev = previous(driven.get(&e.target));
            if let Err(b) = binding::one_driver(&e.target, Driver::Event, prev) {
                errs.push(self.err(*f, *span, b.to_string()).with_hint(
                    "events change the held value of an input that no connection or `=` \
                     stimulus drives; add to a driven input with `stimulus ... += SIGNAL`",
                ));
            }
        }
        errs
    }
}
