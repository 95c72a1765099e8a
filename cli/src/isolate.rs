//! `dipc run --isolate`: the parent's side builds the child command line (this binary with the
//! hidden `__run-isolated` subcommand, the resolved plan written as JSON beside the results); the
//! child's side executes one run and prints its result as a JSON line (`dipc_runner::isolate`).

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::{Context, Result};
use dipc_runfiles::{ChunkCompression, McapOptions};
use dipc_runner::exec::ExecOptions;
use dipc_runner::isolate::Isolation;

/// Where the parent writes the plan its children read.
pub fn plan_file(out: &Path, plan: &dipc_plan::Plan) -> PathBuf {
    out.join(format!(".{}.isolate-plan.json", plan.name))
}

/// The child command for `opts` (output directory, MCAP options, FMU logging) over `plan_json`.
pub fn isolation(plan_json: &Path, opts: &ExecOptions, timeout: Option<f64>) -> Result<Isolation> {
    let program = std::env::current_exe().context("cannot find the dipc binary to re-execute")?;
    let mut args: Vec<OsString> = vec!["__run-isolated".into(), plan_json.into()];
    if let Some(out) = &opts.out_dir {
        args.push("--out".into());
        args.push(out.into());
    }
    args.push("--mcap-encoding".into());
    args.push(opts.mcap.encoding.to_string().into());
    args.push("--mcap-compression".into());
    args.push(
        match opts.mcap.compression {
            ChunkCompression::Zstd => "zstd",
            ChunkCompression::Lz4 => "lz4",
            ChunkCompression::None => "none",
        }
        .into(),
    );
    if opts.instantiate.logging_on {
        args.push("--fmu-logging".into());
    }
    Ok(Isolation {
        program,
        args,
        timeout: timeout.map(Duration::from_secs_f64),
    })
}

/// The child: run plan run `index` and print its `RunResult` as one JSON line.
pub fn child(
    plan_json: &Path,
    out: &Path,
    index: usize,
    mcap: McapOptions,
    fmu_logging: bool,
) -> Result<std::process::ExitCode> {
    let text = std::fs::read_to_string(plan_json)
        .with_context(|| format!("cannot read the plan `{}`", plan_json.display()))?;
    let plan = dipc_plan::Plan::from_json(&text)
        .with_context(|| format!("`{}` is not a valid plan", plan_json.display()))?;
    anyhow::ensure!(
        index < plan.runs.len(),
        "the plan has {} runs, no run {index}",
        plan.runs.len()
    );
    let fmus = dipc_runner::exec::load_fmus(&plan)?;
    // Ctrl-C reaches the whole process group: the run stops after its step, as in-process.
    let interrupt: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
    let _ = ctrlc::set_handler(move || interrupt.store(true, std::sync::atomic::Ordering::Relaxed));
    let opts = ExecOptions {
        out_dir: Some(out.to_path_buf()),
        mcap,
        instantiate: fmi2_import::InstantiateOptions {
            logging_on: fmu_logging,
            ..Default::default()
        },
        ..Default::default()
    };
    let r = dipc_runner::exec::execute_single(&plan, &fmus, &opts, index, Some(interrupt));
    println!(
        "{}",
        serde_json::to_string(&r).expect("a run result serializes")
    );
    Ok(std::process::ExitCode::SUCCESS)
}

/// Validate `--run-timeout` seconds.
pub fn parse_timeout(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t.is_finite() && t > 0.0 => Ok(t),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}
