//! Signals and connections: stimulus signals and noise levels, `connect` (patterns expanded
//! pairwise, units folded into gain and offset), `log` patterns, and the one-driver-per-input
//! conflicts between connections, stimuli and events.

use super::{var_list, Checker, Errs, Lowered, Target, Var, R};
use crate::ast::{self, ConnOption, Span, Spanned};
use crate::diag::truncate;
use crate::units::{self, DIMENSIONLESS};
use dipc_plan as plan;
use dipc_plan::binding::{self, BindingError, Driver};
use dipc_plan::pattern::{glob, is_glob};
use fmi2_md::{BaseType, Causality};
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
    pub(super) fn check_drivable(
        &self,
        file: usize,
        vp: &ast::VarPath,
        v: &Var,
        by: Driver,
    ) -> R<()> {
        binding::drivable(&v.vref, &v.sv, by).map_err(|e| {
            let d = self.err(file, vp.span, e.to_string());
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

    pub(super) fn signal(
        &self,
        file: usize,
        call: &ast::Call,
        t: &Target,
        noise_sources: &mut u64,
    ) -> R<plan::Signal> {
        const SIGNALS: [&str; 7] = [
            "constant", "step", "ramp", "sine", "pulse", "noise", "table",
        ];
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
            "table" => return self.table(file, call, t),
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

    /// `table("file.csv", column "F", interpolation linear|hold, unit "kN")`: the file relative
    /// to the script's directory, which must exist here; its contents are read and checked when
    /// a run is set up (`dipc check` does that too), with errors at the file's line and column.
    /// `unit` names the unit of the column's values when it is not the input's; the plan then
    /// carries the affine map to the input's unit, which the runner applies to each cell once.
    fn table(&self, file: usize, call: &ast::Call, t: &Target) -> R<plan::Signal> {
        let a = self.args(file, call, &["column", "interpolation", "unit"])?;
        self.no_vars(file, call, &a)?;
        let usage = "write e.g. `table(\"wind.csv\", column \"F\", interpolation linear)`";
        let Some(path) = a.texts.first() else {
            return Err(vec![self
                .err(
                    file,
                    call.span,
                    "`table` needs the CSV file as its first argument",
                )
                .with_hint(usage)]);
        };
        if let Some(extra) = a.texts.get(1) {
            return Err(vec![self
                .err(file, extra.span, "`table` reads one file")
                .with_hint(usage)]);
        }
        let column = match a.words.get("column") {
            Some(ast::Value::Str(s)) => s.node.clone(),
            Some(ast::Value::Enum(w)) => w.node.clone(),
            Some(other) => {
                return Err(vec![self
                    .err(file, other.span(), "`column` names a column of the table")
                    .with_hint(usage)])
            }
            None if a.named.contains_key("column") => {
                let q = a.named["column"];
                return Err(vec![self
                    .err(file, q.span, "`column` names a column: write it in quotes")
                    .with_hint(usage)]);
            }
            None => {
                return Err(vec![self
                    .err(file, call.span, "`table` needs `column`")
                    .with_hint(usage)])
            }
        };
        let interpolation = match a.words.get("interpolation") {
            None if !a.named.contains_key("interpolation") => plan::Interpolation::Linear,
            Some(ast::Value::Enum(w)) if w.node == "linear" => plan::Interpolation::Linear,
            Some(ast::Value::Enum(w)) if w.node == "hold" => plan::Interpolation::Hold,
            other => {
                let span = other.map_or(call.span, |v| v.span());
                let d = self.err(file, span, "`interpolation` is `linear` or `hold`");
                return Err(vec![d]);
            }
        };
        let unit = match a.words.get("unit") {
            None if !a.named.contains_key("unit") => None,
            Some(ast::Value::Str(u)) | Some(ast::Value::Enum(u)) => {
                let def = self.unit_for(file, u, t)?;
                let (scale, offset) = match t.dim {
                    None => (def.factor, 0.0),
                    // An input unit with an offset (degC-like): cell·f/F − o/F, as a number.
                    Some(_) if t.offset != 0.0 => (def.factor / t.factor, -t.offset / t.factor),
                    Some(_) => (def.factor / t.factor, 0.0),
                };
                Some(plan::TableUnit {
                    name: u.node.clone(),
                    scale,
                    offset,
                })
            }
            other => {
                let span = other
                    .map(|v| v.span())
                    .or(a.named.get("unit").map(|q| q.span))
                    .unwrap_or(call.span);
                let d = self.err(file, span, "`unit` names the unit of the column's values");
                return Err(vec![d.with_hint("write e.g. `unit kN` or `unit \"m/s\"`")]);
            }
        };
        let full = self.dirs[file].join(&path.node);
        if !full.is_file() {
            return Err(vec![self
                .err(
                    file,
                    path.span,
                    format!(
                        "no table file `{}` (looked at {})",
                        path.node,
                        full.display()
                    ),
                )
                .with_hint("the path is relative to the script's directory")]);
        }
        let full = std::fs::canonicalize(&full).unwrap_or(full);
        Ok(plan::Signal::Table {
            file: full.to_string_lossy().into_owned(),
            column,
            interpolation,
            unit,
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
        let found: Vec<plan::VarRef> = md
            .variables()
            .iter()
            .filter(|v| matches!(v.causality(), Causality::Input | Causality::Output))
            .filter(|v| binding::is_loggable(v))
            .filter(|v| glob(&p.variable.node, &v.name))
            .map(|v| plan::VarRef {
                instance: p.instance.node.clone(),
                variable: v.name.clone(),
            })
            .collect();
        if found.is_empty() {
            return Err(vec![self
                .err(
                    f,
                    p.variable.span,
                    format!(
                        "no input or output of `{}` matches `{}`",
                        p.instance.node,
                        truncate(&p.variable.node, 60)
                    ),
                )
                .with_hint(format!(
                    "its inputs and outputs: {}",
                    var_list(md, |v| matches!(
                        v.causality(),
                        Causality::Input | Causality::Output
                    ))
                ))]);
        }
        Ok(found)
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
                    to.instance.node, partner, from.instance.node, sv.name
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
                        truncate(&from.variable.node, 60)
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
