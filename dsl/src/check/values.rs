//! Values and units: converting a quantity to a variable's unit, typed values for
//! assignments, call arguments, integers and seeds, and what a `set` may target.

use super::{
    enum_items, enum_type_name, fmt_num, item_list, suggest, var_list, Args, Checker, Target, Var,
    R,
};
use crate::ast::{self, AssignOp, CallArg, Spanned, Value};
use crate::diag::truncate;
use crate::units::{self, Dim, DIMENSIONLESS};
use dipc_plan as plan;
use dipc_plan::binding::{self, type_phrase};
use fmi2_md::BaseType;
use std::collections::BTreeMap;

impl Checker<'_, '_> {
    /// The unit an event's value is read in: the input's, as a difference for `+=`.
    pub(super) fn event_value_target(&self, v: &Var, op: AssignOp) -> Target {
        let t = self.target_of(v);
        match op {
            AssignOp::Set => t,
            AssignOp::Add => t.delta(),
        }
    }

    pub(super) fn target_of(&self, v: &Var) -> Target {
        let md = self.md(v);
        match v.sv.unit(md) {
            None => Target {
                dim: None,
                factor: 1.0,
                offset: 0.0,
                label: format!("`{}` (no unit)", v.vref),
                unit: None,
            },
            Some(u) => match units::of_variable_unit(md, u) {
                Some((factor, offset, dim)) => Target {
                    dim: Some(dim),
                    factor,
                    offset,
                    label: format!("`{}` ({u})", v.vref),
                    unit: Some(u.to_string()),
                },
                None => Target {
                    dim: None,
                    factor: 1.0,
                    offset: 0.0,
                    label: format!("`{}` (unit `{u}`, unknown to the DSL)", v.vref),
                    unit: Some(u.to_string()),
                },
            },
        }
    }

    /// A quantity converted to the target's unit. A bare number is taken as already in it.
    pub(super) fn number(&self, file: usize, q: &ast::Quantity, t: &Target) -> R<f64> {
        let v = q.expr.eval();
        let out = match &q.unit {
            None => v,
            Some(u) => {
                let def = self.unit_for(file, u, t)?;
                match t.dim {
                    None => v * def.factor,
                    Some(_) => (v * def.factor - t.offset) / t.factor,
                }
            }
        };
        if !out.is_finite() {
            return Err(vec![self.err(
                file,
                q.span,
                format!("the value is not a finite number ({out})"),
            )]);
        }
        Ok(out)
    }

    /// The unit `u` written for a value of `t`: known, not `dB`, and of `t`'s dimension (or
    /// dimensionless, when `t` has no declared unit).
    pub(super) fn unit_for(
        &self,
        file: usize,
        u: &ast::Ident,
        t: &Target,
    ) -> R<&'static units::UnitDef> {
        let def = self.unit_needing(file, u, t.dim.or(Some(DIMENSIONLESS)))?;
        if def.name == "dB" {
            return Err(vec![self
                .err(file, u.span, "`dB` is only used for `snr`")
                .with_hint("write the value as a plain number")]);
        }
        match t.dim {
            None if def.dim == DIMENSIONLESS => Ok(def),
            None => Err(vec![self
                .err(file, u.span, format!("{} has no declared unit", t.label))
                .with_hint(format!("write the number without `{}`", u.node))]),
            Some(d) if d != def.dim => Err(vec![self.err(
                file,
                u.span,
                format!(
                    "`{}` is {}, but {} needs {}",
                    u.node,
                    units::describe(&def.dim),
                    t.label,
                    units::describe(&d)
                ),
            )]),
            Some(_) => Ok(def),
        }
    }

    /// The unit `u` (known) for a value that needs dimension `want`: an unknown unit gets a
    /// suggestion of that dimension when there is one (`kn` for a force: `kN`, not `km`).
    fn unit_needing(
        &self,
        file: usize,
        u: &ast::Ident,
        want: Option<Dim>,
    ) -> R<&'static units::UnitDef> {
        if let Some(def) = units::lookup(&u.node) {
            return Ok(def);
        }
        let d = self.err(
            file,
            u.span,
            format!("unknown unit `{}`", truncate(&u.node, 40)),
        );
        Err(vec![match unit_suggestion(&u.node, want) {
            Some(name) => d.with_hint(format!("did you mean `{name}`?")),
            None => d.with_hint(format!(
                "known units: {}",
                units::UNITS
                    .iter()
                    .map(|u| u.name)
                    .collect::<Vec<_>>()
                    .join(" ")
            )),
        }])
    }

    pub(super) fn integer(&self, file: usize, q: &ast::Quantity, what: &str) -> R<i64> {
        if let Some(u) = &q.unit {
            return Err(vec![self.err(
                file,
                u.span,
                format!("{what} is a plain integer: write it without `{}`", u.node),
            )]);
        }
        let v = q.expr.eval();
        if v.fract() != 0.0 || !v.is_finite() || v.abs() > 9.0e15 {
            return Err(vec![self.err(
                file,
                q.span,
                format!("{what} must be an integer, got {}", fmt_num(v)),
            )]);
        }
        Ok(v as i64)
    }

    pub(super) fn value_for(&self, file: usize, v: &Var, val: &Value) -> R<plan::Value> {
        let wrong = |expected: &str| {
            Err(vec![self.err(
                file,
                val.span(),
                format!(
                    "`{}` is {}: expected {expected}",
                    v.vref,
                    type_phrase(&v.sv)
                ),
            )])
        };
        match (v.sv.base_type(), val) {
            (Some(BaseType::Real), Value::Quantity(q)) => Ok(plan::Value::Real(self.number(
                file,
                q,
                &self.target_of(v),
            )?)),
            (Some(BaseType::Real), _) => wrong("a number, optionally with a unit"),
            (Some(BaseType::Integer), Value::Quantity(q)) => {
                let i = self.integer(file, q, &format!("`{}`", v.vref))?;
                i32::try_from(i).map(plan::Value::Integer).map_err(|_| {
                    vec![self.err(file, q.span, format!("{i} does not fit an FMI Integer"))]
                })
            }
            (Some(BaseType::Integer), _) => wrong("an integer"),
            (Some(BaseType::Boolean), Value::Bool(b)) => Ok(plan::Value::Boolean(b.node)),
            (Some(BaseType::Boolean), _) => wrong("`true` or `false`"),
            (Some(BaseType::String), Value::Str(s)) => Ok(plan::Value::String(s.node.clone())),
            (Some(BaseType::String), _) => wrong("a quoted string"),
            // An item by name: a bare word, or a string for names that are not words
            // (an item such as `"Option 1"`).
            (Some(BaseType::Enumeration), Value::Enum(_) | Value::Str(_)) => {
                let id = match val {
                    Value::Enum(id) => id.clone(),
                    Value::Str(s) => s.clone(),
                    _ => unreachable!("matched above"),
                };
                let items = enum_items(self.md(v), &v.sv);
                match items.iter().find(|i| i.name == id.node) {
                    Some(i) => Ok(plan::Value::Integer(i.value)),
                    None => {
                        let d = self.err(
                            file,
                            id.span,
                            format!(
                                "`{}` is not an item of `{}`",
                                truncate(&id.node, 40),
                                enum_type_name(&v.sv)
                            ),
                        );
                        let names = items.iter().map(|i| i.name.as_str());
                        Err(vec![suggest(d, &id.node, names, || {
                            format!("the items are: {}", item_list(&items))
                        })])
                    }
                }
            }
            (Some(BaseType::Enumeration), _) => {
                let items = enum_items(self.md(v), &v.sv);
                Err(vec![self
                    .err(
                        file,
                        val.span(),
                        format!(
                            "`{}` is an enumeration `{}`: expected one of its items",
                            v.vref,
                            enum_type_name(&v.sv)
                        ),
                    )
                    .with_hint(format!("the items are: {}", item_list(&items)))])
            }
            (None, _) => Err(vec![self.err(
                file,
                val.span(),
                binding::BindingError::Untyped {
                    var: v.vref.clone(),
                }
                .to_string(),
            )]),
        }
    }

    /// What `set`, variants and sweeps may target: [`binding::settable`], with a hint.
    pub(super) fn check_settable(&self, file: usize, vp: &ast::VarPath, v: &Var) -> R<()> {
        let Err(e) = binding::settable(&v.vref, &v.sv) else {
            return Ok(());
        };
        let start = format!("{}_start", v.sv.name);
        let md = self.md(v);
        let hint = if md.variable(&start).is_some() {
            format!(
                "to choose its initial value, set `{}.{start}`",
                v.vref.instance
            )
        } else {
            format!(
                "only parameters, inputs and variables with an exact or approximate start can be \
                 set; settable variables of `{}`: {}",
                v.vref.instance,
                var_list(md, binding::is_settable)
            )
        };
        Err(vec![self.err(file, vp.span, e.to_string()).with_hint(hint)])
    }

    pub(super) fn args<'q>(
        &self,
        file: usize,
        call: &'q ast::Call,
        allowed: &[&str],
    ) -> R<Args<'q>> {
        let mut errs = Vec::new();
        let mut named = BTreeMap::new();
        let mut words = BTreeMap::new();
        let mut vars = Vec::new();
        let mut texts = Vec::new();
        // Only a table stimulus takes strings and words; every other call takes numbers.
        let words_ok = call.name.node == "table";
        for a in &call.args {
            let word_span = match a {
                CallArg::Word { value, .. } => Some(value.span()),
                CallArg::Str(s) => Some(s.span),
                _ => None,
            };
            if let (Some(span), false) = (word_span, words_ok) {
                errs.push(self.err(
                    file,
                    span,
                    format!(
                        "`{}` takes numbers: its arguments are `name value` with a number",
                        call.name.node
                    ),
                ));
                continue;
            }
            let key = match a {
                CallArg::Named { key, .. } | CallArg::Word { key, .. } => key,
                CallArg::Var(v) => {
                    vars.push(v);
                    continue;
                }
                CallArg::Str(s) => {
                    texts.push(s);
                    continue;
                }
            };
            if !allowed.contains(&key.node.as_str()) {
                let d = self.err(
                    file,
                    key.span,
                    format!(
                        "`{}` takes no argument `{}`",
                        call.name.node,
                        truncate(&key.node, 40)
                    ),
                );
                errs.push(suggest(d, &key.node, allowed.iter().copied(), || {
                    format!("its arguments: {}", allowed.join(", "))
                }));
                continue;
            }
            let twice = match a {
                CallArg::Named { value, .. } => named.insert(key.node.as_str(), value).is_some(),
                CallArg::Word { value, .. } => words.insert(key.node.as_str(), value).is_some(),
                _ => false,
            };
            let k = key.node.as_str();
            if twice || (named.contains_key(k) && words.contains_key(k)) {
                errs.push(self.err(
                    file,
                    key.span,
                    format!("argument `{}` is given twice", key.node),
                ));
            }
        }
        if errs.is_empty() {
            Ok(Args {
                named,
                words,
                vars,
                texts,
            })
        } else {
            Err(errs)
        }
    }

    pub(super) fn required<'q>(
        &self,
        file: usize,
        call: &ast::Call,
        a: &Args<'q>,
        key: &str,
    ) -> R<&'q ast::Quantity> {
        a.named.get(key).copied().ok_or_else(|| {
            vec![self
                .err(
                    file,
                    call.span,
                    format!("`{}` needs `{key}`", call.name.node),
                )
                .with_hint(format!("add `{key} <value>` inside the parentheses"))]
        })
    }

    pub(super) fn no_vars(&self, file: usize, call: &ast::Call, a: &Args<'_>) -> R<()> {
        match a.vars.first() {
            Some(v) => Err(vec![self.err(
                file,
                v.span,
                format!(
                    "`{}` takes named arguments only (`name value`)",
                    call.name.node
                ),
            )]),
            None => Ok(()),
        }
    }

    /// A literal unsigned integer; the parser saturates those beyond `u64::MAX`, so the source
    /// text decides whether it fit.
    pub(super) fn uint(&self, file: usize, n: &Spanned<u64>, what: &str) -> R<u64> {
        let text = &self.files[file].text[n.span.start..n.span.end];
        match text.parse::<u64>() {
            Ok(v) => Ok(v),
            Err(_) => Err(vec![self.err(
                file,
                n.span,
                format!(
                    "{what} {} does not fit 64 bits (at most {})",
                    truncate(text, 40),
                    u64::MAX
                ),
            )]),
        }
    }

    pub(super) fn seed(&self, file: usize, q: &ast::Quantity) -> R<u64> {
        let i = self.integer(file, q, "a seed")?;
        u64::try_from(i).map_err(|_| vec![self.err(file, q.span, "a seed is not negative")])
    }
}

/// The unit meant by an unknown `name`: one that differs only in letter case (`kn` → `kN`), else
/// the nearest name (`did_you_mean`); among the units of dimension `want` first, when it is known.
fn unit_suggestion(name: &str, want: Option<Dim>) -> Option<&'static str> {
    let of_dim: Vec<&'static str> = units::UNITS
        .iter()
        .filter(|u| want.is_none_or(|d| u.dim == d))
        .map(|u| u.name)
        .collect();
    let all: Vec<&'static str> = units::UNITS.iter().map(|u| u.name).collect();
    [of_dim, all].into_iter().find_map(|names| {
        let same_letters = names.iter().find(|n| n.eq_ignore_ascii_case(name)).copied();
        same_letters.or_else(|| crate::diag::did_you_mean(name, names.iter().copied()))
    })
}

#[cfg(test)]
mod unit_suggestion_tests {
    use super::*;

    #[test]
    fn an_unknown_unit_is_matched_in_the_dimension_the_value_needs() {
        let force = units::lookup("N").unwrap().dim;
        let length = units::lookup("m").unwrap().dim;
        // Today's suggestion for `kn` was `km` (one edit away, like `kN`).
        assert_eq!(unit_suggestion("kn", Some(force)), Some("kN"));
        assert_eq!(unit_suggestion("kn", None), Some("kN"), "letter case first");
        assert_eq!(unit_suggestion("kmx", Some(length)), Some("km"));
        // Nothing of the dimension is near: the nearest of all units.
        assert_eq!(unit_suggestion("degr", Some(force)), Some("deg"));
    }
}
