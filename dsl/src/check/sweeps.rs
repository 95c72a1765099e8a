//! Sweeps: sweep axes (ranges and lists) and the expansion of variants × sweep points × seeds
//! into named runs.

use super::{assign, fmt_num, tidy, Axis, Checker, Lowered, MAX_RUNS, R};
use crate::ast::{self, Value};
use crate::diag::Diagnostic;
use crate::units;
use dipc_plan as plan;
use dipc_plan::binding::type_phrase;
use fmi2_md::BaseType;
use std::collections::{BTreeMap, BTreeSet};

fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=,+#-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl Checker<'_, '_> {
    pub(super) fn axis(&self, f: usize, a: &ast::SweepAxis) -> R<Axis> {
        let v = self.var(f, &a.target)?;
        self.check_settable(f, &a.target, &v)?;
        let mut values = Vec::new();
        match &a.values {
            ast::SweepValues::Range { from, to, step } => {
                let integer = match v.sv.base_type() {
                    Some(BaseType::Real) => false,
                    Some(BaseType::Integer) => true,
                    _ => {
                        return Err(vec![self
                            .err(
                                f,
                                a.target.span,
                                format!(
                                    "a range sweeps numbers; `{}` is {}",
                                    v.vref,
                                    type_phrase(&v.sv)
                                ),
                            )
                            .with_hint("sweep it over a list: `in [A, B]`")])
                    }
                };
                let t = self.target_of(&v);
                let (x0, x1, dx) = (
                    self.number(f, from, &t)?,
                    self.number(f, to, &t)?,
                    self.number(f, step, &t)?,
                );
                if !(dx > 0.0) || x1 < x0 {
                    return Err(vec![self.err(
                        f,
                        from.span.start_to(step.span),
                        "a range needs from <= to and step > 0",
                    )]);
                }
                let n = ((x1 - x0) / dx + 1e-9).floor() + 1.0;
                if n > MAX_RUNS as f64 {
                    return Err(vec![self.err(
                        f,
                        step.span,
                        format!("the range has more than {MAX_RUNS} points"),
                    )]);
                }
                let shown_in = from
                    .unit
                    .as_ref()
                    .and_then(|u| units::lookup(&u.node))
                    .filter(|_| !integer);
                for k in 0..n as usize {
                    let x = tidy(x0 + k as f64 * dx);
                    if let Some(u) = shown_in {
                        // In the script's own unit when the step has it too: `-60 deg .. step
                        // 3 deg` labels `-60deg`, not the degrees of the rounded radians.
                        let same = step.unit.as_ref().map(|s| &s.node)
                            == from.unit.as_ref().map(|s| &s.node);
                        let in_unit = if same {
                            from.expr.eval() + k as f64 * step.expr.eval()
                        } else {
                            (x * t.factor + t.offset) / u.factor
                        };
                        let shown = format!("{}{}", fmt_num(tidy(in_unit)), u.name);
                        values.push((plan::Value::Real(x), shown));
                        continue;
                    }
                    if integer {
                        if x.fract() != 0.0 || x.abs() > i32::MAX as f64 {
                            return Err(vec![self.err(
                                f,
                                from.span,
                                format!(
                                    "`{}` is an Integer; the range gives {}",
                                    v.vref,
                                    fmt_num(x)
                                ),
                            )]);
                        }
                        values.push((plan::Value::Integer(x as i32), fmt_num(x)));
                    } else {
                        values.push((plan::Value::Real(x), fmt_num(x)));
                    }
                }
            }
            ast::SweepValues::Tuples(list) => {
                let at = list.first().map_or(a.target.span, |t| t.span);
                return Err(vec![self
                    .err(f, at, "a list of tuples sweeps a tied axis")
                    .with_hint(format!(
                        "name the variables that move together: `({}, ...) in [...]`",
                        v.vref
                    ))]);
            }
            ast::SweepValues::List(list) => {
                let mut errs = Vec::new();
                for item in list {
                    match self.value_for(f, &v, item) {
                        Ok(val) => {
                            let shown = match (&val, item) {
                                (_, Value::Enum(id)) => id.node.clone(),
                                (plan::Value::Real(x), Value::Quantity(q)) if q.unit.is_some() => {
                                    let t = self.target_of(&v);
                                    let u = q.unit.as_ref().and_then(|u| units::lookup(&u.node));
                                    match u {
                                        Some(u) => format!(
                                            "{}{}",
                                            fmt_num(tidy((x * t.factor + t.offset) / u.factor)),
                                            u.name
                                        ),
                                        None => fmt_num(*x),
                                    }
                                }
                                (plan::Value::Real(x), _) => fmt_num(*x),
                                (plan::Value::Integer(i), _) => i.to_string(),
                                (plan::Value::Boolean(b), _) => b.to_string(),
                                (plan::Value::String(s), _) => s.clone(),
                            };
                            values.push((val, shown));
                        }
                        Err(e) => errs.extend(e),
                    }
                }
                if !errs.is_empty() {
                    return Err(errs);
                }
            }
        }
        Ok(Axis {
            group: 0,
            key: v.vref.to_string(),
            short: v.vref.variable.clone(),
            values,
            target: v.vref,
        })
    }

    /// One `sweep` axis as the axes of its variables, all in `group`: one for a plain axis, one
    /// per variable of a tied axis `(a, b) in ...`, whose values are the tuples' columns (a list
    /// of tuples) or the same range for each variable.
    pub(super) fn tied_axis(&self, f: usize, a: &ast::SweepAxis, group: usize) -> R<Vec<Axis>> {
        let in_group = |mut ax: Axis| {
            ax.group = group;
            ax
        };
        if a.tied.is_empty() {
            // `[(1 + 2) deg]` parses as one-value tuples: a parenthesized list value.
            if let ast::SweepValues::Tuples(ts) = &a.values {
                if ts.iter().all(|t| t.node.len() == 1) {
                    let one = ast::SweepAxis {
                        target: a.target.clone(),
                        tied: Vec::new(),
                        values: ast::SweepValues::List(
                            ts.iter().map(|t| t.node[0].clone()).collect(),
                        ),
                    };
                    return self.axis(f, &one).map(|ax| vec![in_group(ax)]);
                }
            }
            return self.axis(f, a).map(|ax| vec![in_group(ax)]);
        }
        let vars: Vec<&ast::VarPath> = std::iter::once(&a.target).chain(&a.tied).collect();
        let column = |j: usize| -> R<ast::SweepValues> {
            match &a.values {
                ast::SweepValues::Range { .. } => Ok(a.values.clone()),
                ast::SweepValues::Tuples(ts) => {
                    let mut errs = Vec::new();
                    let mut col = Vec::new();
                    for t in ts {
                        match t.node.get(j) {
                            Some(x) if t.node.len() == vars.len() => col.push(x.clone()),
                            _ => errs.push(self.err(
                                f,
                                t.span,
                                format!(
                                    "this tuple has {} values; the axis ties {} variables",
                                    t.node.len(),
                                    vars.len()
                                ),
                            )),
                        }
                    }
                    if errs.is_empty() {
                        Ok(ast::SweepValues::List(col))
                    } else {
                        Err(errs)
                    }
                }
                ast::SweepValues::List(l) => {
                    let at = l.first().map_or(a.target.span, |x| x.span());
                    Err(vec![self
                        .err(f, at, "a tied axis takes a list of tuples or a range")
                        .with_hint(
                            "write `[(a1, b1), (a2, b2)]`, one tuple per point, or `A .. B step S`",
                        )])
                }
            }
        };
        let mut out: Vec<Axis> = Vec::new();
        for (j, vp) in vars.iter().enumerate() {
            let one = ast::SweepAxis {
                target: (*vp).clone(),
                tied: Vec::new(),
                values: column(j)?,
            };
            let ax = self.axis(f, &one)?;
            if let Some(first) = out.first() {
                if first.values.len() != ax.values.len() {
                    return Err(vec![self.err(
                        f,
                        vp.span,
                        format!(
                            "`{}` gets {} points from the range but `{}` gets {}",
                            ax.target,
                            ax.values.len(),
                            first.target,
                            first.values.len()
                        ),
                    )]);
                }
            }
            out.push(in_group(ax));
        }
        Ok(out)
    }

    /// Variants × sweep grid × seeds → runs.
    pub(super) fn expand(&mut self, low: &mut Lowered) -> Option<Vec<plan::Run>> {
        let n_var = low.variants.len().max(1);
        // One factor per group: the first axis of each (a tied group's axes have equal lengths).
        let factors: Vec<&Axis> = low
            .axes
            .iter()
            .enumerate()
            .filter(|(i, a)| *i == 0 || low.axes[i - 1].group != a.group)
            .map(|(_, a)| a)
            .collect();
        let n_pts: usize = factors
            .iter()
            .map(|a| a.values.len())
            .try_fold(1usize, |acc, n| acc.checked_mul(n))
            .unwrap_or(usize::MAX);
        let n_seed = low.seeds.map(|(a, b)| (b - a + 1) as usize).unwrap_or(1);
        let total = n_var.saturating_mul(n_pts).saturating_mul(n_seed);
        if total > MAX_RUNS {
            let file = self
                .files
                .first()
                .map(|f| f.name.clone())
                .unwrap_or_default();
            self.diags.push(Diagnostic::file_error(
                file,
                format!("{n_var} variants × {n_pts} sweep points × {n_seed} seeds = {total} runs, more than {MAX_RUNS}"),
            ));
            return None;
        }
        let ambiguous_short = |a: &Axis| low.axes.iter().filter(|b| b.short == a.short).count() > 1;
        let variants: Vec<Option<&(ast::Ident, usize, Vec<plan::Assignment>)>> =
            if low.variants.is_empty() {
                vec![None]
            } else {
                low.variants.iter().map(Some).collect()
            };
        let seeds: Vec<Option<u64>> = match low.seeds {
            Some((a, b)) => (a..=b).map(Some).collect(),
            None => vec![None],
        };
        let mut runs = Vec::with_capacity(total);
        let mut names = BTreeSet::new();
        for v in &variants {
            for p in 0..n_pts {
                // Mixed-radix index over the groups: the first axis varies slowest.
                let mut at_group = BTreeMap::new();
                let mut rem = p;
                for a in factors.iter().rev() {
                    at_group.insert(a.group, rem % a.values.len());
                    rem /= a.values.len();
                }
                let idx: Vec<usize> = low.axes.iter().map(|a| at_group[&a.group]).collect();
                for s in &seeds {
                    let mut labels = BTreeMap::new();
                    let mut overrides = Vec::new();
                    let mut parts = Vec::new();
                    if let Some((name, _, ov)) = v {
                        labels.insert("variant".to_string(), name.node.clone());
                        overrides.extend(ov.iter().cloned());
                        parts.push(name.node.clone());
                    }
                    let mut coords = Vec::new();
                    for (a, &i) in low.axes.iter().zip(&idx) {
                        let (val, shown) = &a.values[i];
                        labels.insert(a.key.clone(), shown.clone());
                        assign(
                            &mut overrides,
                            plan::Assignment {
                                target: a.target.clone(),
                                value: val.clone(),
                            },
                        );
                        let key = if ambiguous_short(a) { &a.key } else { &a.short };
                        coords.push(format!("{key}={shown}"));
                    }
                    if !coords.is_empty() {
                        parts.push(coords.join(","));
                    }
                    if let Some(k) = s {
                        labels.insert("seed".to_string(), k.to_string());
                        parts.push(format!("seed{k}"));
                    }
                    let base = if parts.is_empty() {
                        "main".to_string()
                    } else {
                        file_safe(&parts.join("#"))
                    };
                    let mut name = base.clone();
                    let mut k = 2;
                    while names.contains(&name) {
                        name = format!("{base}~{k}");
                        k += 1;
                    }
                    names.insert(name.clone());
                    runs.push(plan::Run {
                        name,
                        overrides,
                        seed_offset: s.unwrap_or(0),
                        labels,
                    });
                }
            }
        }
        Some(runs)
    }
}
