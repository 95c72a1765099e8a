//! `dipc check`: everything `dipc run` would refuse, found without running the experiment. The
//! runner tries each configuration's initialization and first step
//! (`dipc_runner::first_step`); the DSL says where in the script each failure was written
//! (`dipc_dsl::locate`); this module words it as `file:line:col: error: …`: a refused step at
//! the `simulate` statement, a failed initialization at the `set` (or sweep axis) of the
//! variable the FMU names, else at the run's `variant` (or the script when there is none).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Result;
use dipc_plan::Plan;
use dipc_runner::first_step::{first_step_failures, FirstStepFailure};
use dipc_runner::master::SetupError;
use dipc_runner::stimuli::StimulusError;
use fmi2_import::Fmu;

/// The problems found, each as `file:line:col: error: …` (or `file: error: …`); empty = ok.
pub fn check(plan: &Plan, fmus: &BTreeMap<String, Fmu>) -> Result<Vec<String>> {
    match first_step_failures(plan, fmus) {
        Ok(failures) => Ok(failures.iter().map(|f| locate(plan, f)).collect()),
        // A bad table cell: said once, at the script's `stimulus` line and the cell.
        Err(e) => match table_error_at_stimulus(plan, &e.source) {
            Some(located) => Ok(vec![located]),
            None => Err(e.into()),
        },
    }
}

/// A run that cannot be set up because of a `table` stimulus's file (a bad cell, a missing
/// column) as one diagnostic line at the script's `stimulus` statement that reads that file,
/// with the file's own `file:line:column`: `e.dipc:2:1: error: stimulus `plant.F_dist`: the table
/// `bad.csv:3:2`: the value `abc` is not a finite number`. `None` for any other error, or when
/// the script cannot be read again.
pub fn table_error_at_stimulus(plan: &Plan, e: &SetupError) -> Option<String> {
    let SetupError::Stimulus(StimulusError::Table { place, message }) = e else {
        return None;
    };
    let src = plan.source.as_ref()?;
    let stmts = dipc_dsl::statements(Path::new(&src.path)).ok()?;
    // `place` is `file`, `file:line` or `file:line:column`.
    let table_file = Path::new(place.split(':').next().unwrap_or(place));
    let ((f, line, col), target) = dipc_dsl::locate::stimulus_reading(&stmts, table_file)?;
    Some(format!(
        "{f}:{line}:{col}: error: stimulus `{target}`: the table `{place}`: {message}"
    ))
}

/// The failure as a diagnostic line at the statement that caused it.
fn locate(plan: &Plan, f: &FirstStepFailure) -> String {
    let run = &f.run;
    let what = if f.in_the_step() {
        format!(
            "the first communication step (t = {} s, step {} s) of run `{run}` fails: {}",
            plan.simulation.start, plan.simulation.step, f.failure
        )
    } else {
        format!("run `{run}` cannot be initialized: {}", f.failure)
    };
    let Some(src) = &plan.source else {
        return format!("{}: error: {what}", plan.name);
    };
    // The script compiled a moment ago; if it cannot be read again, name the file only.
    let Ok(stmts) = dipc_dsl::statements(Path::new(&src.path)) else {
        return format!("{}: error: {what}", src.path);
    };
    let place = if f.in_the_step() {
        dipc_dsl::locate::simulate_statement(&stmts)
    } else {
        f.instance().and_then(|instance| {
            let message = f.failure.to_string();
            dipc_dsl::locate::init_culprit(&stmts, f.variant.as_deref(), instance, &message)
        })
    };
    match place {
        Some((file, line, col)) => format!("{file}:{line}:{col}: error: {what}"),
        None => format!("{}: error: {what}", src.path),
    }
}
