//! What `dipc` prints around the compiler's diagnostics: each once, without a second `error:`
//! in front; a missing script is just that; counts agree with their nouns.

use std::path::PathBuf;
use std::process::Command;

fn dipc(args: &[&str], dir: &std::path::Path) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dipc"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_diagnostic_is_printed_as_the_compiler_renders_it_without_a_second_prefix() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("x.dipc"), "simulate to 1 s\nset a.b := 1\n").unwrap();
    let (code, _, err) = dipc(&["check", "x.dipc"], dir.path());
    assert_eq!(code, Some(2));
    assert!(err.starts_with("x.dipc:2:9: error: expected `=`"), "{err}");
    assert!(!err.contains("error: x.dipc"), "{err}");
    assert!(
        err.ends_with("fix it and run `dipc check` again\n"),
        "{err}"
    );
}

#[test]
fn a_missing_script_is_reported_as_missing_and_nothing_else() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = dipc(&["run", "nope.dipc"], dir.path());
    assert_eq!(code, Some(2));
    assert_eq!(
        err,
        "error: cannot read the script `nope.dipc`: no such file\n"
    );
}

#[test]
fn check_counts_one_instance_in_the_singular() {
    let fmu = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/DipcPlant.fmu");
    assert!(fmu.is_file(), "run `cargo xtask fmu` first");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("one.dipc"),
        format!(
            "fmu plant = \"{}\"\nsimulate to 1 s step 0.5 s\n",
            fmu.canonicalize().unwrap().display()
        ),
    )
    .unwrap();
    let (code, out, err) = dipc(&["check", "one.dipc"], dir.path());
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        out,
        "one.dipc: ok (1 instance, 1 run, 2 steps each; each configuration initialized and stepped once)\n"
    );
}

fn fmu_dir() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu");
    assert!(
        p.join("DipcPlant.fmu").is_file(),
        "run `cargo xtask fmu` first"
    );
    p.canonicalize().unwrap()
}

/// A one-run plant script in `dir` logging two variables (`log` line replaceable).
fn plant_script(dir: &std::path::Path, name: &str, log: &str) -> String {
    let text = format!(
        "fmu plant = \"{}/DipcPlant.fmu\"\nsimulate to 0.5 s step 1 ms\n{log}\n",
        fmu_dir().display()
    );
    std::fs::write(dir.join(name), text).unwrap();
    name.to_string()
}

/// One wrong input for each command, and the exit code the rule in `dipc --help` gives it: 2
/// when the input is wrong (clap's own usage errors are 2 too).
#[test]
fn every_command_exits_2_when_its_input_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("bad.dipc"), "simulate to 1 s\nset a.b := 1\n").unwrap();
    std::fs::write(d.join("not.mcap"), "plain text").unwrap();
    std::fs::create_dir(d.join("empty")).unwrap();
    // The controller refuses R = 0 at initialization: `check` finds the input wrong.
    let f = fmu_dir();
    std::fs::write(
        d.join("refused.dipc"),
        format!(
            "fmu plant = \"{p}/DipcPlant.fmu\"\nfmu ctrl = \"{p}/FlqgController.fmu\"\n\
             connect plant.theta* -> ctrl.y_theta*\nconnect plant.dtheta* -> ctrl.y_dtheta*\n\
             connect ctrl.u -> plant.u\nset ctrl.Q1 = 1\nset ctrl.R = 0\n\
             simulate to 1 s step 1 ms\n",
            p = f.display()
        ),
    )
    .unwrap();
    let cases: &[&[&str]] = &[
        &["run", "bad.dipc"],
        &["run", "bad.dipc", "--jobs", "many"],
        &["simulate", "nope.fmu"],
        &["merge", "empty", "--out", "m"],
        &["report", "nope"],
        &["export", "nope.mcap", "--csv", "x.csv"],
        &["recover", "not.mcap"],
        &["check", "bad.dipc"],
        &["check", "refused.dipc"],
        &["plan", "bad.dipc"],
        &["fmt", "bad.dipc"],
        &["info", "nope.fmu"],
        &["validate", "nope.fmu"],
    ];
    for args in cases {
        let (code, _, err) = dipc(args, d);
        assert_eq!(code, Some(2), "dipc {}: {err}", args.join(" "));
    }
}

#[test]
fn the_help_states_the_exit_codes() {
    let (code, out, _) = dipc(&["--help"], std::path::Path::new("."));
    assert_eq!(code, Some(0));
    for line in ["Exit codes", "  1 ", "  2 ", "  130 "] {
        assert!(out.contains(line), "{line:?} in {out}");
    }
    let (_, out, _) = dipc(&["run", "--help"], std::path::Path::new("."));
    assert!(out.contains("0 (the default) = one per core"), "{out}");
}

#[test]
fn jobs_0_says_that_it_means_one_per_core() {
    let dir = tempfile::tempdir().unwrap();
    let s = plant_script(dir.path(), "p.dipc", "log plant.theta1");
    let (code, _, err) = dipc(&["run", &s, "--quiet", "--jobs", "0"], dir.path());
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("note: --jobs 0 runs one run per core: "),
        "{err}"
    );
}

/// `log none` leaves --csv nothing to export: said before the runs (which still run for their
/// metrics), once, and no CSV appears.
#[test]
fn csv_with_log_none_says_so_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let s = plant_script(
        dir.path(),
        "n.dipc",
        "log none\nmetric m = max_abs(plant.theta1)",
    );
    let (code, _, err) = dipc(&["run", &s, "--quiet", "--csv"], dir.path());
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.starts_with(
            "note: --csv: `n.dipc` logs nothing (`log none`), so no CSV will be written; add a \
             `log` line naming the variables to get one\n"
        ),
        "{err}"
    );
    assert_eq!(err.matches("note: --csv").count(), 1, "{err}");
    assert!(
        dir.path().join("out/n.metrics.json").is_file(),
        "the run ran"
    );
}

/// Export's refusals point the way out: the pattern that matched nothing with what is logged,
/// and `dipc recover` for a file cut short; `recover --out` of an intact file still writes it.
#[test]
fn export_and_recover_say_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = plant_script(d, "e.dipc", "log plant.theta1 plant.theta2");
    let (code, _, err) = dipc(&["run", &s, "--quiet"], d);
    assert_eq!(code, Some(0), "{err}");
    let mcap = d.join("out/e.mcap");
    assert!(mcap.is_file(), "{err}");
    let (code, _, err) = dipc(
        &[
            "export",
            "out/e.mcap",
            "--csv",
            "x.csv",
            "--variables",
            "plant.theta1",
            "plant.omega",
        ],
        d,
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(
            "no logged variable matches plant.omega; logged are: plant.theta1, plant.theta2"
        ),
        "{err}"
    );
    assert!(!d.join("x.csv").exists());

    let (code, out, err) = dipc(&["recover", "out/e.mcap", "--out", "copy.mcap"], d);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("nothing to do"), "{out}");
    assert!(out.contains("copied it unchanged to copy.mcap"), "{out}");
    assert_eq!(
        std::fs::read(d.join("copy.mcap")).unwrap(),
        std::fs::read(&mcap).unwrap()
    );

    let bytes = std::fs::read(&mcap).unwrap();
    std::fs::write(d.join("cut.mcap"), &bytes[..bytes.len() / 2]).unwrap();
    let (code, _, err) = dipc(&["export", "cut.mcap", "--csv", "y.csv"], d);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("run `dipc recover cut.mcap`"), "{err}");
}
