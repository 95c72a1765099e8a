//! `dipc run --isolate`: each run in a child process, so that a third-party FMU that crashes the
//! process (SIGSEGV, abort) or hangs costs only its own run.
//!
//! The parent re-executes a program (the `dipc` binary itself, with a hidden subcommand that the
//! CLI supplies in [`Isolation::args`]) once per run with `--index I` appended; the child loads
//! the plan and its FMUs, executes run `I` with [`crate::exec::execute_single`] (writing its MCAP
//! file as usual) and prints the run's `RunResult` as one JSON line on stdout. The parent waits
//! for it, polling so that it can kill the child after [`Isolation::timeout`]. A child that dies
//! of a signal is reported `crashed` (with the signal's name), one killed after the timeout
//! `timed_out`; either way its MCAP file, if the run had started one, is left unfinalized and is
//! not reported as the run's file (`dipc recover` rebuilds what it holds). The other runs go on.
//! Costs per run: one process start and loading the FMUs again (unzip + dlopen), milliseconds.

use std::ffi::OsString;
use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, ExitStatus, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use dipc_plan::results::RunResult;
use dipc_plan::Plan;

use crate::outcome::{RunReport, RunStatus};

/// How to start a run's child process.
#[derive(Debug, Clone)]
pub struct Isolation {
    /// The program (normally `std::env::current_exe()`).
    pub program: PathBuf,
    /// Its arguments before `--index I`.
    pub args: Vec<OsString>,
    /// Kill a run's process after this long (`None`: wait for it).
    pub timeout: Option<Duration>,
}

/// Run plan run `index` in a child process; never fails (a failed child is a failed run).
pub(crate) fn run_in_child(
    plan: &Plan,
    index: usize,
    iso: &Isolation,
    out_dir: Option<&std::path::Path>,
    interrupt: Option<&AtomicBool>,
) -> RunReport {
    let run = &plan.runs[index];
    let not_run = |status: RunStatus| {
        let why = format!("run {}", status.label());
        RunReport {
            name: run.name.clone(),
            labels: run.labels.clone(),
            status,
            metrics: plan
                .metrics
                .iter()
                .map(|m| (m.name.clone(), Err(why.clone())))
                .collect(),
            mcap: None,
            trace: None,
            timing: Default::default(),
        }
    };
    if interrupt.is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
        return not_run(RunStatus::Interrupted);
    }
    let mut child = match Command::new(&iso.program)
        .args(&iso.args)
        .arg("--index")
        .arg(index.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => {
            return not_run(RunStatus::Failed(format!(
                "cannot start `{}` for the run: {e}",
                iso.program.display()
            )))
        }
    };
    // Read stdout on a thread so that a child writing more than a pipe holds cannot block.
    let mut stdout = child.stdout.take().expect("piped stdout");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stdout.read_to_string(&mut s);
        s
    });
    let started = Instant::now();
    let mut pause = Duration::from_millis(2);
    let (status, timed_out) = loop {
        match child.try_wait() {
            Ok(Some(st)) => break (Ok(st), false),
            Ok(None) => {}
            Err(e) => break (Err(e), false),
        }
        if iso.timeout.is_some_and(|t| started.elapsed() >= t) {
            let _ = child.kill();
            break (child.wait(), true);
        }
        std::thread::sleep(pause);
        pause = (pause * 2).min(Duration::from_millis(50));
    };
    let out = reader.join().unwrap_or_default();
    let partial = out_dir
        .map(|d| d.join(plan.mcap_file_name(run)))
        .filter(|p| p.is_file());
    let left = |what: String| match &partial {
        Some(p) => format!(
            "{what}; its unfinished MCAP file `{}` holds the data up to then (`dipc recover` \
             makes it readable)",
            p.display()
        ),
        None => what,
    };
    if timed_out {
        let t = iso.timeout.unwrap_or_default().as_secs_f64();
        return not_run(RunStatus::TimedOut(left(format!(
            "no result after {t} s (--run-timeout): the run's process was killed"
        ))));
    }
    let status: ExitStatus = match status {
        Ok(s) => s,
        Err(e) => {
            return not_run(RunStatus::Failed(format!(
                "waiting for the run's process: {e}"
            )))
        }
    };
    if let Some(sig) = signal_of(status) {
        return not_run(RunStatus::Crashed(left(format!(
            "the run's process died of signal {sig} ({})",
            signal_name(sig)
        ))));
    }
    let result = out
        .lines()
        .rev()
        .find_map(|l| serde_json::from_str::<RunResult>(l).ok())
        .filter(|r| r.name == run.name);
    match result {
        Some(r) => RunReport::from_result(plan, r),
        None => not_run(RunStatus::Failed(left(format!(
            "the run's process ended ({status}) without a result"
        )))),
    }
}

#[cfg(unix)]
fn signal_of(status: ExitStatus) -> Option<i32> {
    use std::os::unix::process::ExitStatusExt;
    status.signal()
}

#[cfg(not(unix))]
fn signal_of(_: ExitStatus) -> Option<i32> {
    None
}

/// The name of a Linux signal number (those a crashing or killed run dies of).
pub fn signal_name(sig: i32) -> &'static str {
    match sig {
        1 => "SIGHUP",
        2 => "SIGINT",
        3 => "SIGQUIT",
        4 => "SIGILL",
        5 => "SIGTRAP",
        6 => "SIGABRT",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        13 => "SIGPIPE",
        15 => "SIGTERM",
        24 => "SIGXCPU",
        25 => "SIGXFSZ",
        31 => "SIGSYS",
        _ => "unknown signal",
    }
}
