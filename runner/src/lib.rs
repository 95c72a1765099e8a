//! `dipc-runner`: executes resolved experiment plans over FMI 2.0 Co-Simulation FMUs.
//!
//! The FMUs are loaded by `fmi2-import` (safe unzip, modelDescription, `libloading`, a safe
//! instance API with allocation-free logging). [`master`] runs one [`dipc_plan::Run`] exactly as
//! `docs/master-algorithm.md` specifies (Gauss–Seidel or Jacobi, fixed integer-counted step,
//! allocation-free step loop), driving inputs from [`stimuli`] (signals, noise, CSV tables read at
//! setup, the event schedule with typed values) and recording the trajectory in
//! memory: the logged rows and stimulus samples go into [`column::Column`]s (logged Strings, on change, into
//! [`column::StringColumn`]s), which [`mcap_log`]'s writer thread encodes (ROS 1 or JSON messages) into an MCAP file while the loop
//! runs — rings it releases as it writes when nobody keeps the trace ([`column::Retention`]), so a
//! run's memory does not depend on its length. [`metrics`] evaluates the plan's metrics as
//! streaming accumulators fed every point's sample (in blocks of points); [`exec`] runs all runs of a
//! plan in parallel and merges their results into `dipc_plan::results::Results` (the
//! `<plan>.metrics.json` contract). The run files' format (names, codecs, the file writer, the
//! reader, recovery, CSV) belongs to `dipc-runfiles`: [`mcap_log`] only feeds it the trace, and
//! readers (`dipc-report`, `dipc export`) read through it, not through this crate. The `dipc`
//! binary lives in `dipc-cli`.
//!
//! Scale-out (docs/cluster.md): [`exec`] runs one shard of the run list (`dipc_plan::shard`) and
//! journals each finished run; [`resume`] finds the runs an earlier execution completed (MCAP
//! footers and summaries checked, `dipc_runfiles::finalized`); [`isolate`] executes each run in a
//! child process. [`out_dir`] names the files of an
//! output directory and refuses an execution that would overwrite other results' files.

pub mod column;
pub mod exec;
pub mod first_step;
pub mod isolate;
pub mod master;
pub mod mcap_log;
pub mod metrics;
pub mod out_dir;
pub mod outcome;
pub mod resume;
pub mod stimuli;

pub use fmi2_import::error_chain;
