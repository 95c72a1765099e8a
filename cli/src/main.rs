//! `dipc`: the command line (argument parsing and printing only). Every command is a call into a
//! library: `dipc-dsl` (compile, `fmt`), `fmi2-import` (`info`, `validate`), `dipc-runner` (`check`,
//! `run`, and through `runfiles` `export`, in `export.rs`) and `dipc-report` (`report`). `check` and `run` share one path, [`prepare`]: compile the
//! script (or read a plan), load its FMUs, print the timing warnings.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

mod export;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
mod isolate;
mod merge;
mod recover;

use dipc_runfiles::McapOptions;
use dipc_runner::exec::{execute_loaded, ExecOptions, Progress};
use fmi2_import::{Fmu, InstantiateOptions};

mod check;
mod info;
mod simulate;
mod table;

/// One rule for every command (docs/runner.md, "Exit codes"); `dipc --help` prints it.
const EXIT_CODES: &str = "\
Exit codes (every command):
  0    done: every run completed and every expectation holds
  1    it ran, and found a failure: a run failed, crashed or timed out, an expectation is not
       met (run, simulate); files not formatted (fmt --check); problems found (validate)
  2    the input is wrong, nothing ran: a script, plan, FMU, file or option refused, or a
       configuration refused at initialization (check, run)
  130  interrupted (Ctrl-C); `dipc run` prints the `--resume` command that finishes the rest";

#[derive(Parser)]
#[command(
    name = "dipc",
    version,
    about = "Co-simulation runner for FMI 2.0 Co-Simulation FMUs: experiment scripts, MCAP logs, metrics, reports",
    after_help = EXIT_CODES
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
        /// Runs executed in parallel; 0 (the default) = one per core.
        #[arg(long, value_name = "N")]
        jobs: Option<usize>,
        /// Extra directories searched for FMUs named in the script (repeat the option, or join
        /// directories with `:`, `;` on Windows).
        #[arg(long = "fmu-path")]
        fmu_path: Vec<PathBuf>,
        /// Message encoding of the /fmu and /stimulus channels: `ros1` (binary, Foxglove and
        /// mcap-ros1-support decode it) or `json` (text, about twice the writing cost).
        #[arg(long = "mcap-encoding", default_value = "ros1")]
        mcap_encoding: dipc_runfiles::MessageEncoding,
        /// Chunk compression of the MCAP files: `zstd` (level 1), `lz4` or `none` (fastest to
        /// write, ~1.4x larger for float data).
        #[arg(long = "mcap-compression", default_value = "zstd")]
        mcap_compression: dipc_runfiles::ChunkCompression,
        /// Instantiate the FMUs with `loggingOn = true`: their debug messages go to each run's
        /// `/log` channel and into the message of a failed call (the last 1024 per instance).
        #[arg(long = "fmu-logging")]
        fmu_logging: bool,
        /// Run only shard K of N (0 ≤ K < N): the runs whose plan index i has i mod N = K
        /// (docs/cluster.md).
        #[arg(long)]
        shard: Option<dipc_plan::shard::Shard>,
        /// Skip the runs whose results in --out are complete (status ok, MCAP file finalized).
        #[arg(long)]
        resume: bool,
        /// Execute each run in a child process: a crashing FMU costs only its run (`crashed`).
        #[arg(long)]
        isolate: bool,
        /// With --isolate: kill a run's process after S seconds (`timed_out`).
        #[arg(long = "run-timeout", value_name = "S", requires = "isolate", value_parser = isolate::parse_timeout)]
        run_timeout: Option<f64>,
        /// Also write each run's logged values as CSV next to its MCAP file (its name with
        /// `.csv`, the format of `dipc export`); with `log none` there is none (a note says so).
        #[arg(long)]
        csv: bool,
        /// Between the runs of a sweep, reset (fmi2Reset) and reuse the instances of: `kit`
        /// (FMUs built by this project's export kit, whose reset is known to restore a new
        /// instance), `always` (every FMU: for FMUs whose reset you trust) or `never`.
        #[arg(long, default_value = "kit", value_name = "never|kit|always")]
        reuse: dipc_runner::exec::ReusePolicy,
    },
    /// Export a run's logged values from its MCAP file.
    Export {
        mcap: PathBuf,
        /// The CSV file to write: `time,<instance>.<variable>,…`, one row per logged point (the
        /// FMI Cross-Check `_out.csv` style; Reals exact).
        #[arg(long)]
        csv: PathBuf,
        /// Only the variables whose `instance.variable` matches one of these patterns (`*`, `?`).
        #[arg(long, num_args = 1..)]
        variables: Vec<String>,
    },
    /// Merge the results of the shards of one plan (`dipc run --shard`) into one directory.
    Merge {
        /// Shard output directories (or their <plan>.metrics.json files).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the merged <plan>.metrics.json and the MCAP files (hard links or copies) go.
        #[arg(long)]
        out: PathBuf,
    },
    /// Rebuild an MCAP file whose writer was killed as a valid, indexed file.
    Recover {
        file: PathBuf,
        /// Write the rebuilt file here instead of replacing FILE.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// (internal) One run of `dipc run --isolate`, in its own process.
    #[command(name = "__run-isolated", hide = true)]
    RunIsolated {
        plan: PathBuf,
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        index: usize,
        #[arg(long = "mcap-encoding", default_value = "ros1")]
        mcap_encoding: dipc_runfiles::MessageEncoding,
        #[arg(long = "mcap-compression", default_value = "zstd")]
        mcap_compression: dipc_runfiles::ChunkCompression,
        #[arg(long = "fmu-logging")]
        fmu_logging: bool,
    },
    /// Simulate one FMU as `fmpy simulate` does: its DefaultExperiment, inputs from a CSV file,
    /// start values; writes `<model>_out.csv`. The options become a script (--print-script).
    Simulate(simulate::Args),
    /// Check an experiment without running it: compile it, resolve every run against the FMUs,
    /// and initialize each distinct configuration and try its first communication step.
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
    /// Export one run as an SSP 1.0 archive (SystemStructure.ssd + the FMUs under resources/)
    /// for fmpy, OSP libcosim and OMSimulator; warns about what SSP cannot express.
    Ssp {
        exp: PathBuf,
        /// The archive to write (conventionally `NAME.ssp`).
        #[arg(long)]
        out: PathBuf,
        /// The run whose parameter values go into the SSD (needed when the plan has several).
        #[arg(long)]
        run: Option<String>,
        #[arg(long = "fmu-path")]
        fmu_path: Vec<PathBuf>,
    },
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
        fmu_search_path: search_path(fmu_path),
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

/// The FMU search path: each `--fmu-path` may hold several directories joined by the platform's
/// separator (`:` on Unix, `;` on Windows), like `PATH`.
fn search_path(args: &[PathBuf]) -> Vec<PathBuf> {
    args.iter()
        .flat_map(|a| std::env::split_paths(a).collect::<Vec<_>>())
        .filter(|p| !p.as_os_str().is_empty())
        .collect()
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
            shard,
            resume,
            isolate,
            run_timeout,
            csv,
            reuse,
        } => run(
            &exp,
            &out,
            quiet,
            csv,
            &fmu_path,
            isolate.then_some(run_timeout),
            ExecOptions {
                out_dir: Some(out.clone()),
                jobs: jobs_or_note(jobs),
                mcap: McapOptions {
                    encoding: mcap_encoding,
                    compression: mcap_compression,
                },
                instantiate: InstantiateOptions {
                    logging_on: fmu_logging,
                    ..Default::default()
                },
                shard,
                resume,
                reuse,
                ..Default::default()
            },
        ),
        Cmd::Merge { dirs, out } => merge::merge(&dirs, &out),
        Cmd::Recover { file, out } => recover::recover(&file, out.as_ref()),
        Cmd::RunIsolated {
            plan,
            out,
            index,
            mcap_encoding,
            mcap_compression,
            fmu_logging,
        } => isolate::child(
            &plan,
            &out,
            index,
            McapOptions {
                encoding: mcap_encoding,
                compression: mcap_compression,
            },
            fmu_logging,
        ),
        Cmd::Simulate(args) => simulate_fmu(&args),
        Cmd::Check { exp, fmu_path } => {
            let (plan, fmus) = prepare(&exp, &fmu_path)?;
            let problems = check::check(&plan, &fmus)?;
            if !problems.is_empty() {
                for p in &problems {
                    eprintln!("{p}");
                }
                eprintln!(
                    "{}: {} configuration(s) fail at initialization or their first step",
                    exp.display(),
                    problems.len()
                );
                // The input is wrong (exit 2), as `dipc run` would find before running.
                return Ok(std::process::ExitCode::from(2));
            }
            println!(
                "{}: ok ({}, {}, {} each; each configuration initialized and stepped once)",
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
            print!("{}", info::describe(&md));
            Ok(std::process::ExitCode::SUCCESS)
        }
        Cmd::Validate { fmu } => {
            // A missing file is a wrong input (2), not a problem found in an FMU (1).
            if !fmu.is_file() {
                bail!("cannot read the FMU `{}`: no such file", fmu.display());
            }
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
        Cmd::Export {
            mcap,
            csv,
            variables,
        } => {
            let (cols, rows) = export::export_csv(&mcap, &csv, &variables)?;
            eprintln!("wrote {} ({cols} columns, {rows} rows)", csv.display());
            Ok(std::process::ExitCode::SUCCESS)
        }
        Cmd::Ssp {
            exp,
            out,
            run,
            fmu_path,
        } => {
            let plan = load_plan(&exp, &fmu_path)?;
            let mut mds = BTreeMap::new();
            for i in &plan.instances {
                let md = fmi2_import::read_model_description(Path::new(&i.fmu))
                    .with_context(|| format!("instance `{}`", i.name))?;
                mds.insert(i.name.clone(), md);
            }
            let export = dipc_ssp::export(&plan, &mds, run.as_deref())?;
            dipc_ssp::write(&export, &out)?;
            if !export.dropped.is_empty() {
                eprintln!("warning: SSP 1.0 cannot express these parts of `{}`; the archive leaves them out (they are listed in its SystemStructure.ssd annotation):", plan.name);
                for d in &export.dropped {
                    eprintln!("  - {d}");
                }
            }
            println!("wrote {}", out.display());
            Ok(std::process::ExitCode::SUCCESS)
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
    csv: bool,
    fmu_path: &[PathBuf],
    isolated: Option<Option<f64>>,
    opts: ExecOptions,
) -> Result<std::process::ExitCode> {
    let (plan, fmus) = prepare(exp, fmu_path)?;
    // `log none` with --csv: said before the runs start, not after; the runs still go ahead, as
    // their metrics are what such a plan is for (tests/test_simulate.py holds this choice).
    let csv = csv && !csv_of_nothing(&plan, exp);
    let (code, report) = run_prepared(&plan, &fmus, out, quiet, csv, isolated, opts)
        .map_err(|e| at_the_script_line(&plan, e))?;
    if interrupted(&report) {
        eprintln!(
            "interrupted: {}; `{}` runs the rest",
            finished_of(&report),
            resume_command(std::env::args_os().skip(1), out)
        );
        return Ok(std::process::ExitCode::from(130));
    }
    Ok(code)
}

/// Every run failed in its setup because of a table's cell: said once, at the script's
/// `stimulus` line and the cell (`check::table_error_at_stimulus`); other errors as they are.
fn at_the_script_line(plan: &dipc_plan::Plan, e: anyhow::Error) -> anyhow::Error {
    if let Some(dipc_runner::exec::ExecError::Setup { source, .. }) = e.downcast_ref() {
        if let Some(located) = check::table_error_at_stimulus(plan, source) {
            return Diagnosed(located).into();
        }
    }
    e
}

/// A plan that logs nothing (`log none`) has nothing for --csv to export: say so (a note).
fn csv_of_nothing(plan: &dipc_plan::Plan, exp: &Path) -> bool {
    let nothing = plan.logging.output == dipc_plan::LogOutput::None;
    if nothing {
        eprintln!(
            "note: --csv: `{}` logs nothing (`log none`), so no CSV will be written; add a `log` \
             line naming the variables to get one",
            exp.display()
        );
    }
    nothing
}

/// `--jobs N` as `ExecOptions::jobs` (0 = one per core); an explicit 0 says what it means.
fn jobs_or_note(jobs: Option<usize>) -> usize {
    if jobs == Some(0) {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        eprintln!("note: --jobs 0 runs one run per core: {cores} at a time here");
    }
    jobs.unwrap_or(0)
}

/// `6 of 8 instances were an earlier run's, reset (--reuse)`: how much `--reuse` saved, so a
/// user (and the CLI test) can see the policy took effect; nothing when no instance was reused.
fn reuse_line(plan: &dipc_plan::Plan, report: &dipc_runner::exec::PlanReport) -> Option<String> {
    let reused: usize = report.runs.iter().map(|r| r.timing.instances_reused).sum();
    let executed = report
        .runs
        .iter()
        .filter(|r| r.timing.total_s() > 0.0)
        .count();
    (reused > 0).then(|| {
        format!(
            "{reused} of {} instances were an earlier run's, reset (--reuse)",
            executed * plan.instances.len()
        )
    })
}

/// Some run was stopped by Ctrl-C (or never started because of it).
fn interrupted(report: &dipc_runner::exec::PlanReport) -> bool {
    report
        .runs
        .iter()
        .any(|r| r.status == dipc_runner::exec::RunStatus::Interrupted)
}

/// `12 of 40 runs finished`: the runs that Ctrl-C did not stop, whatever their outcome.
fn finished_of(report: &dipc_runner::exec::PlanReport) -> String {
    let finished = report
        .runs
        .iter()
        .filter(|r| r.status != dipc_runner::exec::RunStatus::Interrupted)
        .count();
    let total = report.runs.len();
    format!(
        "{finished} of {total} run{} finished",
        if total == 1 { "" } else { "s" }
    )
}

/// The command that finishes an interrupted `dipc run`: its own arguments (the same experiment,
/// shard and options), with `--resume` and `--out DIR` added when they are missing, so that it
/// skips the runs that finished and writes into the same directory.
fn resume_command(args: impl Iterator<Item = std::ffi::OsString>, out: &Path) -> String {
    let mut words: Vec<String> = args.map(|a| a.to_string_lossy().into_owned()).collect();
    let given = |w: &[String], flag: &str| {
        w.iter()
            .any(|a| a == flag || a.starts_with(&format!("{flag}=")))
    };
    if !given(&words, "--resume") {
        words.push("--resume".into());
    }
    if !given(&words, "--out") {
        words.push("--out".into());
        words.push(out.display().to_string());
    }
    let quoted: Vec<String> = words.iter().map(|w| shell_quote(w)).collect();
    format!("dipc {}", quoted.join(" "))
}

/// `w` as one POSIX shell word: as it is when it holds only safe characters, else in single
/// quotes (a `'` inside becomes `'\''`).
fn shell_quote(w: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c);
    if !w.is_empty() && w.chars().all(safe) {
        w.to_string()
    } else {
        format!("'{}'", w.replace('\'', "'\\''"))
    }
}

/// `dipc simulate`: the options as a script in a scratch directory, run as `dipc run` runs it
/// (quietly), then the logged values as `<model>_out.csv` and, on request, the MCAP kept.
fn simulate_fmu(args: &simulate::Args) -> Result<std::process::ExitCode> {
    let fmu = std::path::absolute(&args.fmu)
        .with_context(|| format!("cannot find `{}`", args.fmu.display()))?;
    let md = fmi2_import::read_model_description(&fmu)
        .map_err(|e| anyhow::anyhow!("{}", fmi2_import::error_chain(&e)))
        .with_context(|| format!("cannot read `{}`", args.fmu.display()))?;
    let text = simulate::script(args, &fmu, &md)?;
    if args.print_script {
        print!("{text}");
        return Ok(std::process::ExitCode::SUCCESS);
    }
    for note in simulate::notes(args, &md)? {
        eprintln!("note: {note}");
    }
    let scratch = tempfile::Builder::new()
        .prefix("dipc-simulate-")
        .tempdir()
        .context("cannot create a scratch directory")?;
    let exp = scratch.path().join("simulate.dipc");
    std::fs::write(&exp, &text).with_context(|| format!("cannot write `{}`", exp.display()))?;
    let (plan, fmus) = prepare(&exp, &[])?;
    let out = scratch.path().join("out");
    let opts = ExecOptions {
        out_dir: Some(out.clone()),
        instantiate: InstantiateOptions {
            logging_on: args.fmu_logging,
            ..Default::default()
        },
        ..Default::default()
    };
    let isolated = args.isolate.then_some(None);
    let (code, report) = run_prepared(&plan, &fmus, &out, true, false, isolated, opts)?;
    if interrupted(&report) {
        eprintln!("interrupted: nothing written");
        return Ok(std::process::ExitCode::from(130));
    }
    let Some(mcap) = report.runs.first().and_then(|r| r.mcap.clone()) else {
        bail!("the run wrote no MCAP file (see the messages above)");
    };
    let csv = args
        .output_file
        .clone()
        .unwrap_or_else(|| simulate::default_output(&md));
    let (cols, rows) = export::export_bare_csv(&mcap, &csv)?;
    eprintln!("wrote {} ({cols} variables, {rows} rows)", csv.display());
    if let Some(png) = &args.plot {
        let channels = dipc_runfiles::read::read_fmu_channels_file(&mcap)?;
        let (files, left_out) = simulate::plot(&channels, &md, png)?;
        if !left_out.is_empty() {
            eprintln!("note: --plot left out {}", left_out.join(", "));
        }
        for f in files {
            eprintln!("wrote {}", f.display());
        }
    }
    if let Some(keep) = &args.mcap {
        std::fs::copy(&mcap, keep).with_context(|| format!("cannot write `{}`", keep.display()))?;
        eprintln!("wrote {}", keep.display());
    }
    Ok(code)
}

/// `dipc run` once the plan is compiled and its FMUs loaded (also `dipc simulate`'s): execute,
/// write the metrics JSON, print the table and what failed; returns the exit code and the report.
fn run_prepared(
    plan: &dipc_plan::Plan,
    fmus: &BTreeMap<String, Fmu>,
    out: &Path,
    quiet: bool,
    csv: bool,
    isolated: Option<Option<f64>>,
    mut opts: ExecOptions,
) -> Result<(std::process::ExitCode, dipc_runner::exec::PlanReport)> {
    // --isolate: the children read the resolved plan from a file beside the results.
    let isolate_plan = match isolated {
        Some(timeout) => {
            std::fs::create_dir_all(out)
                .with_context(|| format!("cannot create `{}`", out.display()))?;
            let path = isolate::plan_file(out, plan);
            std::fs::write(&path, plan.to_json())
                .with_context(|| format!("cannot write `{}`", path.display()))?;
            opts.isolate = Some(isolate::isolation(&path, &opts, timeout)?);
            Some(path)
        }
        None => None,
    };
    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupt.clone();
        // A second Ctrl-C while finishing exits immediately.
        ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::Relaxed) {
                std::process::exit(130);
            }
            eprintln!(
                "\nstopping: each run ends after its current step and its files are written \
                 (Ctrl-C again exits at once)"
            );
        })
        .context("cannot install the Ctrl-C handler")?;
    }
    let progress = Progress::new(plan);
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
        let r = execute_loaded(plan, fmus, &opts, Some(&interrupt), Some(&progress));
        done.store(true, Ordering::Relaxed);
        r
    });
    if let Some(p) = isolate_plan {
        let _ = std::fs::remove_file(p);
    }
    let report = report?;
    let json_path = dipc_runner::out_dir::results_path(plan, out);
    let mut results = report.results();
    results.presentation = plan.presentation.clone();
    // Atomically: `--resume` after a kill must find the old file or the new one, never half.
    dipc_runner::out_dir::write_atomically(&json_path, &results.to_json())?;
    if !quiet {
        print!("{}", table::run_table(plan, &report));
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
    if csv {
        let mcaps: Vec<&Path> = report
            .runs
            .iter()
            .filter_map(|r| r.mcap.as_deref())
            .collect();
        export::export_runs(&mcaps)?;
    }
    let mut failed_expectations = 0;
    for e in &report.expectations {
        if !e.holds {
            failed_expectations += 1;
            eprintln!(
                "expectation failed for {}: {} (actual {})",
                table::expectation_subject(e),
                e.text,
                table::expectation_actual(plan, e)
            );
        }
    }
    for r in &report.runs {
        match &r.status {
            dipc_runner::exec::RunStatus::Crashed(e) => eprintln!("run `{}` crashed: {e}", r.name),
            dipc_runner::exec::RunStatus::TimedOut(e) => {
                eprintln!("run `{}` timed out: {e}", r.name)
            }
            _ => {}
        }
    }
    if !quiet {
        if let Some(s) = &report.shard {
            println!(
                "shard {}/{}: {} of the plan's {} runs ({} resumed from earlier results)",
                s.index,
                s.count,
                report.runs.len(),
                s.plan_runs,
                report.resumed
            );
        } else if report.resumed > 0 {
            println!("{} run(s) resumed from earlier results", report.resumed);
        }
        if let Some(line) = reuse_line(plan, &report) {
            println!("{line}");
        }
        println!(
            "wrote {} and {} MCAP file(s) in {}",
            json_path.display(),
            report.runs.iter().filter(|r| r.mcap.is_some()).count(),
            out.display()
        );
    }
    if report.success() {
        Ok((std::process::ExitCode::SUCCESS, report))
    } else {
        if failed_expectations > 0 {
            eprintln!("{failed_expectations} expectation(s) not met");
        }
        Ok((std::process::ExitCode::from(1), report))
    }
}

#[cfg(test)]
mod tests {
    use super::{plan_summary, resume_command, search_path};
    use std::path::{Path, PathBuf};

    #[test]
    fn the_resume_command_adds_resume_and_out_and_quotes_for_a_shell() {
        let args = |a: &[&str]| {
            a.iter()
                .map(std::ffi::OsString::from)
                .collect::<Vec<_>>()
                .into_iter()
        };
        assert_eq!(
            resume_command(args(&["run", "x.dipc", "--shard", "1/4"]), Path::new("out")),
            "dipc run x.dipc --shard 1/4 --resume --out out"
        );
        assert_eq!(
            resume_command(
                args(&["run", "my exp.dipc", "--resume", "--out=it's"]),
                Path::new("it's")
            ),
            "dipc run 'my exp.dipc' --resume '--out=it'\\''s'"
        );
    }

    #[test]
    fn an_fmu_path_is_split_on_the_platform_separator() {
        let joined = std::env::join_paths(["/a/fmus", "/b"]).unwrap();
        let got = search_path(&[PathBuf::from(joined), PathBuf::from("/c")]);
        assert_eq!(
            got,
            [
                PathBuf::from("/a/fmus"),
                PathBuf::from("/b"),
                PathBuf::from("/c")
            ]
        );
    }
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
                tolerance: None,
            },
            logging: Logging {
                output: dipc_plan::LogOutput::Mcap,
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
