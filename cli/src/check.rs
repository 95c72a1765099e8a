//! `dipc check`: everything `dipc run` would refuse, found without running the experiment.
//!
//! After the plan is compiled and its FMUs are loaded (the load path `run` uses), every run is
//! resolved against the FMUs (`master::check_run`), and each distinct configuration (the runs'
//! parameter overrides; repetitions over seeds are one configuration) is brought up for real
//! through the runner's own master: instantiated, parameterized, initialized, and given the first
//! communication step, then freed. Only the FMUs know some rules — the controller refuses a
//! communication step that is not a multiple of its `Ts` at its first `fmi2DoStep`, contradicting
//! settings at `fmi2ExitInitializationMode` — and this is where they speak. A failure is reported
//! at the statement that caused it, in the file that holds it (the script or an `include`d file):
//! a refused step at the `simulate` statement, a failed initialization at the `set` (or sweep
//! axis) of the variable the FMU names, else at the run's `variant` (or the script when there is
//! none).

use std::collections::{BTreeMap, BTreeSet};

use std::path::Path;

use anyhow::Result;
use dipc_dsl::ast::{BlockItem, Stmt, VarPath};
use dipc_dsl::Statements;
use dipc_plan::Plan;
use dipc_runner::master::{self, RunContext, RunFailure};
use fmi2_import::Fmu;

/// The problems found, each as `file:line:col: error: …` (or `file: error: …`); empty = ok.
pub fn check(plan: &Plan, fmus: &BTreeMap<String, Fmu>) -> Result<Vec<String>> {
    for run in &plan.runs {
        if let Err(e) = master::check_run(plan, run, fmus) {
            // A bad table cell: said once, at the script's `stimulus` line and the cell.
            if let Some(located) = table_error_at_stimulus(plan, &e) {
                return Ok(vec![located]);
            }
            return Err(anyhow::Error::new(e).context(format!("run `{}`", run.name)));
        }
    }
    // One communication step is enough to meet every FMU's step rules: the run's first, which
    // is the whole span when that is shorter than one step.
    let mut first_step = plan.clone();
    first_step.simulation.stop = plan.simulation.grid().point(1);
    first_step.events.retain(|e| {
        event_times(e)
            .iter()
            .any(|t| *t <= first_step.simulation.stop)
    });
    let ctx = RunContext::new(fmus);
    let mut seen = BTreeSet::new();
    let mut problems = Vec::new();
    for run in &first_step.runs {
        if !seen.insert(format!("{:?}", run.overrides)) {
            continue;
        }
        let r = match master::simulate(&first_step, run, &ctx) {
            Ok(r) => r,
            // A bad table cell: said once, at the script's `stimulus` line and the cell.
            Err(e) => match table_error_at_stimulus(plan, &e) {
                Some(located) => return Ok(vec![located]),
                None => return Err(anyhow::Error::new(e).context(format!("run `{}`", run.name))),
            },
        };
        if let Some(f) = r.failure {
            problems.push(locate(plan, &run.name, run.labels.get("variant"), &f));
        }
    }
    Ok(problems)
}

/// A run that cannot be set up because of a `table` stimulus's file (a bad cell, a missing
/// column) as one diagnostic line at the script's `stimulus` statement that reads that file,
/// with the file's own `file:line:column`: `e.dipc:2:1: error: stimulus `plant.F_dist`: the table
/// `bad.csv:3:2`: the value `abc` is not a finite number`. `None` for any other error, or when
/// the script cannot be read again.
pub fn table_error_at_stimulus(plan: &Plan, e: &master::SetupError) -> Option<String> {
    let master::SetupError::Stimulus(dipc_runner::stimuli::StimulusError::Table { place, message }) =
        e
    else {
        return None;
    };
    let src = plan.source.as_ref()?;
    let stmts = dipc_dsl::statements(Path::new(&src.path)).ok()?;
    // `place` is `file`, `file:line` or `file:line:column`; the statement names the file as
    // written (relative to its script), so they are matched by file name.
    let table_file = Path::new(place.split(':').next().unwrap_or(place)).file_name()?;
    stmts.items.iter().find_map(|(file, s)| {
        let Stmt::Stimulus { target, signal, .. } = &s.node else {
            return None;
        };
        let reads_it = signal.args.iter().any(|a| {
            matches!(a, dipc_dsl::ast::CallArg::Str(f)
                if Path::new(&f.node).file_name() == Some(table_file))
        });
        reads_it.then(|| {
            let (f, line, col) = stmts.place(*file, s.span);
            format!(
                "{f}:{line}:{col}: error: stimulus `{}.{}`: the table `{place}`: {message}",
                target.instance.node, target.variable.node
            )
        })
    })
}

fn event_times(e: &dipc_plan::Event) -> Vec<f64> {
    match &e.when {
        dipc_plan::EventTimes::At(ts) => ts.clone(),
        dipc_plan::EventTimes::Every { first, .. } => vec![*first],
    }
}

/// The failure as a diagnostic line at the statement that caused it, in whichever file (the
/// script or one it includes) that statement was written.
fn locate(plan: &Plan, run: &str, variant: Option<&String>, f: &RunFailure) -> String {
    let stepping = match f {
        RunFailure::Fmi(e) | RunFailure::Discarded(e) => e.function == "fmi2DoStep",
        _ => true,
    };
    let what = if stepping {
        format!(
            "the first communication step (t = {} s, step {} s) of run `{run}` fails: {f}",
            plan.simulation.start, plan.simulation.step
        )
    } else {
        format!("run `{run}` cannot be initialized: {f}")
    };
    let Some(src) = &plan.source else {
        return format!("{}: error: {what}", plan.name);
    };
    // The script compiled a moment ago; if it cannot be read again, name the file only.
    let Ok(stmts) = dipc_dsl::statements(Path::new(&src.path)) else {
        return format!("{}: error: {what}", src.path);
    };
    let place = if stepping {
        stmts
            .items
            .iter()
            .find(|(_, s)| matches!(s.node, Stmt::Simulate { .. }))
            .map(|(file, s)| stmts.place(*file, s.span))
    } else {
        culprit(&stmts, variant, f)
    };
    match place {
        Some((file, line, col)) => format!("{file}:{line}:{col}: error: {what}"),
        None => format!("{}: error: {what}", src.path),
    }
}

/// Where an initialization failure comes from: the `set` (in the run's variant, else the last
/// one outside variants) or the sweep axis of the failing instance whose variable the FMU's
/// message names (`R must be finite and > 0` names `R`); else the run's `variant` statement.
fn culprit<'s>(
    stmts: &'s Statements,
    variant: Option<&String>,
    f: &RunFailure,
) -> Option<(&'s str, usize, usize)> {
    let (RunFailure::Fmi(e) | RunFailure::Discarded(e)) = f else {
        return None;
    };
    let message = f.to_string();
    let words: BTreeSet<&str> = message
        .split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| !w.is_empty())
        .collect();
    let named =
        |v: &VarPath| v.instance.node == e.instance && words.contains(v.variable.node.as_str());
    let (mut in_variant, mut outside, mut axis, mut variant_stmt) = (None, None, None, None);
    for (file, s) in &stmts.items {
        match &s.node {
            Stmt::Set(set) if named(&set.target) => outside = Some(stmts.place(*file, s.span)),
            Stmt::Sweep { axes } => {
                for a in axes {
                    if let Some(v) = std::iter::once(&a.target).chain(&a.tied).find(|v| named(v)) {
                        axis = Some(stmts.place(*file, v.span));
                    }
                }
            }
            Stmt::Variant { name, body } if Some(&name.node) == variant => {
                variant_stmt = Some(stmts.place(*file, s.span));
                for item in body {
                    if let BlockItem::Set(set) = item {
                        if named(&set.node.target) {
                            in_variant = Some(stmts.place(*file, set.span));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    in_variant.or(axis).or(outside).or(variant_stmt)
}
