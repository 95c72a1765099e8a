//! `cargo xtask robustness`: the robustness study of issue 16 (`docs/robustness.md`). Builds the
//! FMUs and `dipc`, runs every `examples/robustness_*.dipc` and `examples/robustness_noise/*.dipc`
//! (metrics only: `log none`) into `out/robustness/`, and writes the report there. Prints the
//! wall time of each experiment and of the whole study.

use crate::cmd::{self, run};
use anyhow::Result;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct Args {
    /// Output directory for the metrics files and the report
    #[arg(long, default_value = "out/robustness")]
    out: PathBuf,
    /// Runs executed in parallel (0: one per core)
    #[arg(long, default_value_t = 0)]
    jobs: usize,
}

/// The study's scripts, in report order (`cargo xtask docs` runs the same list).
pub(crate) fn scripts() -> Result<Vec<PathBuf>> {
    let ex = cmd::workspace_root().join("examples");
    let mut out: Vec<PathBuf> = [
        "robustness_roa",
        "robustness_roa_noisy",
        "robustness_mismatch",
        "robustness_mismatch_noisy",
    ]
    .iter()
    .map(|n| ex.join(format!("{n}.dipc")))
    .collect();
    let mut noise: Vec<PathBuf> = std::fs::read_dir(ex.join("robustness_noise"))?
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "dipc"))
        .collect();
    noise.sort();
    out.extend(noise);
    Ok(out)
}

pub fn run_robustness(args: Args) -> Result<()> {
    crate::fmu::build_tools(crate::win64::Win64::Auto)?;
    let dipc = cmd::dipc_bin()?;
    let out = cmd::workspace_root().join(&args.out);
    let simulated = run_study(&out, args.jobs)?;
    run("dipc report", Command::new(&dipc).arg("report").arg(&out))?;
    eprintln!(
        "\n== xtask robustness: experiments ran in {:.1} s; report: {}",
        simulated.as_secs_f64(),
        out.join("report.md").display()
    );
    Ok(())
}

/// Runs every script of the study into `out` (`jobs` runs at a time, 0: one per core) with the
/// built `dipc` and FMUs, printing each script's wall time; returns the whole wall time.
pub(crate) fn run_study(out: &Path, jobs: usize) -> Result<Duration> {
    let dipc = cmd::dipc_bin()?;
    let fmu_dir = cmd::fmu_dir()?;
    let started = Instant::now();
    for script in scripts()? {
        let t = Instant::now();
        let shown = script
            .strip_prefix(cmd::workspace_root())
            .unwrap_or(&script)
            .display()
            .to_string();
        run(
            &format!("dipc run {shown}"),
            Command::new(&dipc)
                .arg("run")
                .arg(&script)
                .arg("--out")
                .arg(out)
                .arg("--fmu-path")
                .arg(&fmu_dir)
                .arg("--jobs")
                .arg(jobs.to_string())
                .arg("--quiet"),
        )?;
        eprintln!("   {shown}: {:.1} s", t.elapsed().as_secs_f64());
    }
    Ok(started.elapsed())
}
