//! `dipc check`: everything `dipc run` would refuse, found without running the experiment.
//!
//! After the plan is compiled and its FMUs are loaded (the load path `run` uses), every run is
//! resolved against the FMUs (`master::check_run`), and each distinct configuration (the runs'
//! parameter overrides; repetitions over seeds are one configuration) is brought up for real
//! through the runner's own master: instantiated, parameterized, initialized, and given the first
//! communication step, then freed. Only the FMUs know some rules — the controller refuses a
//! communication step that is not a multiple of its `Ts` at its first `fmi2DoStep`, contradicting
//! settings at `fmi2ExitInitializationMode` — and this is where they speak. A failure is reported
//! at the statement that caused it: a refused step at the `simulate` statement, a failed
//! initialization at the `set` of the variable the FMU names, else at the run's `variant` (or the
//! script when there is none).

use std::collections::{BTreeMap, BTreeSet};

use anyhow::{Context, Result};
use dipc_plan::Plan;
use dipc_runner::master::{self, RunContext, RunFailure};
use fmi2_import::{Fmu, InstantiateOptions};

/// The problems found, each as `file:line:col: error: …` (or `file: error: …`); empty = ok.
pub fn check(plan: &Plan, fmus: &BTreeMap<String, Fmu>) -> Result<Vec<String>> {
    for run in &plan.runs {
        master::check_run(plan, run, fmus).with_context(|| format!("run `{}`", run.name))?;
    }
    // One communication step is enough to meet every FMU's step rules.
    let mut first_step = plan.clone();
    first_step.simulation.stop = plan.simulation.start + plan.simulation.step;
    first_step.events.retain(|e| {
        event_times(e)
            .iter()
            .any(|t| *t <= first_step.simulation.stop)
    });
    let ctx = RunContext {
        fmus,
        interrupt: None,
        progress: None,
        instantiate: InstantiateOptions::default(),
    };
    let mut seen = BTreeSet::new();
    let mut problems = Vec::new();
    for run in &first_step.runs {
        if !seen.insert(format!("{:?}", run.overrides)) {
            continue;
        }
        let r = master::simulate(&first_step, run, &ctx)
            .with_context(|| format!("run `{}`", run.name))?;
        if let Some(f) = r.failure {
            problems.push(locate(plan, &run.name, run.labels.get("variant"), &f));
        }
    }
    Ok(problems)
}

fn event_times(e: &dipc_plan::Event) -> Vec<f64> {
    match &e.when {
        dipc_plan::EventTimes::At(ts) => ts.clone(),
        dipc_plan::EventTimes::Every { first, .. } => vec![*first],
    }
}

/// The failure as a diagnostic line at the statement that caused it.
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
    let place = if stepping {
        statement_line(&src.text, |l| l.starts_with("simulate ") || l == "simulate")
    } else {
        offending_set(&src.text, f).or_else(|| {
            variant.and_then(|v| {
                statement_line(&src.text, |l| {
                    l.strip_prefix("variant ")
                        .is_some_and(|rest| rest.trim_start().starts_with(v.as_str()))
                })
            })
        })
    };
    match place {
        Some((line, col)) => format!("{}:{line}:{col}: error: {what}", src.path),
        None => format!("{}: error: {what}", src.path),
    }
}

/// The last `set INSTANCE.VAR` of the failing instance whose variable the FMU's message names
/// (`R must be finite and > 0` names `R`): line and column of the `set`.
fn offending_set(text: &str, f: &RunFailure) -> Option<(usize, usize)> {
    let (RunFailure::Fmi(e) | RunFailure::Discarded(e)) = f else {
        return None;
    };
    let message = f.to_string();
    let words: BTreeSet<&str> = message
        .split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| !w.is_empty())
        .collect();
    let prefix = format!("set {}.", e.instance);
    let mut found = None;
    for (i, line) in text.lines().enumerate() {
        let Some(at) = line.find(&prefix) else {
            continue;
        };
        let var: String = line[at + prefix.len()..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if words.contains(var.as_str()) {
            found = Some((i + 1, line[..at].chars().count() + 1));
        }
    }
    found
}

/// Line and column (1-based) of the first line of `text` whose trimmed start satisfies `is`.
fn statement_line(text: &str, is: impl Fn(&str) -> bool) -> Option<(usize, usize)> {
    text.lines().enumerate().find_map(|(i, l)| {
        let t = l.trim_start();
        is(t.trim_end()).then(|| (i + 1, l.len() - t.len() + 1))
    })
}

#[cfg(test)]
mod tests {
    use super::statement_line;

    #[test]
    fn finds_the_simulate_statement_and_its_column() {
        let text = "# simulate here is a comment\nfmu a = \"A.fmu\"\n  simulate to 1 s step 1 ms\n";
        let at = statement_line(text, |l| l.starts_with("simulate "));
        assert_eq!(at, Some((3, 3)));
        assert_eq!(statement_line(text, |l| l.starts_with("variant ")), None);
    }
}
