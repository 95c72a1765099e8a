//! Shared fixtures: a hand-written C FMU (`fmu/fmi2-import/tests/fixtures/lag_fmu.c`) compiled and zipped on the fly,
//! zip builders for broken archives, and a plan builder.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use dipc_plan::*;

pub mod counting;

/// The modelDescription of the `fixtures/lag_fmu.c` FMU (the importer's test FMU, shared with
/// `fmi2-import`'s doctest).
pub const LAG_XML: &str =
    include_str!("../../../fmu/fmi2-import/tests/fixtures/lag_modelDescription.xml");

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The DSL's modelDescription fixtures (kept equal to the packaged FMUs by `dsl_fixtures.rs`), so
/// the examples compile without built FMUs.
pub fn load_fixture(path: &Path) -> Result<fmi2_md::ModelDescription, String> {
    let stem = path.file_stem().ok_or("no file name")?.to_string_lossy();
    let xml = std::fs::read_to_string(root().join(format!("dsl/tests/fixtures/{stem}.xml")))
        .map_err(|e| format!("no fixture for {stem}: {e}"))?;
    fmi2_md::ModelDescription::from_xml(&xml).map_err(|e| e.to_string())
}

/// The options that compile the examples against [`load_fixture`].
pub fn fixture_options() -> dipc_dsl::CompileOptions<'static> {
    dipc_dsl::CompileOptions {
        fmu_search_path: vec![root().join("dsl/tests/fixtures/fmu")],
        load_description: &load_fixture,
    }
}

/// Every `*.dipc` under `examples/` (recursively), sorted.
pub fn example_scripts() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "dipc") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(&root().join("examples"), &mut out);
    out.sort();
    out
}

pub fn scratch_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("dipc-runner-tests");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Compile the C file `src` into the shared object `out` with `$CC` (default `cc`); panics with
/// the compiler's output on failure.
pub fn compile_so(src: &Path, out: &Path) {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let res = Command::new(&cc)
        .args([
            "-shared",
            "-fPIC",
            "-O2",
            "-ffp-contract=off",
            "-fvisibility=hidden",
            "-o",
        ])
        .arg(out)
        .arg(src)
        .arg("-lm")
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{cc}`: {e}"));
    assert!(
        res.status.success(),
        "compiling `{}` failed:\n{}",
        src.display(),
        String::from_utf8_lossy(&res.stderr)
    );
}

/// Compile `fixtures/lag_fmu.c` into a shared object (once per test binary).
pub fn lag_so() -> &'static Path {
    static SO: OnceLock<PathBuf> = OnceLock::new();
    SO.get_or_init(|| {
        let dir = tempfile::Builder::new()
            .prefix("lag-so-")
            .tempdir_in(scratch_dir())
            .unwrap()
            .keep();
        let so = dir.join("Lag.so");
        let src = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../fmu/fmi2-import/tests/fixtures/lag_fmu.c");
        compile_so(&src, &so);
        so
    })
}

/// Entries of a test archive.
pub enum Entry<'a> {
    File(&'a str, &'a [u8]),
    Symlink(&'a str, &'a str),
}

pub fn write_zip(path: &Path, entries: &[Entry<'_>]) {
    let f = std::fs::File::create(path).unwrap();
    let mut z = zip::ZipWriter::new(f);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    for e in entries {
        match e {
            Entry::File(name, data) => {
                z.start_file(*name, opts).unwrap();
                z.write_all(data).unwrap();
            }
            Entry::Symlink(name, target) => {
                z.add_symlink(*name, *target, opts).unwrap();
            }
        }
    }
    z.finish().unwrap();
}

/// A complete Lag FMU archive at a fresh path.
pub fn lag_fmu() -> PathBuf {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let so = std::fs::read(lag_so()).unwrap();
        let path = lag_so().with_file_name("Lag.fmu");
        write_zip(
            &path,
            &[
                Entry::File("modelDescription.xml", LAG_XML.as_bytes()),
                Entry::File("binaries/linux64/Lag.so", &so),
            ],
        );
        path
    })
    .clone()
}

pub fn var(instance: &str, variable: &str) -> VarRef {
    VarRef {
        instance: instance.into(),
        variable: variable.into(),
    }
}

/// Metric `name` of `kind` on `signal`, against reference 0 over the whole run.
pub fn metric(name: &str, signal: VarRef, kind: MetricKind) -> Metric {
    Metric {
        name: name.into(),
        signal,
        kind,
        reference: 0.0,
        window: None,
    }
}

pub fn real(instance: &str, variable: &str, x: f64) -> Assignment {
    Assignment {
        target: var(instance, variable),
        value: Value::Real(x),
    }
}

/// A plan over Lag instances named `names`, logging everything, one run `main`.
pub fn lag_plan(names: &[&str], stop: f64, step: f64) -> Plan {
    let fmu = lag_fmu().display().to_string();
    Plan {
        version: PLAN_VERSION,
        name: "lagtest".into(),
        source: Some(Source {
            path: "inline".into(),
            text: "// built by the test".into(),
        }),
        instances: names
            .iter()
            .map(|n| Instance {
                name: n.to_string(),
                fmu: fmu.clone(),
            })
            .collect(),
        parameters: vec![],
        connections: vec![],
        stimuli: vec![],
        events: vec![],
        simulation: Simulation {
            start: 0.0,
            stop,
            step,
            algorithm: Algorithm::GaussSeidel,
            tolerance: None,
        },
        logging: Logging {
            output: dipc_plan::LogOutput::Mcap,
            file: "{run}.mcap".into(),
            variables: vec![],
            decimation: 1,
        },
        metrics: vec![],
        expectations: vec![],
        runs: vec![Run::new("main", vec![])],
        presentation: Default::default(),
    }
}

/// Read every message of `topic` from an MCAP file, in file order, as a JSON object keyed `t`
/// (time) and by FMI name (through the channel's `fmi_variables`/`fields` metadata): JSON
/// messages re-keyed, ROS 1 messages decoded with their schema (a `/stimulus/<instance>`
/// message as `{"t": …, "<input>": {"value": …, "applied": …}}` in both encodings). The fixtures have no variable
/// named `t`, which this map could not hold next to the time (the runner itself can).
pub fn read_topic(path: &Path, topic: &str) -> Vec<(u64, serde_json::Value)> {
    let bytes = std::fs::read(path).unwrap();
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != topic {
            continue;
        }
        let list = |key: &str| -> Option<Vec<String>> {
            m.channel
                .metadata
                .get(key)
                .map(|s| serde_json::from_str(s).unwrap())
        };
        let fmi = list("fmi_variables");
        if let Some(names) = &fmi {
            assert!(
                !names.iter().any(|n| n == "t"),
                "read_topic: a variable named t"
            );
        }
        let value = match m.channel.message_encoding.as_str() {
            "json" => {
                let serde_json::Value::Object(obj) = serde_json::from_slice(&m.data).unwrap()
                else {
                    panic!("a JSON object on {topic}")
                };
                let rename: BTreeMap<String, String> = match (list("fields"), &fmi) {
                    (Some(keys), Some(names)) => keys.into_iter().zip(names.clone()).collect(),
                    _ => BTreeMap::new(),
                };
                let obj = obj
                    .into_iter()
                    .map(|(k, v)| (rename.get(&k).cloned().unwrap_or(k), v))
                    .collect();
                serde_json::Value::Object(obj)
            }
            "ros1" => {
                use dipc_runfiles::ros1::Layout;
                let schema = m
                    .channel
                    .schema
                    .as_ref()
                    .expect("a ros1 channel has a schema");
                assert_eq!(schema.encoding, "ros1msg");
                let layout = Layout::parse(std::str::from_utf8(&schema.data).unwrap()).unwrap();
                if !layout.has_strings {
                    assert_eq!(m.data.len(), layout.size, "message size of {topic}");
                }
                let mut obj = serde_json::Map::new();
                // `/stimulus/*`: `<input>.value`, `<input>.applied` per FMI name; decoded
                // into `{"<FMI name>": {"value": …, "applied": …}}` like the JSON messages.
                let fields = list("fields");
                for (i, (field, kind, _)) in layout.fields.iter().enumerate() {
                    if let Some((head, sub)) = field.split_once('.') {
                        let j = fields
                            .as_ref()
                            .unwrap()
                            .iter()
                            .position(|f| f == head)
                            .unwrap();
                        let name = fmi.as_ref().unwrap()[j].clone();
                        let x = layout.value(&m.data, i).unwrap();
                        obj.entry(name)
                            .or_insert_with(|| serde_json::json!({}))
                            .as_object_mut()
                            .unwrap()
                            .insert(sub.to_string(), serde_json::json!(x));
                        continue;
                    }
                    let key = match (&fmi, i) {
                        (Some(names), i) if i > 0 => names[i - 1].clone(),
                        _ => field.clone(),
                    };
                    if *kind == dipc_runner::master::Kind::Str {
                        let s = layout.string(&m.data, i).unwrap();
                        obj.insert(key, serde_json::json!(std::str::from_utf8(s).unwrap()));
                        continue;
                    }
                    let x = layout.value(&m.data, i).unwrap();
                    let v = match kind {
                        dipc_runner::master::Kind::Real => serde_json::json!(x),
                        dipc_runner::master::Kind::Int => serde_json::json!(x as i64),
                        dipc_runner::master::Kind::Bool => serde_json::json!(x != 0.0),
                        dipc_runner::master::Kind::Str => unreachable!("handled above"),
                    };
                    obj.insert(key, v);
                }
                serde_json::Value::Object(obj)
            }
            other => panic!("unexpected message encoding {other} on {topic}"),
        };
        out.push((m.log_time, value));
    }
    out
}

/// The product's FMUs' directory, `target/fmu` (built by `cargo xtask fmu`); panics with that
/// advice when an FMU is missing.
pub fn product_fmu_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu");
    assert!(
        d.join("DipcPlant.fmu").is_file() && d.join("FlqgController.fmu").is_file(),
        "{} lacks the FMUs: run `cargo xtask fmu` first (it builds them into target/fmu/)",
        d.display()
    );
    d.canonicalize().unwrap()
}

/// The product's plant FMU alone from `stop` s at 1 ms: a force step 0 → 1 N at 0.1 s, and the
/// metric `theta1_max` (max |θ1|).
pub fn plant_step_plan(stop: f64) -> Plan {
    let mut p = lag_plan(&["plant"], stop, 0.001);
    p.name = "plant_step".into();
    p.instances[0].fmu = product_fmu_dir()
        .join("DipcPlant.fmu")
        .display()
        .to_string();
    p.stimuli = vec![Stimulus {
        target: var("plant", "u"),
        signal: Signal::Step {
            time: 0.1,
            before: 0.0,
            after: 1.0,
        },
        mode: StimulusMode::Set,
    }];
    p.metrics = vec![metric(
        "theta1_max",
        var("plant", "theta1"),
        MetricKind::MaxAbs,
    )];
    p
}
