//! Metrics and expectations: metric calls with their windows and bands, and `expect` lines
//! resolved against the metrics and variants.

use super::{suggest, Checker, Lowered, Target, Var, R};
use crate::ast;
use crate::diag::truncate;
use dipc_plan as plan;
use dipc_plan::binding;
use std::collections::BTreeMap;

impl Checker<'_, '_> {
    /// A metric's signal: [`binding::metric_signal`].
    pub(super) fn real_signal(&self, file: usize, vp: &ast::VarPath, v: &Var) -> R<()> {
        binding::metric_signal(&v.vref, &v.sv)
            .map_err(|e| vec![self.err(file, vp.span, e.to_string())])
    }

    pub(super) fn metric(
        &self,
        f: usize,
        name: String,
        call: &ast::Call,
        sim: Option<&plan::Simulation>,
    ) -> R<(plan::Metric, Target)> {
        const KINDS: [&str; 9] = [
            "settling_time",
            "overshoot",
            "steady_state_error",
            "rmse",
            "max_abs",
            "final",
            "recovered",
            "first_exceed",
            "first_enter",
        ];
        let kind_name = call.name.node.as_str();
        if kind_name == "recovered" {
            return self.recovered_metric(f, name, call, sim);
        }
        let allowed: &[&str] = match kind_name {
            "first_exceed" | "first_enter" => &["level", "from", "to", "reference"],
            "settling_time" => &["band", "from", "to", "reference"],
            "steady_state_error" => &["tail", "from", "to", "reference"],
            "overshoot" | "rmse" => &["from", "to", "reference"],
            "max_abs" | "final" => &["from", "to"],
            other => {
                return Err(vec![self.unknown_name(
                    f,
                    call.name.span,
                    "metric",
                    other,
                    &KINDS,
                )]);
            }
        };
        let a = self.args(f, call, allowed)?;
        let [vp] = a.vars[..] else {
            return Err(vec![self
                .err(
                    f,
                    call.span,
                    format!("`{kind_name}` needs exactly one signal"),
                )
                .with_hint(format!("e.g. `{kind_name}(plant.theta1)`"))]);
        };
        let v = self.var(f, vp)?;
        self.real_signal(f, vp, &v)?;
        let t = self.target_of(&v);
        let time = Target::time();
        let window = self.metric_window(f, call, &a.named, sim)?;
        let reference = a
            .named
            .get("reference")
            .map(|q| self.number(f, q, &t))
            .transpose()?
            .unwrap_or(0.0);
        let kind = match kind_name {
            "settling_time" => {
                let band = match a.named.get("band") {
                    Some(q) if q.unit.as_ref().is_some_and(|u| u.node == "%") => {
                        plan::Band::PercentOfPeak(q.expr.eval())
                    }
                    Some(q) => plan::Band::Absolute(self.number(f, q, &t)?),
                    None => plan::Band::PercentOfPeak(2.0),
                };
                let bad = match band {
                    plan::Band::PercentOfPeak(p) => !(p > 0.0 && p <= 100.0),
                    plan::Band::Absolute(b) => !(b > 0.0 && b.is_finite()),
                };
                if bad {
                    return Err(vec![self.err(
                        f,
                        call.span,
                        "the settling band must be > 0 (and at most 100 %)",
                    )]);
                }
                plan::MetricKind::SettlingTime { band }
            }
            "steady_state_error" => {
                let q = self.required(f, call, &a, "tail")?;
                let tail = self.number(f, q, &time)?;
                if !(tail > 0.0) {
                    return Err(vec![self.err(f, q.span, "the tail must be > 0")]);
                }
                plan::MetricKind::SteadyStateError { tail }
            }
            "overshoot" => plan::MetricKind::Overshoot,
            "rmse" => plan::MetricKind::Rmse,
            "max_abs" => plan::MetricKind::MaxAbs,
            "first_exceed" | "first_enter" => {
                let q = self.required(f, call, &a, "level")?;
                let level = self.number(f, q, &t.delta())?;
                if !(level > 0.0 && level.is_finite()) {
                    return Err(vec![self.err(f, q.span, "the level must be > 0")]);
                }
                let direction = if kind_name == "first_exceed" {
                    plan::CrossingDirection::Exceeds
                } else {
                    plan::CrossingDirection::Enters
                };
                plan::MetricKind::FirstCrossing { level, direction }
            }
            _ => plan::MetricKind::Final,
        };
        let value_target = if matches!(kind_name, "settling_time" | "first_exceed" | "first_enter")
        {
            time
        } else {
            t
        };
        Ok((
            plan::Metric {
                name,
                signal: v.vref,
                kind,
                reference,
                window,
            },
            value_target,
        ))
    }

    /// The optional `from`/`to` window of a metric call, checked against the run.
    fn metric_window(
        &self,
        f: usize,
        call: &ast::Call,
        named: &BTreeMap<&str, &ast::Quantity>,
        sim: Option<&plan::Simulation>,
    ) -> R<Option<plan::Window>> {
        let time = Target::time();
        let from = named
            .get("from")
            .map(|q| self.number(f, q, &time))
            .transpose()?;
        let to = named
            .get("to")
            .map(|q| self.number(f, q, &time))
            .transpose()?;
        Ok(if from.is_some() || to.is_some() {
            let w = plan::Window {
                from: from.unwrap_or(sim.map_or(f64::NEG_INFINITY, |s| s.start)),
                to: to.unwrap_or(sim.map_or(f64::INFINITY, |s| s.stop)),
            };
            if !(w.to > w.from) {
                return Err(vec![self.err(
                    f,
                    call.span,
                    "the metric window ends before it starts",
                )]);
            }
            if let Some(msg) = sim.and_then(|s| s.check_window(&w).err()) {
                // Point at the edge that is out (the `to` when both are, or when neither is alone).
                let edge = |k: &str| named.get(k).map(|q| q.span);
                let at = match sim {
                    Some(s) if w.from < s.start - plan::WINDOW_TOLERANCE => edge("from"),
                    _ => edge("to").or(edge("from")),
                }
                .unwrap_or(call.span);
                return Err(vec![self.err(f, at, format!("the metric {msg}")).with_hint(
                    "a metric window lies inside the simulated time and holds a communication point",
                )]);
            }
            Some(w)
        } else {
            None
        })
    }

    /// `recovered(SIGNAL [limit L] [band B], SIGNAL ..., tail T [, from T0] [, to T1])`: `limit`
    /// and `band` apply to the signal they follow; an angle defaults to limit 90 deg and band
    /// 1 deg, a length to no limit and band 1 cm; `tail` is required.
    fn recovered_metric(
        &self,
        f: usize,
        name: String,
        call: &ast::Call,
        sim: Option<&plan::Simulation>,
    ) -> R<(plan::Metric, Target)> {
        const ARGS: [&str; 5] = ["limit", "band", "tail", "from", "to"];
        let mut errs = Vec::new();
        let mut global: BTreeMap<&str, &ast::Quantity> = BTreeMap::new();
        // (signal, its limit, its band)
        let mut groups: Vec<(&ast::VarPath, BTreeMap<&str, &ast::Quantity>)> = Vec::new();
        for arg in &call.args {
            match arg {
                ast::CallArg::Var(v) => groups.push((v, BTreeMap::new())),
                ast::CallArg::Word { value, .. } => {
                    errs.push(self.err(
                        f,
                        value.span(),
                        "`recovered` takes signals and `name value` arguments with a quantity",
                    ));
                }
                ast::CallArg::Str(s) => {
                    errs.push(self.err(
                        f,
                        s.span,
                        "`recovered` takes signals and `name value` arguments with a quantity",
                    ));
                }
                ast::CallArg::Named { key, value } => {
                    let k = key.node.as_str();
                    let slot = match k {
                        "limit" | "band" => match groups.last_mut() {
                            Some(g) => &mut g.1,
                            None => {
                                errs.push(
                                    self.err(
                                        f,
                                        key.span,
                                        format!("`{k}` comes after the signal it bounds"),
                                    )
                                    .with_hint(
                                        "e.g. `recovered(plant.theta1 band 1 deg, tail 2 s)`",
                                    ),
                                );
                                continue;
                            }
                        },
                        "tail" | "from" | "to" => &mut global,
                        _ => {
                            let d = self.err(
                                f,
                                key.span,
                                format!("`recovered` takes no argument `{}`", truncate(k, 40)),
                            );
                            errs.push(suggest(d, k, ARGS.iter().copied(), || {
                                format!("its arguments: {}", ARGS.join(", "))
                            }));
                            continue;
                        }
                    };
                    if slot.insert(k, value).is_some() {
                        errs.push(self.err(f, key.span, format!("argument `{k}` is given twice")));
                    }
                }
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }
        if groups.is_empty() {
            return Err(vec![self
                .err(f, call.span, "`recovered` needs at least one signal")
                .with_hint(
                    "e.g. `recovered(plant.theta1, plant.theta2, tail 2 s)`",
                )]);
        }
        let Some(tail_q) = global.get("tail") else {
            return Err(vec![self
                .err(f, call.span, "`recovered` needs `tail`")
                .with_hint(
                    "add `tail <time>`: the final stretch that must lie inside the band",
                )]);
        };
        let tail = self.number(f, tail_q, &Target::time())?;
        if !(tail >= 0.0 && tail.is_finite()) {
            return Err(vec![self.err(f, tail_q.span, "the tail must be >= 0")]);
        }
        let window = self.metric_window(f, call, &global, sim)?;
        let mut bounds = Vec::new();
        for (vp, opts) in &groups {
            let v = self.var(f, vp)?;
            self.real_signal(f, vp, &v)?;
            let t = self.target_of(&v).delta();
            // Defaults by what the signal measures: an angle (rad) or a length (m).
            let si = |x: f64| (x - t.offset) / t.factor;
            let dim_of = |u: &str| crate::units::lookup(u).map(|u| u.dim);
            let (dlimit, dband) = if t.dim.is_some() && t.dim == dim_of("rad") {
                (
                    Some(si(std::f64::consts::FRAC_PI_2)),
                    Some(si(1f64.to_radians())),
                )
            } else if t.dim.is_some() && t.dim == dim_of("m") {
                (None, Some(si(0.01)))
            } else {
                (None, None)
            };
            let limit = match opts.get("limit") {
                Some(q) => Some(self.positive_number(f, q, &t, "limit")?),
                None => dlimit,
            };
            let band = match (opts.get("band"), dband) {
                (Some(q), _) => self.positive_number(f, q, &t, "band")?,
                (None, Some(b)) => b,
                (None, None) => {
                    return Err(vec![self
                        .err(
                            f,
                            vp.span,
                            format!("`{}` needs a `band` (no default for its unit)", v.vref),
                        )
                        .with_hint("write `band <value>` after the signal")])
                }
            };
            bounds.push((v.vref, limit, band));
        }
        let mut it = bounds.into_iter();
        let (signal, limit, band) = it.next().expect("at least one signal");
        let also = it
            .map(|(signal, limit, band)| plan::RecoveryBound {
                signal,
                limit,
                band,
            })
            .collect();
        Ok((
            plan::Metric {
                name,
                signal,
                kind: plan::MetricKind::Recovered {
                    limit,
                    band,
                    tail,
                    also,
                },
                reference: 0.0,
                window,
            },
            Target {
                dim: None,
                factor: 1.0,
                offset: 0.0,
                label: "a 0/1 verdict".into(),
                unit: None,
            },
        ))
    }

    fn positive_number(&self, f: usize, q: &ast::Quantity, t: &Target, what: &str) -> R<f64> {
        let x = self.number(f, q, t)?;
        if x > 0.0 && x.is_finite() {
            Ok(x)
        } else {
            Err(vec![self.err(f, q.span, format!("the {what} must be > 0"))])
        }
    }

    /// The bound of an `expect`, in the metric's SI unit; for `fraction(...)` a share of the runs
    /// from 0 to 1 (`0.9` or `90 %`).
    fn expected_bound(&self, e: &super::PendingExpect, t: &Target, is_share: bool) -> R<f64> {
        if !is_share {
            return self.number(e.file, &e.value, t);
        }
        let share = Target {
            dim: None,
            factor: 1.0,
            offset: 0.0,
            label: "a share of the runs".into(),
            unit: None,
        };
        let x = self.number(e.file, &e.value, &share)?;
        if (0.0..=1.0).contains(&x) {
            return Ok(x);
        }
        Err(vec![self
            .err(
                e.file,
                e.value.span,
                format!("a fraction of the runs is from 0 to 1, not {x}"),
            )
            .with_hint("write it as `0.9` or `90 %`")])
    }

    /// The expectations, their runs selected, and the unit each metric is printed in (the unit
    /// of the first `expect` on it that writes one, else the metric's own unit).
    #[allow(clippy::type_complexity)]
    pub(super) fn expectations(
        &mut self,
        low: &Lowered,
        runs: &[plan::Run],
    ) -> Option<(Vec<plan::Expectation>, BTreeMap<String, plan::DisplayUnit>)> {
        let mut out = Vec::new();
        let mut errs = Vec::new();
        let mut written: BTreeMap<String, plan::DisplayUnit> = BTreeMap::new();
        for e in &low.expects {
            let (aggregate, metric) = (e.aggregate, e.metric.as_str());
            let Some((m, t, ..)) = low.metrics.iter().find(|m| m.0.name == metric) else {
                if low.failed_metrics.contains(metric) {
                    // Its definition's error is reported; "unknown metric" would only repeat it.
                    continue;
                }
                let d = self.err(
                    e.file,
                    e.metric_span,
                    format!("unknown metric `{}`", truncate(metric, 40)),
                );
                let names = low.metrics.iter().map(|m| m.0.name.as_str());
                errs.push(suggest(d, metric, names, || {
                    "define it with `metric NAME = settling_time(plant.theta1)`, or write the \
                     metric inline"
                        .into()
                }));
                continue;
            };
            let is_share = aggregate == Some(plan::Aggregate::Fraction);
            let value = match self.expected_bound(e, t, is_share) {
                Ok(v) => v,
                Err(d) => {
                    errs.extend(d);
                    continue;
                }
            };
            // A share's `%` says nothing of the metric's own unit.
            if !is_share && e.value.unit.is_some() && !written.contains_key(&m.name) {
                if let Some(u) = self.display_unit(e.value.unit.as_ref(), t) {
                    written.insert(m.name.clone(), u);
                }
            }
            let names = match self.select_runs(e.file, &e.runs, low, runs) {
                Ok(n) => n,
                Err(d) => {
                    errs.extend(d);
                    continue;
                }
            };
            let text = self.files[e.file].text[e.span.start..e.span.end].to_string();
            out.push(plan::Expectation {
                metric: m.name.clone(),
                op: match e.op {
                    ast::CmpOp::Lt => plan::CompareOp::Lt,
                    ast::CmpOp::Le => plan::CompareOp::Le,
                    ast::CmpOp::Gt => plan::CompareOp::Gt,
                    ast::CmpOp::Ge => plan::CompareOp::Ge,
                },
                value,
                runs: names,
                text: text.split_whitespace().collect::<Vec<_>>().join(" "),
                aggregate,
            });
        }
        if !errs.is_empty() {
            self.report(errs);
            return None;
        }
        let mut units = BTreeMap::new();
        for (m, t, ..) in &low.metrics {
            let u = written
                .remove(&m.name)
                .or_else(|| self.display_unit(None, t));
            if let Some(u) = u {
                units.insert(m.name.clone(), u);
            }
        }
        Some((out, units))
    }
}
