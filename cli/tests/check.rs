//! `dipc check` end to end on the packaged FMUs (`cargo xtask fmu` builds them into target/fmu/).

use std::path::PathBuf;

fn plant_fmu() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu/DipcPlant.fmu");
    assert!(
        p.is_file(),
        "{} is missing: run `cargo xtask fmu` first (it builds the FMUs into target/fmu/)",
        p.display()
    );
    p.canonicalize().unwrap()
}

#[test]
fn dipc_check_warns_on_stderr_when_the_controller_steps_before_the_plant() {
    let fmus = plant_fmu().parent().unwrap().to_path_buf();
    let dir = tempfile::tempdir().unwrap();
    let script = |first: &str, second: &str| {
        format!(
            "fmu {first} = \"{}.fmu\"\nfmu {second} = \"{}.fmu\"\n\
             connect plant.theta* -> ctrl.y_theta*\nconnect plant.dtheta* -> ctrl.y_dtheta*\n\
             connect ctrl.u -> plant.u\nsimulate to 1 s step 1 ms\n",
            if first == "plant" {
                "DipcPlant"
            } else {
                "FlqgController"
            },
            if second == "plant" {
                "DipcPlant"
            } else {
                "FlqgController"
            },
        )
    };
    let check = |name: &str, text: String| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_dipc"))
            .arg("check")
            .arg(&path)
            .arg("--fmu-path")
            .arg(&fmus)
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
        String::from_utf8(out.stderr).unwrap()
    };
    assert_eq!(check("good.dipc", script("plant", "ctrl")), "");
    let err = check("swapped.dipc", script("ctrl", "plant"));
    assert!(
        err.starts_with("warning: FlqgController `ctrl` expects its measurements"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// `dipc check SCRIPT --fmu-path PATH`, with the script written to a temporary directory.
fn check_script(text: &str, fmu_path: &std::ffi::OsStr) -> std::process::Output {
    check_in(tempfile::tempdir().unwrap().path(), text, fmu_path)
}

/// `dipc check DIR/exp.dipc --fmu-path PATH`, the script written there first (beside the files it
/// includes).
fn check_in(dir: &std::path::Path, text: &str, fmu_path: &std::ffi::OsStr) -> std::process::Output {
    let path = dir.join("exp.dipc");
    std::fs::write(&path, text).unwrap();
    std::process::Command::new(env!("CARGO_BIN_EXE_dipc"))
        .arg("check")
        .arg(&path)
        .arg("--fmu-path")
        .arg(fmu_path)
        .output()
        .unwrap()
}

const LOOP: &str = "fmu plant = \"DipcPlant.fmu\"\nfmu ctrl = \"FlqgController.fmu\"\n\
    connect plant.theta* -> ctrl.y_theta*\nconnect plant.dtheta* -> ctrl.y_dtheta*\n\
    connect ctrl.u -> plant.u\n";

#[test]
fn dipc_check_reports_a_step_the_controller_refuses_at_the_simulate_line() {
    let fmus = plant_fmu().parent().unwrap().to_path_buf();
    // Ts = 1 ms by default: a 1.5 ms step passes the DSL but not the controller's first doStep.
    let out = check_script(
        &format!("{LOOP}simulate to 1.5 s step 1.5 ms\n"),
        fmus.as_os_str(),
    );
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    let first = err.lines().next().unwrap_or_default();
    assert!(
        first.ends_with(
            "exp.dipc:6:1: error: the first communication step (t = 0 s, step 0.0015 s) of run `main` fails: \
             fmi2DoStep of instance `ctrl` returned fmi2Error at t = 0 s; the FMU said:"
        ),
        "{err}"
    );
    assert!(
        err.contains("not a positive integer multiple of Ts = 0.001"),
        "{err}"
    );
    // The same loop at 2 ms (a multiple of Ts) is fine.
    let out = check_script(
        &format!("{LOOP}simulate to 1 s step 2 ms\n"),
        fmus.as_os_str(),
    );
    assert!(out.status.success(), "{out:?}");
}

#[test]
fn an_fmu_path_joins_directories_with_the_platform_separator() {
    let fmus = plant_fmu().parent().unwrap().to_path_buf();
    let empty = tempfile::tempdir().unwrap();
    let joined = std::env::join_paths([empty.path(), fmus.as_path()]).unwrap();
    let out = check_script(&format!("{LOOP}simulate to 1 s step 1 ms\n"), &joined);
    assert!(out.status.success(), "{out:?}");
}

#[test]
fn dipc_check_reports_a_refused_parameter_at_its_set_line() {
    let fmus = plant_fmu().parent().unwrap().to_path_buf();
    // R = 0 passes the DSL (a Real) but the controller's design refuses it.
    let out = check_script(
        &format!("{LOOP}set ctrl.Q1 = 1\nset ctrl.R = 0\nsimulate to 1 s step 1 ms\n"),
        fmus.as_os_str(),
    );
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.lines()
            .next()
            .unwrap_or_default()
            .contains("exp.dipc:7:1: error: run `main` cannot be initialized:"),
        "{err}"
    );
    assert!(err.contains("R must be finite and > 0"), "{err}");
}

#[test]
fn dipc_check_reports_a_refused_parameter_in_an_included_file_at_its_line_there() {
    let fmus = plant_fmu().parent().unwrap().to_path_buf();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("constants.dipc"),
        "# design weights\nset ctrl.Q1 = 1\n  set ctrl.R = 0\n",
    )
    .unwrap();
    let variant = "variant fine {\n  set ctrl.R = 0.5\n}\nvariant broken {\n  set ctrl.Q1 = 2\n  set ctrl.R = -1\n}\n";
    let out = check_in(
        dir.path(),
        &format!("{LOOP}include \"constants.dipc\"\n{variant}simulate to 1 s step 1 ms\n"),
        fmus.as_os_str(),
    );
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    // Run `broken` fails at its own `set ctrl.R` (line 12 of the script, inside the variant);
    // `fine` overrides the included R = 0 and initializes.
    let lines: Vec<&str> = err.lines().filter(|l| l.contains(": error: ")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(
        lines[0].contains("exp.dipc:12:3: error: run `broken` cannot be initialized:"),
        "{err}"
    );
    // Without variants, the included file's `set` is the culprit, at its line and column there.
    let out = check_in(
        dir.path(),
        &format!("{LOOP}include \"constants.dipc\"\nsimulate to 1 s step 1 ms\n"),
        fmus.as_os_str(),
    );
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.lines()
            .next()
            .unwrap_or_default()
            .contains("constants.dipc:3:3: error: run `main` cannot be initialized:"),
        "{err}"
    );
}

#[test]
fn a_bad_table_cell_is_said_once_at_its_stimulus_line_by_check_and_run() {
    let fmus = plant_fmu().parent().unwrap().to_path_buf();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("wind.csv"), "time,F\n0,1\n0.5,abc\n1,2\n").unwrap();
    let script = format!(
        "{LOOP}stimulus plant.F_dist = table(\"wind.csv\", column F)\n\
         variant A {{ set plant.theta1_start = 1 deg }}\n\
         variant B {{ set plant.theta1_start = 2 deg }}\nsimulate to 1 s step 1 ms\n"
    );
    let want = "exp.dipc:6:1: error: stimulus `plant.F_dist`: the table `";
    let cell = "wind.csv:3:2`: the value `abc` is not a finite number";
    let out = check_in(dir.path(), &script, fmus.as_os_str());
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.matches(want).count(), 1, "said once: {err}");
    assert!(err.contains(cell), "{err}");
    // `dipc run`: the same place, once (not once per run), and no empty journal left behind.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dipc"))
        .current_dir(dir.path())
        .args(["run", "exp.dipc", "--out", "o", "--quiet", "--fmu-path"])
        .arg(fmus.as_os_str())
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.matches(want).count(), 1, "said once: {err}");
    assert!(err.contains(cell), "{err}");
    assert!(!dir.path().join("o/exp.runs.jsonl").exists(), "{err}");
}
