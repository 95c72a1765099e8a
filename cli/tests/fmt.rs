//! `dipc fmt` follows rustfmt and black: in place by default, `--check` lists what is not
//! formatted (exit 1), `--stdout` prints, `-` formats stdin to stdout.

use std::io::Write;
use std::process::{Command, Stdio};

const MESSY: &str = "simulate   to 1 s step 1 ms\nset plant.m0=1+2*3 kg\n";
const CANONICAL: &str = "simulate to 1 s step 1 ms\nset plant.m0 = 1 + 2*3 kg\n";

fn dipc(args: &[&str], dir: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_dipc"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

#[test]
fn fmt_rewrites_files_in_place_and_says_which() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.dipc"), MESSY).unwrap();
    std::fs::write(dir.path().join("b.dipc"), CANONICAL).unwrap();
    let out = dipc(&["fmt", "a.dipc", "b.dipc"], dir.path());
    assert!(out.status.success());
    assert!(out.stdout.is_empty());
    assert_eq!(String::from_utf8_lossy(&out.stderr), "reformatted a.dipc\n");
    for f in ["a.dipc", "b.dipc"] {
        assert_eq!(
            std::fs::read_to_string(dir.path().join(f)).unwrap(),
            CANONICAL
        );
    }
}

#[test]
fn fmt_check_names_the_unformatted_files_exits_1_and_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.dipc"), MESSY).unwrap();
    std::fs::write(dir.path().join("b.dipc"), CANONICAL).unwrap();
    let out = dipc(&["fmt", "--check", "a.dipc", "b.dipc"], dir.path());
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("a.dipc: not formatted\n"), "{text}");
    assert!(!text.contains("b.dipc"), "{text}");
    assert_eq!(
        std::fs::read_to_string(dir.path().join("a.dipc")).unwrap(),
        MESSY
    );
    let out = dipc(&["fmt", "--check", "b.dipc"], dir.path());
    assert_eq!(out.status.code(), Some(0));
}

#[test]
fn fmt_stdout_prints_without_rewriting_and_dash_pipes_stdin() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.dipc"), MESSY).unwrap();
    let out = dipc(&["fmt", "--stdout", "a.dipc"], dir.path());
    assert!(out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout), CANONICAL);
    assert_eq!(
        std::fs::read_to_string(dir.path().join("a.dipc")).unwrap(),
        MESSY
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_dipc"))
        .args(["fmt", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(MESSY.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout), CANONICAL);
}

#[test]
fn fmt_of_a_script_with_a_syntax_error_names_it_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.dipc"), "simulate to\n").unwrap();
    let out = dipc(&["fmt", "bad.dipc"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.dipc:1:"), "{err}");
    assert!(err.contains("cannot format `bad.dipc`"), "{err}");
}
