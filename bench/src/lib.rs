//! `dipc-bench`: the performance measurements of issue 8, as a library the `dipc-bench` binary
//! drives (`cargo run --release -p dipc-bench`, one command, one table, ratios from one run).
//!
//! [`fmu_step`] times `fmi2DoStep` of each packaged FMU through the C ABI (runner importer) and
//! [`direct`] the same model calls in plain Rust, plus the closed loop as an in-process loop;
//! [`exp`] times whole plans through `dipc_runner::exec` (MCAP included) and counts the master's
//! allocations with the counting allocator of [`alloc`]; [`peers`] runs the peer masters in Python — fmpy's
//! loop (`bench/fmpy_loop.py`) and OSP libcosim (`bench/libcosim_loop.py`); [`plans`] defines the experiments; [`stats`] reduces repeated trials to
//! a median and a spread; [`affinity`] confines a measurement to one core. Nothing here asserts on time: the binary prints PASS/MISS against targets.

pub mod affinity;
pub mod alloc;
pub mod codec;
pub mod direct;
pub mod exp;
pub mod fmu_step;
pub mod peers;
pub mod plans;
pub mod stats;
