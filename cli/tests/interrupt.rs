//! Ctrl-C during `dipc run`: the runs stop, the command says how many finished and prints the
//! `--resume` command that finishes the rest, and exits 130; that command then does.

#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn fmu_dir() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu");
    assert!(
        p.join("DipcPlant.fmu").is_file(),
        "run `cargo xtask fmu` first"
    );
    p.canonicalize().unwrap()
}

/// A closed-loop sweep of `seeds` seeds of `stop` seconds each, one MCAP per run.
fn sweep(dir: &Path, seeds: u32, stop: f64) -> PathBuf {
    let text = format!(
        "fmu plant = \"{p}/DipcPlant.fmu\"\nfmu ctrl = \"{p}/FlqgController.fmu\"\n\
         connect plant.theta* -> ctrl.y_theta* with noise snr 30 dB power 0.01 seed 3\n\
         connect ctrl.u -> plant.u\nset ctrl.estimator = hgo\nset plant.theta1_start = 10 deg\n\
         repeat seeds 1 .. {seeds}\nsimulate to {stop} s step 1 ms\n\
         log to \"{{run}}.mcap\" plant.theta1 ctrl.u\nmetric rmse_theta1 = rmse(plant.theta1)\n",
        p = fmu_dir().display()
    );
    let path = dir.join("sweep.dipc");
    std::fs::write(&path, text).unwrap();
    path
}

/// An MCAP file in `out` that its writer has finished (it ends with the MCAP magic).
fn some_run_finished(out: &Path) -> bool {
    let Ok(entries) = std::fs::read_dir(out) else {
        return false;
    };
    entries.flatten().any(|e| {
        e.path().extension().is_some_and(|x| x == "mcap")
            && std::fs::read(e.path()).is_ok_and(|b| b.ends_with(b"\x89MCAP0\r\n"))
    })
}

#[test]
fn ctrl_c_says_how_many_runs_finished_and_how_to_finish_the_rest() {
    let tmp = tempfile::tempdir().unwrap();
    sweep(tmp.path(), 40, 5.0);
    let out = tmp.path().join("res");
    let child = Command::new(env!("CARGO_BIN_EXE_dipc"))
        .current_dir(tmp.path())
        .args([
            "run",
            "sweep.dipc",
            "--jobs",
            "1",
            "--quiet",
            "--out",
            "res",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while !some_run_finished(&out) && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(50));
    }
    // SAFETY: kill(2) on the pid of a child this test started and has not yet waited for.
    let rc = unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    assert_eq!(rc, 0);
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(130), "{err}");

    let line = err
        .lines()
        .find(|l| l.starts_with("interrupted: "))
        .unwrap_or_else(|| panic!("no `interrupted:` line in {err}"));
    let finished: usize = line["interrupted: ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(line.contains(" of 40 runs finished; `dipc "), "{line}");
    assert!((1..40).contains(&finished), "{line}");
    let command = line.split('`').nth(1).unwrap();
    assert_eq!(
        command,
        "dipc run sweep.dipc --jobs 1 --quiet --out res --resume"
    );

    // The printed command, word for word, finishes the rest.
    let words: Vec<&str> = command.split(' ').skip(1).collect();
    let o = Command::new(env!("CARGO_BIN_EXE_dipc"))
        .current_dir(tmp.path())
        .args(&words)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(0), "{text}");
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.metrics.json")).unwrap())
            .unwrap();
    let runs = results["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 40);
    assert!(runs.iter().all(|r| r["status"] == "ok"), "{results}");
}
