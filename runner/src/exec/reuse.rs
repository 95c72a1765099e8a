//! Instance reuse across the runs of a sweep: a worker that has finished a run keeps its
//! instances, resets them with `fmi2Reset` and hands them to its next run instead of freeing
//! them and instantiating new ones (docs/runner.md, "Reuse across a sweep").
//!
//! FMI 2.0 says a reset instance is as newly instantiated, but an FMU's `fmi2Reset` is only as
//! good as its author made it (the runner's test FMU returns `fmi2OK` and resets nothing, which
//! would carry one run's state into the next). So by default only FMUs built with this
//! project's export kit (`generationTool` "fmi2-export …"), whose reset rebuilds the instance's
//! values from the start values and is tested to give bit-identical runs, are reused;
//! [`ReusePolicy::Always`] extends it to every FMU, [`ReusePolicy::Never`] turns it off. An
//! instance is reused only after a clean run (no failure, interrupt or termination request,
//! terminated without an error) and a reset without an error; otherwise it is freed and the next
//! run instantiates a fresh one. With `--fmu-logging` nothing is reused: a fresh instance logs
//! its instantiation, a reset one would not, and the `/log` channel must not depend on reuse.

use std::collections::BTreeMap;

use dipc_plan::Plan;
use fmi2_import::{Fmu, Instance, InstantiateOptions};

use crate::master::ReuseHook;

/// Which FMUs' instances are reset and reused between the runs of one worker.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ReusePolicy {
    /// Instantiate every run's instances afresh.
    Never,
    /// Reuse the instances of FMUs built by this project's export kit (their `fmi2Reset` is
    /// known to restore a new instance's state).
    #[default]
    KitFmus,
    /// Reuse every FMU's instances (for FMUs whose `fmi2Reset` is trusted).
    Always,
}

/// `dipc run --reuse never|kit|always`.
impl std::str::FromStr for ReusePolicy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "never" => Ok(ReusePolicy::Never),
            "kit" => Ok(ReusePolicy::KitFmus),
            "always" => Ok(ReusePolicy::Always),
            other => Err(format!(
                "unknown reuse policy `{other}` (never, kit, always)"
            )),
        }
    }
}

/// The `generationTool` prefix of FMUs built by `fmu/export-kit`.
const KIT_GENERATION_TOOL: &str = "fmi2-export ";

fn reusable(policy: ReusePolicy, fmu: &Fmu) -> bool {
    match policy {
        ReusePolicy::Never => false,
        ReusePolicy::Always => true,
        ReusePolicy::KitFmus => fmu
            .description()
            .generation_tool
            .as_deref()
            .is_some_and(|t| t.starts_with(KIT_GENERATION_TOOL)),
    }
}

/// One worker's spare instances, one slot per instance of the plan (declaration order). Lives
/// on the worker thread that made its instances (FMI does not promise that an instance may
/// move between threads) and frees what it holds when dropped.
pub(crate) struct Pool {
    /// Per plan instance: whether its instances may be reused.
    reusable: Vec<bool>,
    spare: Vec<Option<Instance>>,
    /// Instances taken from the pool by the current run.
    taken: usize,
}

impl Pool {
    pub fn new(
        plan: &Plan,
        fmus: &BTreeMap<String, Fmu>,
        policy: ReusePolicy,
        instantiate: InstantiateOptions,
    ) -> Pool {
        let reusable = plan
            .instances
            .iter()
            .map(|i| {
                !instantiate.logging_on && fmus.get(&i.name).is_some_and(|f| reusable(policy, f))
            })
            .collect::<Vec<_>>();
        Pool {
            spare: reusable.iter().map(|_| None).collect(),
            reusable,
            taken: 0,
        }
    }

    /// Instances the current run took from the pool (then cleared for the next run).
    pub fn take_count(&mut self) -> usize {
        std::mem::take(&mut self.taken)
    }
}

impl ReuseHook for Pool {
    fn take(&mut self, index: usize, name: &str) -> Option<Instance> {
        let inst = self
            .spare
            .get_mut(index)?
            .take()
            .filter(|i| i.name() == name)?;
        self.taken += 1;
        Some(inst)
    }

    fn give_back(&mut self, instances: Vec<Instance>, clean: bool) {
        for (index, mut inst) in instances.into_iter().enumerate() {
            if !clean || !self.reusable.get(index).copied().unwrap_or(false) || inst.is_fatal() {
                continue; // dropped: fmi2FreeInstance
            }
            if inst.reset().is_ok() {
                // What the reset logged belongs to no run (a fresh instance has not said it).
                drop(inst.take_messages());
                self.spare[index] = Some(inst);
            }
        }
    }
}
