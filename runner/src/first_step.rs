//! `dipc check`'s trial: every run resolved against the FMUs (`master::check_run`), and each
//! distinct configuration (the runs' parameter overrides; repetitions over seeds are one
//! configuration) brought up for real through the master: instantiated, parameterized,
//! initialized and given its first communication step, then freed. Only the FMUs know some
//! rules — the controller refuses a step that is not a multiple of its `Ts` at its first
//! `fmi2DoStep`, contradicting settings at `fmi2ExitInitializationMode` — and this is where they
//! speak. Where in the script each failure was written is the DSL's to say (`dipc_dsl::locate`).

use std::collections::{BTreeMap, BTreeSet};

use dipc_plan::{EventTimes, Plan};
use fmi2_import::Fmu;

use crate::master::{self, RunContext, RunFailure, SetupError};

/// A configuration that failed its initialization or first step.
#[derive(Debug)]
pub struct FirstStepFailure {
    pub run: String,
    /// The run's `variant` label, if it has one.
    pub variant: Option<String>,
    pub failure: RunFailure,
}

impl FirstStepFailure {
    /// Whether the failure came from the step (`fmi2DoStep`, a NaN output, …) rather than from
    /// instantiation or initialization.
    pub fn in_the_step(&self) -> bool {
        match &self.failure {
            RunFailure::Fmi(e) | RunFailure::Discarded(e) => e.function == "fmi2DoStep",
            _ => true,
        }
    }

    /// The FMU instance whose call failed, for an FMI error.
    pub fn instance(&self) -> Option<&str> {
        match &self.failure {
            RunFailure::Fmi(e) | RunFailure::Discarded(e) => Some(&e.instance),
            _ => None,
        }
    }
}

/// A run that cannot even be set up (before any FMI call), with its name.
#[derive(Debug, thiserror::Error)]
#[error("run `{run}`")]
pub struct SetupFailure {
    pub run: String,
    #[source]
    pub source: SetupError,
}

/// Resolve every run, then initialize and step each distinct configuration once. `Ok` lists the
/// configurations that failed (empty: all passed); `Err` is the first run that cannot be set up.
pub fn first_step_failures(
    plan: &Plan,
    fmus: &BTreeMap<String, Fmu>,
) -> Result<Vec<FirstStepFailure>, SetupFailure> {
    let setup = |run: &str| {
        let run = run.to_string();
        move |source| SetupFailure { run, source }
    };
    for run in &plan.runs {
        master::check_run(plan, run, fmus).map_err(setup(&run.name))?;
    }
    // One communication step is enough to meet every FMU's step rules: the run's first, which
    // is the whole span when that is shorter than one step.
    let mut first_step = plan.clone();
    first_step.simulation.stop = plan.simulation.grid().point(1);
    let stop = first_step.simulation.stop;
    first_step.events.retain(|e| match &e.when {
        EventTimes::At(ts) => ts.iter().any(|t| *t <= stop),
        EventTimes::Every { first, .. } => *first <= stop,
    });
    let ctx = RunContext::new(fmus);
    let mut seen = BTreeSet::new();
    let mut failures = Vec::new();
    for run in &first_step.runs {
        if !seen.insert(format!("{:?}", run.overrides)) {
            continue;
        }
        let r = master::simulate(&first_step, run, &ctx).map_err(setup(&run.name))?;
        if let Some(failure) = r.failure {
            failures.push(FirstStepFailure {
                run: run.name.clone(),
                variant: run.labels.get("variant").cloned(),
                failure,
            });
        }
    }
    Ok(failures)
}
