//! `dipc`: the command line (argument parsing and printing only). Every command is a call into a
//! library: `dipc-dsl` (compile, `fmt`), `fmi2-import` (`info`, `validate`), `dipc-runner` (`check`,
//! `run`) and `dipc-report` (`report`). `check` and `run` share one path, [`prepare`]: compile the
//! script (or read a plan), load its FMUs, print the timing warnings.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use dipc_runner::exec::{execute_loaded, ExecOptions, Progress};
use dipc_runner::mcap_log::McapOptions;
use fmi2_import::{Fmu, InstantiateOptions};

mod table;

#[derive(Parser)]
#[command(
    name = "dipc",
    version,
    about = "Co-simulation runner for FMI 2.0 Co-Simulation FMUs: experiment scripts, MCAP logs, metrics, reports"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run an experiment (a DSL script or a plan .json): one MCAP per run, a metrics table, JSON.
    Run {
        exp: PathBuf,
        /// Output directory for the MCAP files and `<name>.metrics.json`.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// No progress bar, no table.
        #[arg(long)]
        quiet: bool,
        /// Runs executed in parallel (default: one per core).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// Extra directories searched for FMUs named in the script.
        #[arg(long = "fmu-path")]
        fmu_path: Vec<PathBuf>,
        /// Message encoding of the /fmu and /stimulus channels: `ros1` (binary, Foxglove and
        /// mcap-ros1-support decode it) or `json` (text, about twice the writing cost).
        #[arg(long = "mcap-encoding", default_value = "ros1")]
        mcap_encoding: dipc_runner::mcap_log::MessageEncoding,
        /// Chunk compression of the MCAP files: `zstd` (level 1), `lz4` or `none` (fastest to
        /// write, ~1.4x larger for float data).
        #[arg(long = "mcap-compression", default_value = "zstd")]
        mcap_compression: dipc_runner::mcap_log::ChunkCompression,
        /// Instantiate the FMUs with `loggingOn = true`: their debug messages go to each run's
        /// `/log` channel and into the message of a failed call (the last 1024 per instance).
        #[arg(long = "fmu-logging")]
        fmu_logging: bool,
    },
    /// Check an experiment without running it.
    Check {
        exp: PathBuf,
        #[arg(long = "fmu-path")]
        fmu_path: Vec<PathBuf>,
    },
    /// Print the resolved plan: a summary, or with --json the whole plan.
    Plan {
        exp: PathBuf,
        /// The whole resolved plan as JSON (schemas/plan.schema.json) instead of a summary.
        #[arg(long)]
        json: bool,
        #[arg(long = "fmu-path")]
        fmu_path: Vec<PathBuf>,
    },
    /// Show an FMU's variables, units and capabilities.
    Info { fmu: PathBuf },
    /// Check an FMU: modelDescription rules, binary symbols, instantiate/free.
    Validate { fmu: PathBuf },
    /// Write DIR/report.md and DIR/figures/ from the run files in DIR (the --out of `dipc run`).
    Report { dir: PathBuf },
    /// Format experiment scripts in place (as rustfmt and black do); `-` formats stdin to stdout.
    Fmt {
        /// Scripts to format; `-` reads a script from stdin and prints it formatted.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Change nothing; list the files that are not formatted and exit 1 if there are any.
        #[arg(long, conflicts_with = "stdout")]
        check: bool,
        /// Print the formatted scripts to stdout instead of rewriting them.
        #[arg(long)]
        stdout: bool,
    },
}

fn load_plan(exp: &Path, fmu_path: &[PathBuf]) -> Result<dipc_plan::Plan> {
    if exp.extension().is_some_and(|e| e == "json") {
        let text = std::fs::read_to_string(exp)
            .with_context(|| format!("cannot read the plan `{}`", exp.display()))?;
        return dipc_plan::Plan::from_json(&text).with_context(|| {
            format!(
                "`{}` is not a valid plan (see schemas/plan.schema.json)",
                exp.display()
            )
        });
    }
    let loader =
        |p: &Path| fmi2_import::read_model_description(p).map_err(|e| fmi2_import::error_chain(&e));
    let opts = dipc_dsl::CompileOptions {
        fmu_search_path: fmu_path.to_vec(),
        load_description: &loader,
    };
    if !exp.is_file() {
        bail!("cannot read the script `{}`: no such file", exp.display());
    }
    match dipc_dsl::compile_file(exp, &opts) {
        Ok(p) => Ok(p),
        Err(d) => Err(Diagnosed(format!(
            "{d}fix {} and run `dipc check` again",
            if d.items.len() == 1 { "it" } else { "them" }
        ))
        .into()),
    }
}

/// Diagnostics already rendered compiler-style (`file:line:col: error: …`): printed as they are,
/// without a second `error:` in front.
#[derive(Debug)]
struct Diagnosed(String);

impl std::fmt::Display for Diagnosed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Diagnosed {}

/// `1 run`, `2 runs`.
fn count(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

/// What `dipc check` and `dipc run` both do first: the plan (compiled or read), its FMUs loaded,
/// the timing warnings printed.
fn prepare(exp: &Path, fmu_path: &[PathBuf]) -> Result<(dipc_plan::Plan, BTreeMap<String, Fmu>)> {
    let plan = load_plan(exp, fmu_path)?;
    let fmus = dipc_runner::exec::load_fmus(&plan)?;
    print_timing_warnings(&plan, &fmus);
    Ok((plan, fmus))
}

/// Timing warnings (stderr; not errors), from the loaded FMUs' modelDescriptions.
fn print_timing_warnings(plan: &dipc_plan::Plan, fmus: &BTreeMap<String, Fmu>) {
    let model_identifier = |n: &str| {
        let cs = fmus.get(n)?.description().co_simulation.as_ref()?;
        Some(cs.model_identifier.clone())
    };
    for w in dipc_runner::master::timing_warnings(plan, &model_identifier) {
        eprintln!("warning: {w}");
    }
}

/// What `dipc plan` prints without `--json`: instances, grid, counts and run names.
fn plan_summary(plan: &dipc_plan::Plan) -> String {
    use std::fmt::Write;
    let sim = &plan.simulation;
    let mut s = String::new();
    let _ = writeln!(s, "plan `{}`", plan.name);
    for i in &plan.instances {
        let _ = writeln!(s, "  instance {}: {}", i.name, i.fmu);
    }
    let _ = writeln!(
        s,
        "  simulation: {} s to {} s, step {} s ({} steps), {}",
        sim.start,
        sim.stop,
        sim.step,
        plan.step_count(),
        match sim.algorithm {
            dipc_plan::Algorithm::GaussSeidel => "Gauss-Seidel",
            dipc_plan::Algorithm::Jacobi => "Jacobi",
        }
    );
    let _ = writeln!(
        s,
        "  {} parameters, {} connections, {} stimuli, {} events, {} metrics, {} expectations",
        plan.parameters.len(),
        plan.connections.len(),
        plan.stimuli.len(),
        plan.events.len(),
        plan.metrics.len(),
        plan.expectations.len()
    );
    // A sweep can have thousands of runs: name the first few.
    const SHOWN: usize = 10;
    let names: Vec<&str> = plan
        .runs
        .iter()
        .take(SHOWN)
        .map(|r| r.name.as_str())
        .collect();
    let more = plan.runs.len().saturating_sub(SHOWN);
    let _ = write!(s, "  {} runs: {}", plan.runs.len(), names.join(", "));
    if more > 0 {
        let _ = write!(s, ", … and {more} more");
    }
    s.push('\n');
    s.push_str("(`dipc plan --json` prints the whole resolved plan)\n");
    s
}

fn main() -> std::process::ExitCode {
    restore_default_sigpipe();
    match real_main() {
        Ok(code) => code,
        Err(e) => {
            match e.downcast_ref::<Diagnosed>() {
                Some(d) => eprintln!("{d}"),
                None => eprintln!("error: {e:#}"),
            }
            std::process::ExitCode::from(2)
        }
    }
}

/// Rust ignores SIGPIPE, so `dipc plan x --json | head` would panic in `println!` once `head`
/// exits (exit 101). Like other Unix filters, `dipc` then simply ends, killed by SIGPIPE. Run
/// files are safe: they are written by the runs, never to stdout.
fn restore_default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first in main, before any thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn real_main() -> Result<std::process::ExitCode> {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Run {
            exp,
            out,
            quiet,
            jobs,
            fmu_path,
            mcap_encoding,
            mcap_compression,
            fmu_logging,
        } => run(
            &exp,
            &out,
            quiet,
            &fmu_path,
            ExecOptions {
                out_dir: Some(out.clone()),
                jobs,
                mcap: McapOptions {
                    encoding: mcap_encoding,
                    compression: mcap_compression,
                },
                instantiate: InstantiateOptions {
                    logging_on: fmu_logging,
                    ..Default::default()
                },
                ..Default::default()
            },
        ),
        Cmd::Check { exp, fmu_path } => {
            let (plan, fmus) = prepare(&exp, &fmu_path)?;
            // Also resolve against the FMUs (variables, types, causalities) without running.
            for run in &plan.runs {
                dipc_runner::master::check_run(&plan, run, &fmus)
                    .with_context(|| format!("run `{}`", run.name))?;
            }
            println!(
                "{}: ok ({}, {}, {} each)",
                exp.display(),
                count(plan.instances.len(), "instance"),
                count(plan.runs.len(), "run"),
                count(plan.step_count() as usize, "step")
            );
            Ok(std::process::ExitCode::SUCCESS)
        }
        Cmd::Plan {
            exp,
            json,
            fmu_path,
        } => {
            let plan = load_plan(&exp, &fmu_path)?;
            if json {
                println!("{}", plan.to_json());
            } else {
                print!("{}", plan_summary(&plan));
            }
            Ok(std::process::ExitCode::SUCCESS)
        }
        Cmd::Info { fmu } => {
            let md = fmi2_import::read_model_description(&fmu)?;
            print!("{}", fmi2_import::validate::describe(&md));
            Ok(std::process::ExitCode::SUCCESS)
        }
        Cmd::Validate { fmu } => {
            let v = fmi2_import::validate::validate_fmu(&fmu);
            for n in &v.notes {
                println!("note: {n}");
            }
            for p in &v.problems {
                println!("problem: {p}");
            }
            if v.problems.is_empty() {
                println!("{}: valid", fmu.display());
                Ok(std::process::ExitCode::SUCCESS)
            } else {
                println!("{}: {} problem(s)", fmu.display(), v.problems.len());
                Ok(std::process::ExitCode::from(1))
            }
        }
        Cmd::Report { dir } => {
            let summary = dipc_report::generate(&dir)?;
            print!("{}", summary.describe());
            Ok(std::process::ExitCode::SUCCESS)
        }
        Cmd::Fmt {
            files,
            check,
            stdout,
        } => fmt(&files, check, stdout),
    }
}

/// `dipc fmt`: each file formatted in place (saying which changed, on stderr), or with `--check`
/// only listed when it is not formatted (exit 1), or with `--stdout` printed; `-` is stdin to
/// stdout. A syntax error stops at that file (exit 2) with its diagnostics.
fn fmt(files: &[PathBuf], check: bool, stdout: bool) -> Result<std::process::ExitCode> {
    use std::io::{Read, Write};
    let mut unformatted = 0usize;
    for file in files {
        let from_stdin = file.as_os_str() == "-";
        let (name, text) = if from_stdin {
            let mut text = String::new();
            std::io::stdin()
                .read_to_string(&mut text)
                .context("cannot read the script from stdin")?;
            ("<stdin>".to_string(), text)
        } else {
            let text = std::fs::read_to_string(file)
                .with_context(|| format!("cannot read `{}`", file.display()))?;
            (file.display().to_string(), text)
        };
        let formatted = match dipc_dsl::format_str(&name, &text) {
            Ok(f) => f,
            Err(d) => {
                return Err(
                    Diagnosed(format!("{d}cannot format `{name}`: it has syntax errors")).into(),
                )
            }
        };
        if check {
            if formatted != text {
                unformatted += 1;
                println!("{name}: not formatted");
            }
        } else if stdout || from_stdin {
            std::io::stdout()
                .write_all(formatted.as_bytes())
                .context("cannot write to stdout")?;
        } else if formatted != text {
            std::fs::write(file, formatted)
                .with_context(|| format!("cannot write `{}`", file.display()))?;
            eprintln!("reformatted {name}");
        }
    }
    if unformatted > 0 {
        println!("{unformatted} file(s) not formatted; `dipc fmt FILE...` rewrites them");
        return Ok(std::process::ExitCode::from(1));
    }
    Ok(std::process::ExitCode::SUCCESS)
}

fn run(
    exp: &Path,
    out: &Path,
    quiet: bool,
    fmu_path: &[PathBuf],
    opts: ExecOptions,
) -> Result<std::process::ExitCode> {
    let (plan, fmus) = prepare(exp, fmu_path)?;
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A second Ctrl-C while finishing exits immediately.
        ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::Relaxed) {
                std::process::exit(130);
            }
        })
        .context("cannot install the Ctrl-C handler")?;
    }
    let progress = Progress::new(&plan);
    let show = !quiet && std::io::stdout().is_terminal();
    let done = AtomicBool::new(false);
    let report = std::thread::scope(|s| {
        if show {
            let (progress, done) = (&progress, &done);
            s.spawn(move || {
                let total = progress.total_per_run * progress.steps.len() as u64;
                let bar = indicatif::ProgressBar::new(total);
                bar.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{bar:40} {percent:>3}% {pos}/{len} steps, eta {eta}",
                    )
                    .expect("valid template"),
                );
                while !done.load(Ordering::Relaxed) {
                    let sum: u64 = progress
                        .steps
                        .iter()
                        .map(|a| a.load(Ordering::Relaxed))
                        .sum();
                    bar.set_position(sum);
                    std::thread::sleep(std::time::Duration::from_millis(100));
                }
                bar.finish_and_clear();
            });
        }
        let r = execute_loaded(&plan, &fmus, &opts, Some(&interrupt), Some(&progress));
        done.store(true, Ordering::Relaxed);
        r
    })?;
    let json_path = out.join(format!("{}.metrics.json", plan.name));
    let mut results = report.results();
    results.presentation = plan.presentation.clone();
    std::fs::write(&json_path, results.to_json())
        .with_context(|| format!("cannot write `{}`", json_path.display()))?;
    if !quiet {
        print!("{}", table::run_table(&plan, &report));
    }
    for r in &report.runs {
        match &r.status {
            dipc_runner::exec::RunStatus::Failed(e) => eprintln!("run `{}` failed: {e}", r.name),
            dipc_runner::exec::RunStatus::Terminated(e) => {
                eprintln!("run `{}` terminated: {e}", r.name)
            }
            _ => {}
        }
    }
    let mut failed_expectations = 0;
    for e in &report.expectations {
        if !e.holds {
            failed_expectations += 1;
            eprintln!(
                "expectation failed for run `{}`: {} (actual {})",
                e.run,
                e.text,
                table::expectation_actual(&plan, &e.metric, e.actual)
            );
        }
    }
    if !quiet {
        println!(
            "wrote {} and {} MCAP file(s) in {}",
            json_path.display(),
            report.runs.iter().filter(|r| r.mcap.is_some()).count(),
            out.display()
        );
    }
    if report.success() {
        Ok(std::process::ExitCode::SUCCESS)
    } else {
        if failed_expectations > 0 {
            eprintln!("{failed_expectations} expectation(s) not met");
        }
        Ok(std::process::ExitCode::from(1))
    }
}

#[cfg(test)]
mod tests {
    use super::plan_summary;
    use dipc_plan::*;

    fn plan(runs: usize) -> Plan {
        Plan {
            version: PLAN_VERSION,
            name: "scan".into(),
            source: None,
            instances: vec![Instance {
                name: "plant".into(),
                fmu: "/x/DipcPlant.fmu".into(),
            }],
            parameters: vec![],
            connections: vec![],
            stimuli: vec![],
            events: vec![],
            simulation: Simulation {
                start: 0.0,
                stop: 2.0,
                step: 0.001,
                algorithm: Algorithm::GaussSeidel,
            },
            logging: Logging {
                file: "{run}.mcap".into(),
                variables: vec![],
                decimation: 1,
            },
            metrics: vec![],
            expectations: vec![],
            runs: (0..runs)
                .map(|i| Run {
                    name: format!("r{i}"),
                    overrides: vec![],
                    seed_offset: 0,
                    labels: Default::default(),
                })
                .collect(),
            presentation: Default::default(),
        }
    }

    #[test]
    fn the_summary_names_the_grid_and_at_most_ten_runs() {
        let s = plan_summary(&plan(3));
        assert!(s.contains("  instance plant: /x/DipcPlant.fmu\n"), "{s}");
        assert!(
            s.contains("0 s to 2 s, step 0.001 s (2000 steps), Gauss-Seidel"),
            "{s}"
        );
        assert!(s.contains("  3 runs: r0, r1, r2\n"), "{s}");
        let s = plan_summary(&plan(25));
        assert!(
            s.contains("  25 runs: r0, r1, r2, r3, r4, r5, r6, r7, r8, r9, … and 15 more\n"),
            "{s}"
        );
    }
}
