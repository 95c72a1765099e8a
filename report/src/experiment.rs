//! The section every experiment gets, whatever it is: its runs and their status, its metrics
//! (in the units of its `presentation`), its expectations, and its plots — the figures of its
//! `plot` statements, or without any, every logged Real of its first run (a few panels).
//!
//! Everything comes from the experiment's `<plan>.metrics.json` ([`Experiment`]) and the MCAP
//! files of its runs; nothing here knows the paper.

use dipc_runfiles::read::logged_variables;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use dipc_plan::DisplayUnit;

use plotters::style::RGBColor;

use crate::cells::{fmt, md_escape};
use crate::decimate;
use crate::document::Ctx;
use crate::load::{self, Experiment, RunRecord};
use crate::plots::{self, Panel, Series};
use crate::sections::{SectionStatus, MAX_PLOT_POINTS};
use crate::seeds::{self, SeedRun};

/// Panels of the figure drawn for an experiment without `plot` statements.
pub const DEFAULT_PANELS: usize = 4;
/// Runs drawn in one figure; further runs are left out (and the text says so).
pub const MAX_RUNS_PER_PLOT: usize = 12;

/// Line colours, one per run (matplotlib's "tab10", then darker repeats).
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// One logged variable: instance, FMI name, unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Logged {
    pub instance: String,
    pub variable: String,
    pub unit: Option<String>,
}

impl Ctx {
    /// `## Experiment `name`` for every experiment found, in name order.
    pub fn experiment_sections(&mut self, md: &mut String) {
        // The robustness study's plans (thousands of runs each) have their own section.
        let all: Vec<Experiment> = self
            .experiments
            .values()
            .filter(|e| !crate::robustness::is_robustness(&e.name))
            .cloned()
            .collect();
        for e in all {
            self.experiment_section(md, &e);
        }
    }

    fn experiment_section(&mut self, md: &mut String, e: &Experiment) {
        let title = format!("Experiment `{}`", e.name);
        let _ = writeln!(md, "## {title}\n");
        let rel = e
            .source
            .strip_prefix(&self.out_dir)
            .unwrap_or(&e.source)
            .display()
            .to_string();
        let count = |s: &str| e.runs.iter().filter(|r| r.status == s).count();
        let _ = writeln!(
            md,
            "From `{rel}`: {} run(s) — {} ok, {} terminated by an FMU, {} failed, {} interrupted.\n",
            e.runs.len(),
            count("ok"),
            count("terminated"),
            count("failed"),
            count("interrupted")
        );
        let mut gaps: Vec<String> = e
            .runs
            .iter()
            .filter(|r| !r.ok())
            .map(|r| format!("run `{}` {}", r.name, r.status))
            .collect();
        md.push_str(&runs_table(e));
        Ctx::failed_runs(md, &e.runs.iter().collect::<Vec<_>>());
        let seed_runs: Vec<SeedRun> = e.runs.iter().map(SeedRun::from).collect();
        md.push_str(&seeds::seeds_markdown(
            &seed_runs,
            &e.metric_names_or_keys(),
            &e.presentation,
        ));
        md.push_str(&expectations_text(e));
        let figures = if e.presentation.plots.is_empty() {
            self.default_plot(e)
        } else {
            let mut out = String::new();
            for (i, p) in e.presentation.plots.iter().enumerate() {
                out.push_str(&self.plot(e, p, i));
            }
            out
        };
        // A grid sweep's maps need no trajectory: under `log none` they are its figures.
        let maps = self.sweep_maps(e);
        if figures.is_empty() && maps.is_empty() {
            gaps.push("no trajectory to plot".into());
            md.push_str("No trajectory could be plotted (no readable MCAP file).\n\n");
        } else {
            md.push_str(&figures);
        }
        md.push_str(&maps);
        self.sections.push((title, SectionStatus::from_gaps(gaps)));
    }

    /// The figure of one `plot` statement: a panel per signal, a line per selected run.
    fn plot(&mut self, e: &Experiment, p: &dipc_plan::Plot, index: usize) -> String {
        let signals: Vec<Logged> = p
            .signals
            .iter()
            .map(|s| Logged {
                instance: s.signal.instance.clone(),
                variable: s.signal.variable.clone(),
                unit: s.unit.clone(),
            })
            .collect();
        let runs: Vec<&RunRecord> = if p.runs.is_empty() {
            e.runs.iter().collect()
        } else {
            e.runs.iter().filter(|r| p.runs.contains(&r.name)).collect()
        };
        let stem = format!("{}_plot{}", plots::file_stem(&e.name), index + 1);
        self.figure(e, &p.title, &signals, &runs, &stem)
    }

    /// Without `plot` statements: the first Reals the first run with an MCAP logged.
    fn default_plot(&mut self, e: &Experiment) -> String {
        let Some(run) = e.runs.iter().find(|r| r.mcap.is_some()) else {
            return String::new();
        };
        let path = run.mcap.as_ref().expect("filtered on mcap");
        let logged = match logged_reals(path) {
            Ok(l) => l,
            Err(err) => {
                self.warnings
                    .push(format!("run `{}` of `{}`: {err:#}", run.name, e.name));
                return String::new();
            }
        };
        let shown: Vec<Logged> = logged.iter().take(DEFAULT_PANELS).cloned().collect();
        if shown.is_empty() {
            return String::new();
        }
        let mut text = self.figure(
            e,
            &format!("{}: run {}", e.name, run.name),
            &shown,
            &[run],
            &format!("{}_logged", plots::file_stem(&e.name)),
        );
        if !text.is_empty() && logged.len() > shown.len() {
            let _ = writeln!(
                text,
                "The first {} of the {} logged Real variables of run `{}` (no `plot` statement \
                 in the experiment; `plot \"title\" instance.variable, ...` chooses).\n",
                shown.len(),
                logged.len(),
                run.name
            );
        }
        text
    }

    /// Draws `signals` (one panel each) for `runs` (one line each) into `figures/<stem>`; the
    /// Markdown that shows it, or "" when nothing could be read.
    fn figure(
        &mut self,
        e: &Experiment,
        title: &str,
        signals: &[Logged],
        runs: &[&RunRecord],
        stem: &str,
    ) -> String {
        let mut panels: Vec<Panel> = signals
            .iter()
            .map(|s| Panel {
                y_label: match &s.unit {
                    Some(u) => format!("{}.{} ({u})", s.instance, s.variable),
                    None => format!("{}.{}", s.instance, s.variable),
                },
                series: Vec::new(),
            })
            .collect();
        let mut any = false;
        let mut markers: Vec<(f64, String)> = Vec::new();
        let mut shown_in: BTreeMap<(String, String), DisplayUnit> = BTreeMap::new();
        let drawn: Vec<&RunRecord> = runs.iter().take(MAX_RUNS_PER_PLOT).copied().collect();
        let names = crate::sweeps::short_labels(&drawn);
        for (k, (run, name)) in drawn.iter().zip(names).enumerate() {
            // Variables of several instances may share a name: each panel takes its instance's.
            let wanted: Vec<&str> = {
                let mut w: Vec<&str> = signals.iter().map(|s| s.variable.as_str()).collect();
                w.sort_unstable();
                w.dedup();
                w
            };
            let content = match load::read_run(e, run, &wanted) {
                Ok(c) => c,
                Err(err) => {
                    self.warnings
                        .push(format!("run `{}` of `{}`: {err:#}", run.name, e.name));
                    continue;
                }
            };
            if let Some(p) = content.problem {
                self.warnings.push(p);
            }
            if markers.is_empty() {
                if let Some(plan) = &content.plan {
                    markers = dipc_plan::markers::event_markers(plan);
                }
            }
            if shown_in.is_empty() {
                if let Some(plan) = &content.plan {
                    shown_in = signal_display_units(plan, &e.presentation);
                }
            }
            let label = if run.ok() {
                name
            } else {
                format!("{name} ({})", run.status)
            };
            for (i, s) in signals.iter().enumerate() {
                let Some(tr) = content.instances.get(&s.instance) else {
                    continue;
                };
                let Some(y) = tr.column(&s.variable) else {
                    continue;
                };
                panels[i].series.push(Series {
                    label: label.clone(),
                    color: COLORS[k % COLORS.len()],
                    points: decimate::min_max(&tr.t, y, MAX_PLOT_POINTS),
                });
                any = true;
            }
        }
        if !any {
            self.warnings.push(format!(
                "figure `{title}` of `{}`: none of its signals was found in the runs' MCAP files",
                e.name
            ));
            return String::new();
        }
        for (panel, s) in panels.iter_mut().zip(signals) {
            let key = (s.instance.clone(), s.variable.clone());
            if let Some(u) = shown_in.get(&key) {
                panel.y_label = format!("{}.{} ({})", s.instance, s.variable, u.unit);
                for series in &mut panel.series {
                    for p in &mut series.points {
                        p.1 = u.convert(p.1);
                    }
                }
            }
        }
        let mut what: Vec<&str> = markers.iter().map(|m| m.1.as_str()).collect();
        what.dedup();
        let fig = plots::StackedLines {
            title: title.to_string(),
            x_label: "time t (s)".into(),
            panels,
            markers: markers.iter().map(|m| m.0).collect(),
            marker_label: match what.len() {
                0 => String::new(),
                1 => format!("event: {}", what[0]),
                _ => "events".into(),
            },
        };
        let mut text = format!("### {}\n\n", md_escape(title));
        text.push_str(&self.save(&fig, stem).unwrap_or_default());
        if runs.len() > MAX_RUNS_PER_PLOT {
            let _ = writeln!(
                text,
                "{} of {} runs drawn (`plot ... for ...` selects runs).\n",
                MAX_RUNS_PER_PLOT,
                runs.len()
            );
        }
        text
    }
}

/// The unit the script wrote for a signal, where it wrote one: the display unit of a metric that
/// is in the signal's own unit (overshoot, RMSE, steady-state error, max |x|, final value; not a
/// time or a percentage), e.g. `deg` for `plant.theta1` from `expect po < 5 deg` on
/// `metric po = overshoot(plant.theta1)`. The plan has no display unit for signals themselves.
pub fn signal_display_units(
    plan: &dipc_plan::Plan,
    presentation: &dipc_plan::Presentation,
) -> BTreeMap<(String, String), DisplayUnit> {
    use dipc_plan::MetricKind as K;
    let mut out = BTreeMap::new();
    for m in &plan.metrics {
        let in_signal_unit = matches!(
            m.kind,
            K::Overshoot | K::Rmse | K::SteadyStateError { .. } | K::MaxAbs | K::Final
        );
        let Some(u) = presentation.metric_units.get(&m.name) else {
            continue;
        };
        if in_signal_unit && u.unit != "%" {
            let key = (m.signal.instance.clone(), m.signal.variable.clone());
            out.entry(key).or_insert_with(|| u.clone());
        }
    }
    out
}

/// Runs × (status, expectations, metrics) as a Markdown table; metric values in the unit the
/// presentation gives (named in the header).
pub fn runs_table(e: &Experiment) -> String {
    let names = e.metric_names_or_keys();
    let units = &e.presentation.metric_units;
    let with_expect = !e.expectations.is_empty();
    let mut md = String::from("| run | status |");
    if with_expect {
        md.push_str(" expectations |");
    }
    for m in &names {
        match units.get(m) {
            Some(u) => {
                let _ = write!(md, " `{m}` ({}) |", u.unit);
            }
            None => {
                let _ = write!(md, " `{m}` |");
            }
        }
    }
    md.push_str("\n|---|---|");
    if with_expect {
        md.push_str("---|");
    }
    md.push_str(&"---:|".repeat(names.len()));
    md.push('\n');
    for r in &e.runs {
        let _ = write!(md, "| `{}` | {} |", md_escape(&r.name), r.status);
        if with_expect {
            let mine: Vec<_> = e.expectations.iter().filter(|x| x.run == r.name).collect();
            let failed: Vec<&str> = mine
                .iter()
                .filter(|x| !x.holds)
                .map(|x| x.metric.as_str())
                .collect();
            let cell = if mine.is_empty() {
                "—".to_string()
            } else if failed.is_empty() {
                format!("all {} hold", mine.len())
            } else {
                format!(
                    "**{} of {} fail** ({})",
                    failed.len(),
                    mine.len(),
                    failed.join(", ")
                )
            };
            let _ = write!(md, " {cell} |");
        }
        for m in &names {
            let cell = if r.ok() {
                r.metric(m).map_or("—".into(), |v| {
                    fmt(units.get(m).map_or(v, |u| u.convert(v)))
                })
            } else {
                r.status.clone()
            };
            let _ = write!(md, " {cell} |");
        }
        md.push('\n');
    }
    md.push('\n');
    md
}

/// Each expectation: in how many runs it holds, and the runs where it does not with their
/// values (in the metric's unit).
pub fn expectations_text(e: &Experiment) -> String {
    if e.expectations.is_empty() {
        return String::new();
    }
    let mut texts: Vec<&str> = Vec::new();
    for x in &e.expectations {
        if !texts.contains(&x.text.as_str()) {
            texts.push(&x.text);
        }
    }
    let mut md = String::from("Expectations:\n\n");
    for t in texts {
        let all: Vec<_> = e.expectations.iter().filter(|x| x.text == t).collect();
        let held = all.iter().filter(|x| x.holds).count();
        // An aggregate (`expect mean(ts) < 3 s`) has one result per group of seeds, not per run.
        let over = if all.iter().any(|x| x.aggregate.is_some()) {
            "group(s) of seeds"
        } else {
            "run(s)"
        };
        let _ = write!(
            md,
            "- `{}`: holds in {held} of {} {over}",
            md_escape(t),
            all.len()
        );
        let failed: Vec<String> = all
            .iter()
            .filter(|x| !x.holds)
            .map(|x| {
                let actual = match x.actual {
                    Some(v) => e.presentation.metric_text(&x.metric, v.0),
                    None => "not computed".into(),
                };
                format!("`{}` (actual {actual})", md_escape(&x.run))
            })
            .collect();
        if !failed.is_empty() {
            let _ = write!(md, "; fails in {}", failed.join(", "));
        }
        md.push('\n');
    }
    md.push('\n');
    md
}

/// The Real variables an MCAP file logs on its `/fmu/<instance>` channels, in channel and field
/// order, with their units: from the channel's `fmi_variables` metadata and its schema (ROS 1
/// `float64` fields and their `[unit]` comments, or JSON-schema `number` properties and `unit`).
pub fn logged_reals(path: &Path) -> anyhow::Result<Vec<Logged>> {
    let bytes = std::fs::read(path)
        .map_err(|e| anyhow::anyhow!("cannot read `{}`: {e}", path.display()))?;
    let variables =
        logged_variables(&bytes).map_err(|e| anyhow::anyhow!("`{}` {e}", path.display()))?;
    Ok(variables
        .into_iter()
        .filter(|v| v.kind == dipc_runfiles::Kind::Real)
        .map(|v| Logged {
            instance: v.instance,
            variable: v.variable,
            unit: v.unit,
        })
        .collect())
}
