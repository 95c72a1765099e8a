//! `dipc-ssp`: one run of an experiment as an SSP 1.0 archive (System Structure and
//! Parameterization), the system description fmpy, OSP libcosim and OMSimulator read; `dipc ssp`
//! is its command line. [`export`] builds the archive's content from a resolved plan and the
//! FMUs' modelDescriptions, [`write`] zips it.
//!
//! The archive holds `SystemStructure.ssd` and the FMUs under `resources/`. The SSD has one
//! component per instance (its outputs and connected inputs as connectors, with units), the
//! connections,
//! the run's parameter values inline (`ssv:ParameterSet` per component), the units those use and
//! the default experiment (start, stop). SSP 1.0 has no place for the rest of an experiment:
//! [`Export::dropped`] lists each such part, `dipc ssp` prints the list as a warning and the SSD
//! repeats it in an annotation, so nothing is dropped silently.
//!
//! Code pairs (an Enumeration and its Integer code, `fmi2_md::codes`): the SSD sets the Integer
//! code only, so importers without Enumerations (libcosim) receive the setting too.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use anyhow::{bail, Context, Result};
use dipc_plan::{Algorithm, Plan, Value, VarRef};
use fmi2_md::{BaseType, Causality, ModelDescription, ScalarVariable};
use quick_xml::escape::escape;

/// Namespace of the annotation that carries what SSP 1.0 has no element for.
pub const DIPC_NS: &str = "https://github.com/dipc-fmu/ssp-annotation";

/// An SSP export of one run, before it is written.
pub struct Export {
    /// `SystemStructure.ssd`.
    pub ssd: String,
    /// `resources/<file name>` → the FMU archive on disk.
    pub resources: BTreeMap<String, std::path::PathBuf>,
    /// The parts of the experiment SSP 1.0 cannot express, one sentence each.
    pub dropped: Vec<String>,
}

/// The run `run` of `plan` (or its only run), with the instances' modelDescriptions.
pub fn export(
    plan: &Plan,
    mds: &BTreeMap<String, ModelDescription>,
    run: Option<&str>,
) -> Result<Export> {
    let run = match run {
        Some(name) => plan.runs.iter().find(|r| r.name == name).with_context(|| {
            format!(
                "the plan has no run `{name}`; its runs: {}",
                run_names(plan)
            )
        })?,
        None if plan.runs.len() == 1 => &plan.runs[0],
        None => bail!(
            "the plan has {} runs; choose one with --run NAME ({})",
            plan.runs.len(),
            run_names(plan)
        ),
    };
    // The run's parameter values: the base, then its overrides.
    let mut values: Vec<(VarRef, Value)> = Vec::new();
    for a in plan.parameters.iter().chain(&run.overrides) {
        match values.iter_mut().find(|(t, _)| *t == a.target) {
            Some(slot) => slot.1 = a.value.clone(),
            None => values.push((a.target.clone(), a.value.clone())),
        }
    }

    let mut resources = BTreeMap::new();
    let mut units: BTreeSet<(String, String)> = BTreeSet::new(); // (unit, instance defining it)
    let mut s = String::new();
    let name = escape(plan.name.as_str());
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="{name}" generationTool="dipc {}">"#,
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(s, r#"  <ssd:System name="{name}">"#);
    let _ = writeln!(s, "    <ssd:Elements>");
    for inst in &plan.instances {
        let md = mds
            .get(&inst.name)
            .with_context(|| format!("no modelDescription for `{}`", inst.name))?;
        let file = Path::new(&inst.fmu)
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_else(|| format!("{}.fmu", inst.name));
        let source = format!("resources/{file}");
        if let Some(prev) = resources.insert(source.clone(), inst.fmu.clone().into()) {
            if prev != Path::new(&inst.fmu) {
                bail!("two different FMUs are named `{file}`; SSP resources need distinct names");
            }
        }
        let _ = writeln!(
            s,
            r#"      <ssd:Component name="{}" type="application/x-fmu-sharedlibrary" source="{}">"#,
            escape(inst.name.as_str()),
            escape(source.as_str())
        );
        // Every output, and the inputs the plan connects: an input without a connection keeps
        // its start value, and listing it would mislead fmpy 0.3.32, whose simulate_ssp wires
        // an unconnected input connector to the source of the input before it.
        let connected = |v: &ScalarVariable| {
            plan.connections
                .iter()
                .any(|c| c.to.instance == inst.name && c.to.variable == v.name)
        };
        let connectors: Vec<&ScalarVariable> = md
            .variables()
            .iter()
            .filter(|v| match v.causality() {
                Causality::Output => true,
                Causality::Input => connected(v),
                _ => false,
            })
            .collect();
        if !connectors.is_empty() {
            let _ = writeln!(s, "        <ssd:Connectors>");
            for v in connectors {
                let kind = if v.causality() == Causality::Input {
                    "input"
                } else {
                    "output"
                };
                let ty = type_element(md, v, &inst.name, &mut units);
                let _ = writeln!(
                    s,
                    r#"          <ssd:Connector name="{}" kind="{kind}">{ty}</ssd:Connector>"#,
                    escape(v.name.as_str())
                );
            }
            let _ = writeln!(s, "        </ssd:Connectors>");
        }
        let params = parameter_lines(md, &inst.name, &values, &mut units)?;
        if !params.is_empty() {
            let _ = writeln!(s, "        <ssd:ParameterBindings>");
            let _ = writeln!(s, "          <ssd:ParameterBinding>");
            let _ = writeln!(s, "            <ssd:ParameterValues>");
            let _ = writeln!(
                s,
                r#"              <ssv:ParameterSet version="1.0" name="{}">"#,
                escape(run.name.as_str())
            );
            let _ = writeln!(s, "                <ssv:Parameters>");
            for p in params {
                let _ = writeln!(s, "                  {p}");
            }
            let _ = writeln!(s, "                </ssv:Parameters>");
            let _ = writeln!(s, "              </ssv:ParameterSet>");
            let _ = writeln!(s, "            </ssd:ParameterValues>");
            let _ = writeln!(s, "          </ssd:ParameterBinding>");
            let _ = writeln!(s, "        </ssd:ParameterBindings>");
        }
        let _ = writeln!(s, "      </ssd:Component>");
    }
    let _ = writeln!(s, "    </ssd:Elements>");
    let mut dropped = Vec::new();
    if !plan.connections.is_empty() {
        let _ = writeln!(s, "    <ssd:Connections>");
        for c in &plan.connections {
            let _ = writeln!(
                s,
                r#"      <ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}"/>"#,
                escape(c.from.instance.as_str()),
                escape(c.from.variable.as_str()),
                escape(c.to.instance.as_str()),
                escape(c.to.variable.as_str())
            );
            if c.gain != 1.0 || c.offset != 0.0 {
                dropped.push(format!(
                    "the gain {} and offset {} of the connection {} -> {} (SSP 1.0 connections have no transformation; connected as 1:1)",
                    c.gain, c.offset, c.from, c.to
                ));
            }
            if c.noise.is_some() {
                dropped.push(format!(
                    "the measurement noise on the connection {} -> {}",
                    c.from, c.to
                ));
            }
        }
        let _ = writeln!(s, "    </ssd:Connections>");
    }
    let _ = writeln!(s, "  </ssd:System>");
    if !units.is_empty() {
        let _ = writeln!(s, "  <ssd:Units>");
        let mut seen = BTreeSet::new();
        for (unit, inst) in &units {
            if !seen.insert(unit.clone()) {
                continue;
            }
            let _ = writeln!(s, "    {}", unit_element(&mds[inst], unit));
        }
        let _ = writeln!(s, "  </ssd:Units>");
    }
    let sim = &plan.simulation;
    let _ = writeln!(
        s,
        r#"  <ssd:DefaultExperiment startTime="{}" stopTime="{}"/>"#,
        sim.start, sim.stop
    );
    dropped.extend(plan_parts_ssp_lacks(plan));
    let algorithm = match sim.algorithm {
        Algorithm::GaussSeidel => "gauss_seidel",
        Algorithm::Jacobi => "jacobi",
    };
    let _ = writeln!(s, "  <ssd:Annotations>");
    let _ = writeln!(s, r#"    <ssc:Annotation type="org.dipc-fmu.experiment">"#);
    let _ = writeln!(
        s,
        r#"      <dipc:Experiment xmlns:dipc="{DIPC_NS}" plan="{name}" run="{}" stepSize="{}" algorithm="{algorithm}">"#,
        escape(run.name.as_str()),
        sim.step
    );
    for d in &dropped {
        let _ = writeln!(
            s,
            "        <dipc:NotExpressed>{}</dipc:NotExpressed>",
            escape(d.as_str())
        );
    }
    let _ = writeln!(s, "      </dipc:Experiment>");
    let _ = writeln!(s, "    </ssc:Annotation>");
    let _ = writeln!(s, "  </ssd:Annotations>");
    let _ = writeln!(s, "</ssd:SystemStructureDescription>");
    Ok(Export {
        ssd: s,
        resources,
        dropped,
    })
}

fn run_names(plan: &Plan) -> String {
    plan.runs
        .iter()
        .map(|r| r.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The parts of a plan that no SSP 1.0 element holds.
fn plan_parts_ssp_lacks(plan: &Plan) -> Vec<String> {
    let mut out = Vec::new();
    let sim = &plan.simulation;
    out.push(format!(
        "the communication step {} s (SSP 1.0's DefaultExperiment has start and stop only; give the step to the importer)",
        sim.step
    ));
    if let Some(tol) = sim.tolerance {
        out.push(format!(
            "the tolerance {tol} (SSP 1.0's DefaultExperiment has none; give it to the importer)"
        ));
    }
    if sim.algorithm == Algorithm::GaussSeidel {
        out.push(
            "the Gauss-Seidel master algorithm (SSP 1.0 names none; fmpy and libcosim step all components in parallel, as `using jacobi`)"
                .into(),
        );
    }
    for st in &plan.stimuli {
        out.push(format!("the stimulus on {}", st.target));
    }
    for e in &plan.events {
        let op = match e.action {
            dipc_plan::EventAction::Set => "=",
            dipc_plan::EventAction::Add => "+=",
        };
        let when = match &e.when {
            dipc_plan::EventTimes::At(ts) => {
                let ts: Vec<String> = ts.iter().map(|t| format!("{t} s")).collect();
                format!("at {}", ts.join(", "))
            }
            dipc_plan::EventTimes::Every { first, period } => {
                format!("every {period} s from {first} s")
            }
        };
        out.push(format!(
            "the event {} {op} {} (SI units) {when}",
            e.target, e.value
        ));
    }
    if !plan.metrics.is_empty() {
        let names: Vec<&str> = plan.metrics.iter().map(|m| m.name.as_str()).collect();
        out.push(format!("the metrics {}", names.join(", ")));
    }
    if !plan.expectations.is_empty() {
        out.push(format!(
            "{} expectation(s) on the metrics",
            plan.expectations.len()
        ));
    }
    out.push("the logging selection and the MCAP files (each tool records its own results)".into());
    out
}

/// The `ssc:` type element of a connector (empty for an Enumeration: SSP would need the type's
/// items, and the type is optional; the importer takes the FMU's).
fn type_element(
    md: &ModelDescription,
    v: &ScalarVariable,
    inst: &str,
    units: &mut BTreeSet<(String, String)>,
) -> String {
    match v.base_type() {
        Some(BaseType::Real) => match v.unit(md) {
            Some(u) => {
                units.insert((u.to_string(), inst.to_string()));
                format!(r#"<ssc:Real unit="{}"/>"#, escape(u))
            }
            None => "<ssc:Real/>".into(),
        },
        Some(BaseType::Integer) => "<ssc:Integer/>".into(),
        Some(BaseType::Boolean) => "<ssc:Boolean/>".into(),
        Some(BaseType::String) => "<ssc:String/>".into(),
        Some(BaseType::Enumeration) | None => String::new(),
    }
}

/// `ssv:Parameter` elements of one instance. A code pair is written once, as its Integer code.
fn parameter_lines(
    md: &ModelDescription,
    inst: &str,
    values: &[(VarRef, Value)],
    units: &mut BTreeSet<(String, String)>,
) -> Result<Vec<String>> {
    let mut out = Vec::new();
    let mut written = BTreeSet::new();
    for (target, value) in values.iter().filter(|(t, _)| t.instance == inst) {
        let sv = md
            .variable(&target.variable)
            .with_context(|| format!("`{target}` is not a variable of its FMU"))?;
        let (name, sv) = match md.code_pair_of(&sv.name) {
            Some(p) => (p.code.name.as_str(), p.code),
            None => (sv.name.as_str(), sv),
        };
        if !written.insert(name.to_string()) {
            continue;
        }
        let el = match (sv.base_type(), value) {
            (Some(BaseType::Real), Value::Real(x)) => match sv.unit(md) {
                Some(u) => {
                    units.insert((u.to_string(), inst.to_string()));
                    format!(r#"<ssv:Real value="{x}" unit="{}"/>"#, escape(u))
                }
                None => format!(r#"<ssv:Real value="{x}"/>"#),
            },
            (Some(BaseType::Integer), Value::Integer(i)) => {
                format!(r#"<ssv:Integer value="{i}"/>"#)
            }
            (Some(BaseType::Boolean), Value::Boolean(b)) => {
                format!(r#"<ssv:Boolean value="{b}"/>"#)
            }
            (Some(BaseType::String), Value::String(t)) => {
                format!(r#"<ssv:String value="{}"/>"#, escape(t.as_str()))
            }
            (Some(BaseType::Enumeration), Value::Integer(i)) => {
                let item = sv
                    .enumeration
                    .as_ref()
                    .and_then(|e| md.simple_type(&e.declared_type))
                    .and_then(|t| t.enumeration.as_ref())
                    .and_then(|e| e.items.iter().find(|it| it.value == *i))
                    .with_context(|| format!("{i} is no item of `{target}`"))?;
                format!(
                    r#"<ssv:Enumeration value="{}"/>"#,
                    escape(item.name.as_str())
                )
            }
            (t, v) => bail!("`{target}` is {t:?} but the plan gives it {v:?}"),
        };
        out.push(format!(
            r#"<ssv:Parameter name="{}">{el}</ssv:Parameter>"#,
            escape(name)
        ));
    }
    Ok(out)
}

/// `ssc:Unit` from the FMU's unit definition (the same SI exponents, factor and offset).
fn unit_element(md: &ModelDescription, unit: &str) -> String {
    let base = md
        .unit_definitions
        .as_ref()
        .and_then(|d| d.units.iter().find(|u| u.name == unit))
        .and_then(|u| u.base_unit.as_ref());
    let mut attrs = String::new();
    if let Some(b) = base {
        for (k, v) in [
            ("kg", b.kg),
            ("m", b.m),
            ("s", b.s),
            ("A", b.a),
            ("K", b.k),
            ("mol", b.mol),
            ("cd", b.cd),
            ("rad", b.rad),
        ] {
            if let Some(v) = v.filter(|v| *v != 0) {
                let _ = write!(attrs, r#" {k}="{v}""#);
            }
        }
        if let Some(f) = b.factor {
            let _ = write!(attrs, r#" factor="{f}""#);
        }
        if let Some(o) = b.offset {
            let _ = write!(attrs, r#" offset="{o}""#);
        }
    }
    format!(
        r#"<ssc:Unit name="{}"><ssc:BaseUnit{attrs}/></ssc:Unit>"#,
        escape(unit)
    )
}

/// Write the archive: the SSD first, then the FMUs (stored: they are zip archives already).
pub fn write(export: &Export, out: &Path) -> Result<()> {
    use zip::write::SimpleFileOptions;
    let file =
        std::fs::File::create(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let deflated =
        SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let stored = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    zip.start_file("SystemStructure.ssd", deflated)?;
    zip.write_all(export.ssd.as_bytes())?;
    for (name, path) in &export.resources {
        let bytes = std::fs::read(path)
            .with_context(|| format!("cannot read the FMU `{}`", path.display()))?;
        zip.start_file(name.as_str(), stored)?;
        zip.write_all(&bytes)?;
    }
    zip.finish()
        .with_context(|| format!("cannot finish `{}`", out.display()))?;
    Ok(())
}
