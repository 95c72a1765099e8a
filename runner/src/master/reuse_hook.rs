//! The hook through which a run's instances can outlive it: [`ReuseHook`] (implemented by
//! `crate::exec::reuse`, used by [`super::simulate_reusing`]).

use fmi2_import::Instance;

/// Instances handed from one run of a plan to the next (`crate::exec::reuse`):
/// [`super::simulate_reusing`] takes an instance from it instead of instantiating one, and gives
/// every instance back when the run is over.
pub trait ReuseHook {
    /// A ready (reset) instance for the plan's instance `index`, called `name`, or `None` to
    /// instantiate one.
    fn take(&mut self, index: usize, name: &str) -> Option<Instance>;
    /// The run's instances, declaration order, after it. `clean`: the run completed without a
    /// failure, interrupt or termination request and every instance was terminated without an
    /// error; otherwise the instances must not serve another run.
    fn give_back(&mut self, instances: Vec<Instance>, clean: bool);
}
