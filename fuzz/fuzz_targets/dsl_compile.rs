//! Fuzz target: any text as a DSL script, compiled to a plan (`dipc_dsl::compile_str`) against
//! fixed modelDescriptions (the DSL tests' fixtures, served by the loader; the FMU files are empty
//! placeholders the checker only finds) in a scratch directory that also holds the examples'
//! `common/*.dipc` includes and CSV tables.
//! Invariants: no panic, diagnostics render, and a plan the checker accepts passes the runner's
//! own `Plan::check` and survives the JSON contract (`to_json` → `from_json` gives it back).
#![no_main]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use dipc_dsl::CompileOptions;
use fmi2_md::ModelDescription;
use libfuzzer_sys::fuzz_target;

/// The fixture descriptions by FMU file stem.
const DESCRIPTIONS: [(&str, &str); 5] = [
    (
        "DipcPlant",
        include_str!("../../dsl/tests/fixtures/DipcPlant.xml"),
    ),
    (
        "FlqgController",
        include_str!("../../dsl/tests/fixtures/FlqgController.xml"),
    ),
    ("Gauge", include_str!("../../dsl/tests/fixtures/Gauge.xml")),
    (
        "Switch",
        include_str!("../../dsl/tests/fixtures/Switch.xml"),
    ),
    ("Tank", include_str!("../../dsl/tests/fixtures/Tank.xml")),
];

/// The examples' shared includes, so seeds taken from examples/ compile as they do there.
const COMMON: [(&str, &str); 6] = [
    ("fmus.dipc", include_str!("../../examples/common/fmus.dipc")),
    ("loop.dipc", include_str!("../../examples/common/loop.dipc")),
    (
        "paper_noise.dipc",
        include_str!("../../examples/common/paper_noise.dipc"),
    ),
    (
        "paper_setup.dipc",
        include_str!("../../examples/common/paper_setup.dipc"),
    ),
    (
        "robustness_noise.dipc",
        include_str!("../../examples/common/robustness_noise.dipc"),
    ),
    (
        "robustness_plant.dipc",
        include_str!("../../examples/common/robustness_plant.dipc"),
    ),
];

const TABLES: [(&str, &str); 2] = [
    ("wind.csv", include_str!("../../examples/features/wind.csv")),
    (
        "plant_inputs.csv",
        include_str!("../../examples/features/plant_inputs.csv"),
    ),
];

struct Scratch {
    /// The script's directory (`<scratch>/features`, beside `common/` as in examples/, and
    /// holding a `common/` too for the top-level examples).
    base: PathBuf,
    fmus: PathBuf,
    descriptions: Vec<(&'static str, ModelDescription)>,
}

fn scratch() -> &'static Scratch {
    static S: OnceLock<Scratch> = OnceLock::new();
    S.get_or_init(|| {
        // A fixed path, written afresh by every process (same contents, so parallel jobs agree):
        // libFuzzer exits without running destructors, so a `TempDir` would leak one per run.
        let dir = std::env::temp_dir().join("dipc-fuzz-compile");
        let write = |sub: &str, name: &str, text: &str| {
            let d = dir.join(sub);
            std::fs::create_dir_all(&d).expect("mkdir");
            std::fs::write(d.join(name), text).expect("write");
        };
        for (stem, _) in DESCRIPTIONS {
            write("fmu", &format!("{stem}.fmu"), "");
        }
        // `../common/` from examples/<dir>/ scripts, `common/` from examples/ itself.
        for (name, text) in COMMON {
            write("common", name, text);
            write("features/common", name, text);
        }
        for (name, text) in TABLES {
            write("features", name, text);
        }
        let descriptions = DESCRIPTIONS
            .iter()
            .map(|(stem, xml)| {
                (
                    *stem,
                    ModelDescription::from_xml(xml).expect("fixture reads"),
                )
            })
            .collect();
        Scratch {
            base: dir.join("features"),
            fmus: dir.join("fmu"),
            descriptions,
        }
    })
}

fn load(path: &Path) -> Result<ModelDescription, String> {
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    scratch()
        .descriptions
        .iter()
        .find(|(s, _)| *s == stem)
        .map(|(_, md)| md.clone())
        .ok_or_else(|| format!("no fixture for `{stem}`"))
}

/// Device and kernel files (`include "/dev/zero"`) would make the checker read forever; the fuzzer
/// is not meant to find that (see the report of issue 31), so such inputs are skipped.
fn names_special_files(text: &str) -> bool {
    ["dev/", "proc/", "sys/"].iter().any(|p| text.contains(p))
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if names_special_files(text) {
        return;
    }
    let s = scratch();
    let options = CompileOptions {
        fmu_search_path: vec![s.fmus.clone()],
        load_description: &load,
    };
    match dipc_dsl::compile_str("fuzz.dipc", text, &s.base, &options) {
        Err(diags) => {
            let _ = diags.to_string();
        }
        Ok(plan) => {
            if let Err(e) = plan.check() {
                panic!("the DSL accepted a plan the runner refuses: {e}\n--- script\n{text}");
            }
            let json = plan.to_json();
            match dipc_plan::Plan::from_json(&json) {
                Ok(back) => assert_eq!(back, plan, "the plan changed through JSON"),
                Err(e) => panic!("the plan's JSON does not read back: {e}\n--- script\n{text}"),
            }
        }
    }
});
