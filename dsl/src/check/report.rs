//! What the script says about showing its results: `plot` statements, the run selectors of
//! `for` clauses (variants, sweep coordinates, run names; shared with `expect`), and the unit
//! each metric is printed in (`dipc_plan::Presentation`).

use super::{suggest, Checker, Errs, Lowered, PendingPlot, Target, R};
use crate::ast;
use crate::diag::truncate;
use dipc_plan as plan;

impl Checker<'_, '_> {
    /// `plot "title" patterns… [for …]`: the signals now (patterns expanded over inputs and
    /// outputs, Strings left out), the runs once they are expanded ([`Checker::plots`]).
    pub(super) fn plot(
        &self,
        f: usize,
        title: &ast::Spanned<String>,
        signals: &[ast::VarPath],
        runs: &[ast::RunSel],
    ) -> R<PendingPlot> {
        if title.node.trim().is_empty() {
            return Err(vec![self
                .err(f, title.span, "a plot needs a title")
                .with_hint(
                    "e.g. `plot \"Cart and links\" plant.theta0, plant.theta1`",
                )]);
        }
        let mut out: Vec<(plan::PlotSignal, ast::Span)> = Vec::new();
        let mut errs = Vec::new();
        for p in signals {
            match self.log_pattern(f, p) {
                Ok(vs) => {
                    for v in vs {
                        let Some((unit, is_string)) = self.unit_of(&v) else {
                            continue;
                        };
                        if is_string {
                            if !p.variable.node.contains(['*', '?']) {
                                errs.push(self.err(
                                    f,
                                    p.span,
                                    format!("`{v}` is a String: it cannot be plotted"),
                                ));
                            }
                            continue;
                        }
                        if !out.iter().any(|(s, _)| s.signal == v) {
                            out.push((plan::PlotSignal { signal: v, unit }, p.span));
                        }
                    }
                }
                Err(e) => errs.extend(e),
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }
        Ok(PendingPlot {
            file: f,
            title: title.node.clone(),
            signals: out,
            runs: runs.to_vec(),
        })
    }

    /// The FMU unit of a resolved variable and whether it is a String; `None` if its instance
    /// has no description (already reported).
    fn unit_of(&self, v: &plan::VarRef) -> Option<(Option<String>, bool)> {
        let inst = self.instances.iter().find(|i| i.name == v.instance)?;
        let md = inst.md.as_ref()?;
        let sv = md.variables().iter().find(|s| s.name == v.variable)?;
        Some((
            sv.unit(md).map(str::to_string),
            sv.base_type() == Some(fmi2_md::BaseType::String),
        ))
    }

    /// The plots, their runs selected and their signals checked against what is logged.
    pub(super) fn plots(&mut self, low: &Lowered, runs: &[plan::Run]) -> Vec<plan::Plot> {
        let mut out = Vec::new();
        let mut errs = Vec::new();
        for p in &low.plots {
            for (s, span) in &p.signals {
                if let Some(hint) = self.not_logged(low.logging.as_ref(), &s.signal) {
                    errs.push(
                        self.err(p.file, *span, format!("`{}` is not logged", s.signal))
                            .with_hint(hint),
                    );
                }
            }
            match self.select_runs(p.file, &p.runs, low, runs) {
                Ok(names) => out.push(plan::Plot {
                    title: p.title.clone(),
                    signals: p.signals.iter().map(|s| s.0.clone()).collect(),
                    runs: names,
                }),
                Err(e) => errs.extend(e),
            }
        }
        self.report(errs);
        out
    }

    /// Why the runs would have no values of `signal` to draw, if they would not: `log none`
    /// writes nothing; the default logging (no `log` statement, or one without variables) takes
    /// every output; a `log` with variables takes those. (An unknown instance or FMU was
    /// reported already: nothing more is said.)
    fn not_logged(&self, logging: Option<&plan::Logging>, signal: &plan::VarRef) -> Option<String> {
        if logging.is_some_and(|l| l.output == plan::LogOutput::None) {
            return Some(
                "the experiment logs nothing (`log none`), so the report has nothing to draw: \
                 log the signal, or remove the plot"
                    .into(),
            );
        }
        match logging.map(|l| &l.variables).filter(|vs| !vs.is_empty()) {
            Some(vs) => (!vs.contains(signal)).then(|| {
                "the report draws logged signals: add it to the `log` statement".to_string()
            }),
            None => {
                let inst = self.instances.iter().find(|i| i.name == signal.instance)?;
                let sv = inst.md.as_ref()?.variable(&signal.variable)?;
                (sv.causality() != fmi2_md::Causality::Output).then(|| {
                    format!(
                        "without a `log` statement the runs log the outputs, and `{}` is not one: \
                         add a `log` line that names it",
                        signal
                    )
                })
            }
        }
    }

    /// The exact run names a `for` clause selects (empty clause: empty list = every run). A
    /// variant selects its runs, `key=value` the runs whose sweep label `key` (the variable
    /// name, or `instance.variable`) is `value` as written in the labels, a quoted name one run.
    /// Selectors of different kinds narrow each other (`for LQR, alpha1=9`: the LQR runs at
    /// α1 = 9); several of one kind add up.
    pub(super) fn select_runs(
        &self,
        f: usize,
        sels: &[ast::RunSel],
        low: &Lowered,
        runs: &[plan::Run],
    ) -> R<Vec<String>> {
        if sels.is_empty() {
            return Ok(vec![]);
        }
        let mut errs: Errs = Vec::new();
        let mut variants: Vec<&str> = Vec::new();
        let mut labels: Vec<(String, &str)> = Vec::new();
        let mut names: Vec<&str> = Vec::new();
        for s in sels {
            match s {
                ast::RunSel::Variant(r) => {
                    if low.variants.iter().any(|v| v.0.node == r.node) {
                        variants.push(&r.node);
                        continue;
                    }
                    let d = self.err(
                        f,
                        r.span,
                        format!("unknown variant `{}`", truncate(&r.node, 40)),
                    );
                    let known = low.variants.iter().map(|v| v.0.node.as_str());
                    errs.push(suggest(d, &r.node, known, || {
                        "`for` takes variants (`variant NAME { ... }`), sweep points \
                         (`alpha1=9`) or quoted run names"
                            .into()
                    }));
                }
                ast::RunSel::Label { key, value } => {
                    let Some(axis) = low
                        .axes
                        .iter()
                        .find(|a| a.key == key.node || a.short == key.node)
                    else {
                        let d = self.err(
                            f,
                            key.span,
                            format!("no sweep axis `{}`", truncate(&key.node, 40)),
                        );
                        let known = low.axes.iter().map(|a| a.short.as_str());
                        errs.push(suggest(d, &key.node, known, || {
                            "`key=value` selects the runs of a sweep point; this script sweeps \
                             nothing by that name"
                                .into()
                        }));
                        continue;
                    };
                    if !axis.values.iter().any(|(_, shown)| *shown == value.node) {
                        let shown: Vec<&str> =
                            axis.values.iter().map(|(_, s)| s.as_str()).collect();
                        errs.push(
                            self.err(
                                f,
                                value.span,
                                format!(
                                    "`{}` is not a point of the sweep of `{}`",
                                    truncate(&value.node, 40),
                                    axis.key
                                ),
                            )
                            .with_hint(format!(
                                "its points, as written in the run names: {}",
                                truncate(&shown.join(", "), 200)
                            )),
                        );
                        continue;
                    }
                    labels.push((axis.key.clone(), &value.node));
                }
                ast::RunSel::Name(n) => {
                    if runs.iter().any(|r| r.name == n.node) {
                        names.push(&n.node);
                        continue;
                    }
                    let d = self.err(
                        f,
                        n.span,
                        format!("unknown run `{}`", truncate(&n.node, 40)),
                    );
                    let known = runs.iter().map(|r| r.name.as_str());
                    errs.push(suggest(d, &n.node, known, || {
                        "`dipc plan EXP` lists the run names".into()
                    }));
                }
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }
        let selected: Vec<String> = runs
            .iter()
            .filter(|r| {
                let variant_ok = variants.is_empty()
                    || r.labels
                        .get("variant")
                        .is_some_and(|v| variants.contains(&v.as_str()));
                // Several points of one axis add up; different axes narrow.
                let labels_ok = labels.iter().all(|(k, _)| {
                    labels
                        .iter()
                        .filter(|(k2, _)| k2 == k)
                        .any(|(_, v)| r.labels.get(k).map(String::as_str) == Some(*v))
                });
                let name_ok = names.is_empty() || names.contains(&r.name.as_str());
                variant_ok && labels_ok && name_ok
            })
            .map(|r| r.name.clone())
            .collect();
        if selected.is_empty() {
            let span = sels[0].span().start_to(sels[sels.len() - 1].span());
            return Err(vec![self
                .err(f, span, "these selectors select no run together")
                .with_hint("`dipc plan EXP` lists the runs and their names")]);
        }
        Ok(selected)
    }

    /// The unit a value written with `written` (a unit name, or none) is shown in, for a metric
    /// whose values are in `t`'s unit: the written unit converted back, else `t`'s own unit.
    pub(super) fn display_unit(
        &self,
        written: Option<&ast::Ident>,
        t: &Target,
    ) -> Option<plan::DisplayUnit> {
        if let Some(def) = written.and_then(|u| crate::units::lookup(&u.node)) {
            // value_in_t = (x · def.factor − t.offset) / t.factor, so x = (v · t.factor + t.offset)
            // / def.factor; a variable without a unit takes only dimensionless units (factor).
            let (factor, offset) = if t.dim.is_some() {
                (t.factor, t.offset)
            } else {
                (1.0, 0.0)
            };
            return Some(plan::DisplayUnit {
                unit: def.name.to_string(),
                scale: factor / def.factor,
                shift: offset / def.factor,
            });
        }
        t.unit.as_ref().map(|u| plan::DisplayUnit::same(u.clone()))
    }
}
