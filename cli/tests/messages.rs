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
