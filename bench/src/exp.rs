//! Whole experiments through the runner library: wall time of [`dipc_runner::exec::execute`]
//! (FMU loading, every run, metrics, MCAP files written to a temporary directory), and the
//! allocation count of the master alone ([`dipc_runner::master::simulate`]).

use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::Instant;

use dipc_plan::Plan;
use dipc_runfiles::McapOptions;
use dipc_runner::exec::{
    execute, load_fmus, ExecError, ExecOptions, Progress, ReusePolicy, RunStatus, RunTiming,
};
use dipc_runner::master::{simulate, RunContext, SetupError};

/// One timed execution of a plan.
#[derive(Debug, Clone)]
pub struct ExecTiming {
    pub wall_s: f64,
    /// Communication steps completed, summed over runs.
    pub steps: u64,
    /// Simulated seconds, summed over runs.
    pub sim_s: f64,
    pub runs: usize,
    /// Runs that did not complete, with their status text.
    pub failed: Vec<(String, String)>,
    /// Bytes of MCAP written.
    pub mcap_bytes: u64,
    /// The runner's own timing of its runs, each phase summed over the runs
    /// ([`dipc_runner::exec::RunTiming`]; `loop_s`: Σ of the runs' step loops).
    pub phases: RunTiming,
}

impl ExecTiming {
    /// Simulated seconds per wall-clock second.
    pub fn realtime_factor(&self) -> f64 {
        self.sim_s / self.wall_s
    }
}

/// Execute `plan` with `jobs` parallel runs (0 = one per core), MCAP files into a fresh temporary
/// directory under `scratch` (deleted afterwards; `None` writes no MCAP), and time it.
pub fn time_execute(
    plan: &Plan,
    jobs: usize,
    scratch: Option<&Path>,
) -> Result<ExecTiming, ExecError> {
    time_execute_with(plan, jobs, scratch, McapOptions::default())
}

/// [`time_execute`] with these MCAP options.
pub fn time_execute_with(
    plan: &Plan,
    jobs: usize,
    scratch: Option<&Path>,
    mcap: McapOptions,
) -> Result<ExecTiming, ExecError> {
    time_execute_reusing(plan, jobs, scratch, mcap, ReusePolicy::default())
}

/// [`time_execute_with`] with this instance-reuse policy.
pub fn time_execute_reusing(
    plan: &Plan,
    jobs: usize,
    scratch: Option<&Path>,
    mcap: McapOptions,
    reuse: ReusePolicy,
) -> Result<ExecTiming, ExecError> {
    let dir = match scratch {
        Some(s) => Some(
            tempfile::Builder::new()
                .prefix("dipc-bench-")
                .tempdir_in(s)
                .map_err(|e| ExecError::OutDir {
                    path: s.to_path_buf(),
                    source: e,
                })?,
        ),
        None => None,
    };
    let opts = ExecOptions {
        out_dir: dir.as_ref().map(|d| d.path().to_path_buf()),
        jobs,
        keep_traces: false,
        instantiate: Default::default(),
        mcap,
        reuse,
        ..Default::default()
    };
    let progress = Progress::new(plan);
    let t0 = Instant::now();
    let report = execute(plan, &opts, None, Some(&progress))?;
    let wall_s = t0.elapsed().as_secs_f64();
    let steps: u64 = progress
        .steps
        .iter()
        .map(|s| s.load(Ordering::Relaxed))
        .sum();
    let failed = report
        .runs
        .iter()
        .filter(|r| r.status != RunStatus::Completed)
        .map(|r| {
            let why = match &r.status {
                RunStatus::Failed(e) => e.clone(),
                s => s.label().to_string(),
            };
            (r.name.clone(), why)
        })
        .collect();
    let mcap_bytes = report
        .runs
        .iter()
        .filter_map(|r| r.mcap.as_ref())
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    let phases = report
        .runs
        .iter()
        .fold(RunTiming::default(), |a, r| RunTiming {
            prepare_s: a.prepare_s + r.timing.prepare_s,
            init_s: a.init_s + r.timing.init_s,
            loop_s: a.loop_s + r.timing.loop_s,
            teardown_s: a.teardown_s + r.timing.teardown_s,
            drain_s: a.drain_s + r.timing.drain_s,
            instances_reused: a.instances_reused + r.timing.instances_reused,
            finish_s: a.finish_s + r.timing.finish_s,
        });
    Ok(ExecTiming {
        wall_s,
        steps,
        sim_s: steps as f64 * plan.simulation.step,
        runs: report.runs.len(),
        failed,
        mcap_bytes,
        phases,
    })
}

/// Wall seconds of [`load_fmus`] (unzip, hash, parse, dlopen of every FMU of the plan), the
/// fixed cost each `execute` pays before its runs.
pub fn time_load(plan: &Plan) -> Result<f64, ExecError> {
    let t0 = Instant::now();
    let fmus = load_fmus(plan)?;
    let dt = t0.elapsed().as_secs_f64();
    drop(fmus);
    Ok(dt)
}

/// Allocations on this thread made by the master for the first run of `plan` over `steps`
/// communication steps (FMUs loaded beforehand; their own `malloc`s are not visible here).
pub fn master_allocations(plan: &Plan, steps: u64) -> Result<(u64, u64), ExecError> {
    let mut p = plan.clone();
    p.simulation.stop = p.simulation.start + steps as f64 * p.simulation.step;
    p.events.clear();
    p.metrics.clear();
    p.expectations.clear();
    p.runs.truncate(1);
    let fmus = load_fmus(&p)?;
    let ctx = RunContext::new(&fmus);
    let run = p.runs[0].clone();
    let (allocs, result) = crate::alloc::count(|| simulate(&p, &run, &ctx));
    let result = result.map_err(|e: SetupError| ExecError::Setup {
        run: run.name.clone(),
        source: e,
    })?;
    let done = result.trace.completed.unwrap_or(0);
    if let Some(f) = result.failure {
        return Err(ExecError::Setup {
            run: run.name,
            source: SetupError::Plan(format!("run failed after {done} steps: {f}")),
        });
    }
    Ok((allocs, done))
}

/// Peak resident set size of this process so far (`VmHWM` of `/proc/self/status`), KiB.
pub fn peak_rss_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_rss_grows_when_memory_is_touched() {
        let before = peak_rss_kib().expect("Linux /proc/self/status has VmHWM");
        // 64 MiB written page by page must raise the high-water mark by most of that.
        let mut v = vec![0u8; 64 << 20];
        for i in (0..v.len()).step_by(4096) {
            v[i] = 1;
        }
        std::hint::black_box(&v);
        let after = peak_rss_kib().unwrap();
        assert!(after >= before + 32 * 1024, "{before} -> {after} KiB");
    }
}
