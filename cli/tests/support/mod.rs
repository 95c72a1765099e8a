//! What the CLI's end-to-end tests share: the packaged FMUs, running the `dipc` binary, reading
//! its output and the results it writes. Each test binary uses a part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `target/fmu`, where `cargo xtask fmu` puts DipcPlant.fmu and FlqgController.fmu.
pub fn fmu_dir() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu");
    assert!(
        p.join("DipcPlant.fmu").is_file(),
        "{}/DipcPlant.fmu is missing: run `cargo xtask fmu` first",
        p.display()
    );
    p.canonicalize().unwrap()
}

/// `dipc ARGS...` run in `cwd`.
pub fn dipc(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dipc"))
        .current_dir(cwd)
        .args(args)
        .output()
        .unwrap()
}

/// stdout then stderr, for messages and assertions.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A JSON file (results, plans).
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}
