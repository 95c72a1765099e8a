//! The peer masters of the bench: fmpy's `FMU2Slave` in a Python loop (`bench/fmpy_loop.py`),
//! OSP libcosim's C++ fixed-step master through libcosimpy (`bench/libcosim_loop.py`, with or
//! without its file observer) and Ecos's C++ master through ecospy (`bench/ecos_loop.py`: no
//! logging, its CSV writer, or each FMU in a `proxyfmu` process). Each script drives the same two
//! FMUs over the same closed loop with the project's Python and prints one JSON report (tool
//! version, Python version, per-trial wall time of the step loop, and what it checked of the
//! loop's result); [`run`] starts it and [`parse_report`] reads it.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Why a peer baseline did not produce numbers (the bench reports it and goes on).
#[derive(Debug, thiserror::Error)]
pub enum PeerError {
    #[error("no Python found (looked for {0}); pass --python")]
    NoPython(String),
    #[error("skipped: {0}")]
    Skipped(String),
    #[error("cannot run {python}: {source}")]
    Spawn {
        python: String,
        source: std::io::Error,
    },
    #[error("{script} failed ({status}): {stderr}")]
    Failed {
        script: String,
        status: String,
        stderr: String,
    },
    #[error("the script printed something that is not its JSON report: {0}")]
    BadOutput(String),
}

/// What a peer script reported.
#[derive(Debug, Clone)]
pub struct PeerTiming {
    pub python: PathBuf,
    /// The version of the peer tool (fmpy, libcosimpy).
    pub tool_version: String,
    pub python_version: String,
    /// Wall seconds of the step loop, one per trial.
    pub wall_s: Vec<f64>,
    pub steps: u64,
    /// What the script verified about the loop's result (`bench/ecos_loop.py` compares the final
    /// state with a reference loop), when it says.
    pub check: Option<String>,
}

/// `explicit`, else `<workspace>/.venv/bin/python` (the venv tests/run_python.sh creates).
pub fn find_python(workspace: &Path, explicit: Option<&Path>) -> Result<PathBuf, PeerError> {
    if let Some(p) = explicit {
        return Ok(p.to_path_buf());
    }
    let venv = workspace.join(".venv/bin/python");
    if venv.is_file() {
        Ok(venv)
    } else {
        Err(PeerError::NoPython(venv.display().to_string()))
    }
}

/// Parse the script's JSON report.
pub fn parse_report(python: &Path, stdout: &str) -> Result<PeerTiming, PeerError> {
    let line = stdout
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('{'));
    let v: serde_json::Value = line
        .and_then(|l| serde_json::from_str(l).ok())
        .ok_or_else(|| PeerError::BadOutput(stdout.chars().take(300).collect()))?;
    if let Some(why) = v.get("skipped").and_then(|s| s.as_str()) {
        return Err(PeerError::Skipped(why.to_string()));
    }
    let bad = || PeerError::BadOutput(v.to_string().chars().take(300).collect());
    let trials = v.get("trials").and_then(|t| t.as_array()).ok_or_else(bad)?;
    let wall_s = trials
        .iter()
        .map(|t| t.get("wall_s").and_then(|w| w.as_f64()))
        .collect::<Option<Vec<f64>>>()
        .filter(|w| !w.is_empty())
        .ok_or_else(bad)?;
    let steps = trials[0]
        .get("steps")
        .and_then(|s| s.as_u64())
        .ok_or_else(bad)?;
    let text = |k: &str| v.get(k).and_then(|s| s.as_str()).unwrap_or("?").to_string();
    Ok(PeerTiming {
        python: python.to_path_buf(),
        tool_version: text("version"),
        python_version: text("python"),
        wall_s,
        steps,
        check: v.get("check").and_then(|c| c.as_str()).map(str::to_string),
    })
}

/// A peer's command line beyond the loop's common arguments (e.g. `["--observer", "file"]`).
pub type ExtraArgs<'a> = &'a [&'a str];

/// Run a peer script `trials` times over `stop` seconds of the closed loop.
#[allow(clippy::too_many_arguments)]
pub fn run(
    python: &Path,
    script: &Path,
    plant: &Path,
    ctrl: &Path,
    stop: f64,
    step: f64,
    trials: usize,
    law: i32,
    estimator: i32,
    extra: ExtraArgs,
) -> Result<PeerTiming, PeerError> {
    let out = Command::new(python)
        .arg(script)
        .args(["--plant", &plant.display().to_string()])
        .args(["--ctrl", &ctrl.display().to_string()])
        .args(["--stop", &stop.to_string(), "--step", &step.to_string()])
        .args(["--trials", &trials.to_string()])
        .args([
            "--law",
            &law.to_string(),
            "--estimator",
            &estimator.to_string(),
        ])
        .args(extra)
        .output()
        .map_err(|e| PeerError::Spawn {
            python: python.display().to_string(),
            source: e,
        })?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let tail: Vec<&str> = stderr.lines().rev().take(6).collect();
        return Err(PeerError::Failed {
            script: script.display().to_string(),
            status: out.status.to_string(),
            stderr: tail.into_iter().rev().collect::<Vec<_>>().join("\n"),
        });
    }
    parse_report(python, &String::from_utf8_lossy(&out.stdout))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_with_trials_is_parsed() {
        let s = "noise\n{\"version\": \"0.3.20\", \"python\": \"3.12.1\", \"trials\": \
                 [{\"wall_s\": 1.5, \"steps\": 10000}, {\"wall_s\": 1.25, \"steps\": 10000}]}\n";
        let r = parse_report(Path::new("py"), s).unwrap();
        assert_eq!(r.wall_s, vec![1.5, 1.25]);
        assert_eq!(r.steps, 10_000);
        assert_eq!(r.tool_version, "0.3.20");
        assert_eq!(r.check, None);
    }

    #[test]
    fn the_check_a_script_reports_is_kept() {
        let s = "{\"version\": \"0.7.2\", \"check\": \"final theta = reference\", \
                 \"trials\": [{\"wall_s\": 0.02, \"steps\": 10000}]}";
        let r = parse_report(Path::new("py"), s).unwrap();
        assert_eq!(r.check.as_deref(), Some("final theta = reference"));
    }

    #[test]
    fn a_skip_report_is_a_skip_not_numbers() {
        let e = parse_report(Path::new("py"), "{\"skipped\": \"no fmpy\"}").unwrap_err();
        assert!(
            matches!(e, PeerError::Skipped(ref m) if m == "no fmpy"),
            "{e}"
        );
    }

    #[test]
    fn output_without_json_is_rejected() {
        assert!(matches!(
            parse_report(Path::new("py"), "Traceback ...").unwrap_err(),
            PeerError::BadOutput(_)
        ));
    }
}
