//! Shared test helpers: a description loader over the XML fixtures and paths to the examples.
#![allow(dead_code)]

use dipc_dsl::{CompileOptions, Diagnostics};
use std::path::{Path, PathBuf};

pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

pub fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples")
}

/// Reads `tests/fixtures/<stem>.xml` for any `<stem>.fmu`, so tests need no real archive.
pub fn load(path: &Path) -> Result<fmi2_md::ModelDescription, String> {
    let stem = path
        .file_stem()
        .ok_or("no file name")?
        .to_string_lossy()
        .into_owned();
    let xml = std::fs::read_to_string(fixtures().join(format!("{stem}.xml")))
        .map_err(|e| format!("no fixture for {stem}: {e}"))?;
    fmi2_md::ModelDescription::from_xml(&xml).map_err(|e| e.to_string())
}

pub fn options() -> CompileOptions<'static> {
    CompileOptions {
        fmu_search_path: vec![fixtures().join("fmu")],
        load_description: &load,
    }
}

/// The header every script in these tests starts with (FMUs found through the search path).
pub const HEADER: &str = "fmu plant = \"DipcPlant.fmu\"\nfmu ctrl = \"FlqgController.fmu\"\n";

/// Compile `HEADER + body` as `t.dipc` in the fixtures directory.
pub fn compile(body: &str) -> Result<dipc_plan::Plan, Diagnostics> {
    let text = format!("{HEADER}{body}");
    dipc_dsl::compile_str("t.dipc", &text, &fixtures(), &options())
}

pub fn errors(body: &str) -> Diagnostics {
    match compile(body) {
        Ok(p) => panic!("expected errors, got a plan: {}", p.to_json()),
        Err(d) => d,
    }
}

/// All `.dipc` files under `examples/` (recursively).
pub fn example_files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![examples()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "dipc") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}
