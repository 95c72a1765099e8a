//! `schemas/plan.schema.json` describes what serde writes for a [`dipc_plan::Plan`]: a plan using
//! every variant validates, and broken plans do not. `schemas/results.schema.json` likewise
//! describes the `<plan>.metrics.json` the runner writes ([`dipc_plan::results::Results`]). The validator below implements the subset of
//! JSON Schema 2020-12 the schema uses (the Python suite checks it with `jsonschema` too).

mod common;

use common::*;
use dipc_plan::*;
use serde_json::{json, Value as J};

fn schema() -> J {
    schema_file("plan.schema.json")
}

fn schema_file(name: &str) -> J {
    let path = format!("{}/../schemas/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The keywords `validate` implements or (annotations) may ignore; any other keyword in the schema
/// is a test failure rather than a constraint silently not checked.
const KEYWORDS: &[&str] = &[
    "$schema",
    "$id",
    "$defs",
    "$ref",
    "title",
    "description",
    "type",
    "const",
    "enum",
    "minimum",
    "maximum",
    "exclusiveMinimum",
    "minLength",
    "minItems",
    "items",
    "properties",
    "required",
    "additionalProperties",
    "oneOf",
];

/// `x` compared with the bound `m`, exactly when both are integers (`u64::MAX` bounds do not
/// round through f64).
fn compare(x: &J, m: &J) -> Option<std::cmp::Ordering> {
    let int = |v: &J| {
        v.as_u64()
            .map(i128::from)
            .or_else(|| v.as_i64().map(i128::from))
    };
    match (int(x), int(m)) {
        (Some(a), Some(b)) => Some(a.cmp(&b)),
        _ => x.as_f64()?.partial_cmp(&m.as_f64()?),
    }
}

/// Errors of `v` against `s` (empty = valid).
fn validate(root: &J, s: &J, v: &J, at: &str, errs: &mut Vec<String>) {
    let Some(s) = s.as_object() else {
        panic!("schema at {at} is not an object: {s}")
    };
    if let Some(k) = s.keys().find(|k| !KEYWORDS.contains(&k.as_str())) {
        panic!("schema keyword `{k}` (at {at}) is not implemented by this validator");
    }
    if let Some(r) = s.get("$ref").and_then(J::as_str) {
        let name = r.strip_prefix("#/$defs/").expect("only local refs");
        validate(root, &root["$defs"][name], v, at, errs);
    }
    if let Some(t) = s.get("type") {
        let t = t
            .as_str()
            .unwrap_or_else(|| panic!("`type` at {at} is not a single type name: {t}"));
        let ok = match t {
            "object" => v.is_object(),
            "array" => v.is_array(),
            "string" => v.is_string(),
            "number" => v.is_number(),
            "integer" => v.is_u64() || v.is_i64(),
            "boolean" => v.is_boolean(),
            "null" => v.is_null(),
            other => panic!("type {other} not supported"),
        };
        if !ok {
            errs.push(format!("{at}: expected {t}, got {v}"));
            return;
        }
    }
    if let Some(c) = s.get("const") {
        if c != v {
            errs.push(format!("{at}: expected {c}, got {v}"));
        }
    }
    if let Some(e) = s.get("enum").and_then(J::as_array) {
        if !e.contains(v) {
            errs.push(format!("{at}: {v} not in {e:?}"));
        }
    }
    if v.is_number() {
        use std::cmp::Ordering::*;
        let bound = |key: &str| {
            s.get(key).map(|m| {
                assert!(m.is_number(), "`{key}` at {at} is not a number");
                compare(v, m)
            })
        };
        if let Some(o) = bound("minimum") {
            if !matches!(o, Some(Greater | Equal)) {
                errs.push(format!("{at}: {v} below minimum"));
            }
        }
        if let Some(o) = bound("maximum") {
            if !matches!(o, Some(Less | Equal)) {
                errs.push(format!("{at}: {v} above maximum"));
            }
        }
        if let Some(o) = bound("exclusiveMinimum") {
            if o != Some(Greater) {
                errs.push(format!("{at}: {v} not above exclusiveMinimum"));
            }
        }
    }
    if let (Some(m), Some(st)) = (s.get("minLength").and_then(J::as_u64), v.as_str()) {
        if (st.chars().count() as u64) < m {
            errs.push(format!("{at}: string too short"));
        }
    }
    if let Some(arr) = v.as_array() {
        if s.get("minItems")
            .and_then(J::as_u64)
            .is_some_and(|m| (arr.len() as u64) < m)
        {
            errs.push(format!("{at}: too few items"));
        }
        if let Some(items) = s.get("items") {
            for (i, x) in arr.iter().enumerate() {
                validate(root, items, x, &format!("{at}[{i}]"), errs);
            }
        }
    }
    if let Some(o) = v.as_object() {
        let props = s.get("properties").and_then(J::as_object);
        for r in s
            .get("required")
            .and_then(J::as_array)
            .into_iter()
            .flatten()
        {
            let r = r.as_str().unwrap();
            if !o.contains_key(r) {
                errs.push(format!("{at}: missing required `{r}`"));
            }
        }
        for (k, x) in o {
            match props.and_then(|p| p.get(k)) {
                Some(ps) => validate(root, ps, x, &format!("{at}.{k}"), errs),
                None => match s.get("additionalProperties") {
                    Some(J::Bool(false)) => errs.push(format!("{at}: unknown property `{k}`")),
                    Some(ap @ J::Object(_)) => validate(root, ap, x, &format!("{at}.{k}"), errs),
                    _ => {}
                },
            }
        }
    }
    if let Some(one) = s.get("oneOf").and_then(J::as_array) {
        let passing = one
            .iter()
            .filter(|alt| {
                let mut e = vec![];
                validate(root, alt, v, at, &mut e);
                e.is_empty()
            })
            .count();
        if passing != 1 {
            errs.push(format!(
                "{at}: matches {passing} of the oneOf alternatives: {v}"
            ));
        }
    }
}

fn errors(v: &J) -> Vec<String> {
    let root = schema();
    let mut e = vec![];
    validate(&root, &root, v, "$", &mut e);
    e
}

/// A plan exercising every enum variant of the plan types.
fn full_plan() -> Plan {
    let mut p = lag_plan(&["a", "b"], 1.0, 0.001);
    p.parameters = vec![
        real("a", "a", 2.0),
        Assignment {
            target: var("a", "n"),
            value: Value::Integer(3),
        },
        Assignment {
            target: var("a", "flag"),
            value: Value::Boolean(true),
        },
        Assignment {
            target: var("a", "s"),
            value: Value::String("x".into()),
        },
    ];
    let noise = |level| Noise { level, seed: 3 };
    p.connections = vec![Connection {
        from: var("a", "y"),
        to: var("b", "u"),
        gain: -2.0,
        offset: 0.1,
        noise: Some(noise(NoiseLevel::Snr {
            snr_db: 30.0,
            signal_power: 0.01,
        })),
    }];
    let sig = [
        Signal::Constant { value: 1.0 },
        Signal::Step {
            time: 0.1,
            before: 0.0,
            after: 1.0,
        },
        Signal::Ramp {
            start: 0.0,
            slope: 1.0,
            stop: Some(0.5),
        },
        Signal::Ramp {
            start: 0.0,
            slope: 1.0,
            stop: None,
        },
        Signal::Sine {
            amplitude: 1.0,
            freq_hz: 2.0,
            phase: 0.1,
            offset: 0.0,
        },
        Signal::PulseTrain {
            amplitude: 1.0,
            period: Some(0.2),
            width: 0.05,
            start: 0.0,
        },
        Signal::Noise(noise(NoiseLevel::Std(0.1))),
        Signal::Table {
            file: "/data/wind.csv".into(),
            column: "F".into(),
            interpolation: Interpolation::Hold,
            unit: None,
        },
        Signal::Table {
            file: "/data/wind.csv".into(),
            column: "F".into(),
            interpolation: Interpolation::Linear,
            unit: Some(TableUnit {
                name: "kN".into(),
                scale: 1000.0,
                offset: 0.0,
            }),
        },
    ];
    p.stimuli = sig
        .into_iter()
        .map(|signal| Stimulus {
            target: var("a", "u"),
            signal,
            mode: StimulusMode::Add,
        })
        .collect();
    p.events = vec![
        Event {
            target: var("a", "u"),
            action: EventAction::Set,
            value: dipc_plan::Value::Real(1.0),
            when: EventTimes::At(vec![0.5]),
        },
        Event {
            target: var("a", "u"),
            action: EventAction::Add,
            value: dipc_plan::Value::Real(0.5),
            when: EventTimes::Every {
                first: 0.1,
                period: 0.2,
            },
        },
    ];
    p.simulation.algorithm = Algorithm::Jacobi;
    p.logging.variables = vec![var("a", "y")];
    p.logging.decimation = 10;
    let kinds = [
        MetricKind::SettlingTime {
            band: Band::PercentOfPeak(2.0),
        },
        MetricKind::SettlingTime {
            band: Band::Absolute(0.01),
        },
        MetricKind::Overshoot,
        MetricKind::SteadyStateError { tail: 0.1 },
        MetricKind::Rmse,
        MetricKind::MaxAbs,
        MetricKind::Final,
        MetricKind::Recovered {
            limit: Some(1.5),
            band: 0.02,
            tail: 0.5,
            also: vec![RecoveryBound {
                signal: var("a", "y"),
                limit: None,
                band: 0.01,
            }],
        },
        MetricKind::FirstCrossing {
            level: 0.1,
            direction: CrossingDirection::Enters,
        },
    ];
    p.metrics = kinds
        .into_iter()
        .enumerate()
        .map(|(i, kind)| Metric {
            name: format!("m{i}"),
            signal: var("a", "y"),
            kind,
            reference: 0.0,
            window: if i % 2 == 0 {
                Some(Window { from: 0.0, to: 1.0 })
            } else {
                None
            },
        })
        .collect();
    p.expectations = [CompareOp::Lt, CompareOp::Le, CompareOp::Gt, CompareOp::Ge]
        .into_iter()
        .map(|op| Expectation {
            metric: "m0".into(),
            op,
            value: 1.0,
            runs: vec!["main".into()],
            text: "m0 < 1".into(),
            aggregate: None,
        })
        .collect();
    p.runs[0].labels.insert("variant".into(), "LQR".into());
    p.runs[0].seed_offset = u64::MAX;
    p.presentation = Presentation {
        plots: vec![Plot {
            title: "outputs".into(),
            signals: vec![
                PlotSignal {
                    signal: var("a", "y"),
                    unit: Some("rad".into()),
                },
                PlotSignal {
                    signal: var("b", "y"),
                    unit: None,
                },
            ],
            runs: vec!["main".into()],
        }],
        metric_units: [(
            "m0".to_string(),
            DisplayUnit {
                unit: "deg".into(),
                scale: 180.0 / std::f64::consts::PI,
                shift: 0.0,
            },
        )]
        .into_iter()
        .collect(),
    };
    p
}

#[test]
fn a_plan_using_every_variant_validates_against_the_schema() {
    let p = full_plan();
    p.check().unwrap();
    let v: J = serde_json::from_str(&p.to_json()).unwrap();
    assert_eq!(errors(&v), Vec::<String>::new());
}

#[test]
fn the_schema_rejects_unknown_fields_wrong_variants_and_missing_fields() {
    let good: J = serde_json::from_str(&full_plan().to_json()).unwrap();

    let mut v = good.clone();
    v["surprise"] = json!(1);
    assert!(errors(&v)
        .iter()
        .any(|e| e.contains("unknown property `surprise`")));

    let mut v = good.clone();
    v["stimuli"][0]["signal"] = json!({"kind": "square", "value": 1.0});
    assert!(!errors(&v).is_empty());

    let mut v = good.clone();
    v["simulation"].as_object_mut().unwrap().remove("step");
    assert!(errors(&v)
        .iter()
        .any(|e| e.contains("missing required `step`")));

    let mut v = good.clone();
    v["simulation"]["algorithm"] = json!("newton");
    assert!(!errors(&v).is_empty());

    let mut v = good.clone();
    v["runs"] = json!([]);
    assert!(errors(&v).iter().any(|e| e.contains("too few items")));

    let mut v = good.clone();
    v["parameters"][0]["value"] = json!({"real": "1.0"});
    assert!(!errors(&v).is_empty());

    // `maximum`: the largest decimation a u32 holds passes, one more does not.
    let mut v = good.clone();
    v["logging"]["decimation"] = json!(u32::MAX);
    assert_eq!(errors(&v), Vec::<String>::new());
    v["logging"]["decimation"] = json!(u64::from(u32::MAX) + 1);
    assert!(errors(&v).iter().any(|e| e.contains("above maximum")));

    let mut v = good;
    v["parameters"][1]["value"]["integer"] = json!(i64::from(i32::MAX) + 1);
    assert!(!errors(&v).is_empty());
}

#[test]
fn the_validator_refuses_keywords_it_does_not_implement() {
    let root = json!({"type": "string", "pattern": "^a"});
    let r = std::panic::catch_unwind(|| validate(&root, &root, &json!("b"), "$", &mut vec![]));
    assert!(r.is_err(), "an unsupported keyword must not be ignored");
    let root = json!({"type": "integer", "maximum": 3});
    let mut e = vec![];
    validate(&root, &root, &json!(4), "$", &mut e);
    assert_eq!(e.len(), 1, "{e:?}");
    e.clear();
    validate(&root, &root, &json!(3), "$", &mut e);
    assert!(e.is_empty(), "{e:?}");
}

fn results_errors(v: &J) -> Vec<String> {
    let root = schema_file("results.schema.json");
    let mut e = vec![];
    validate(&root, &root, v, "$", &mut e);
    e
}

/// What the runner writes for a plan with a completed run, a failed run, a metric that never
/// settles (`"inf"`) and an expectation per run.
fn written_results() -> J {
    use dipc_runner::exec::{execute, ExecOptions};
    let mut p = lag_plan(&["lag"], 1.0, 0.01);
    p.stimuli = vec![Stimulus {
        target: var("lag", "u"),
        signal: Signal::Constant { value: 1.0 },
        mode: StimulusMode::Set,
    }];
    p.metrics = vec![
        Metric {
            name: "y_end".into(),
            signal: var("lag", "y"),
            kind: MetricKind::Final,
            reference: 0.0,
            window: None,
        },
        Metric {
            name: "ts_y".into(),
            signal: var("lag", "y"),
            kind: MetricKind::SettlingTime {
                band: Band::Absolute(1e-6),
            },
            reference: 5.0,
            window: None,
        },
    ];
    p.expectations = vec![Expectation {
        metric: "y_end".into(),
        op: CompareOp::Gt,
        value: 0.5,
        runs: vec![],
        text: "y_end > 0.5".into(),
        aggregate: None,
    }];
    let mut bad = p.runs[0].clone();
    bad.name = "bad".into();
    bad.overrides = vec![Assignment {
        target: var("lag", "a"),
        value: Value::Boolean(true),
    }];
    p.runs.push(bad);
    let report = execute(&p, &ExecOptions::default(), None, None).unwrap();
    let mut results = report.results();
    // As `dipc run` writes it: with the plan's presentation.
    results.presentation.metric_units.insert(
        "y_end".into(),
        DisplayUnit {
            unit: "mm".into(),
            scale: 1000.0,
            shift: 0.0,
        },
    );
    serde_json::from_str(&results.to_json()).unwrap()
}

#[test]
fn the_results_the_runner_writes_validate_against_the_results_schema() {
    let v = written_results();
    assert_eq!(results_errors(&v), Vec::<String>::new());
    // The cases the schema spells out are really in the file.
    assert_eq!(v["runs"][0]["status"], "ok");
    assert_eq!(v["runs"][0]["metrics"]["ts_y"], "inf");
    assert_eq!(v["runs"][1]["status"], "failed");
    assert!(v["runs"][1]["error"].is_string());
    assert_eq!(v["expectations"].as_array().unwrap().len(), 2);
}

#[test]
fn the_results_schema_rejects_unknown_statuses_fields_and_metric_text() {
    let good = written_results();
    let mut v = good.clone();
    v["runs"][0]["status"] = json!("done");
    assert!(!results_errors(&v).is_empty());
    let mut v = good.clone();
    v["runs"][0]["surprise"] = json!(1);
    assert!(results_errors(&v)
        .iter()
        .any(|e| e.contains("unknown property `surprise`")));
    let mut v = good.clone();
    v["runs"][0]["metrics"]["y_end"] = json!("big");
    assert!(!results_errors(&v).is_empty());
    let mut v = good;
    v.as_object_mut().unwrap().remove("success");
    assert!(results_errors(&v)
        .iter()
        .any(|e| e.contains("missing required `success`")));
}
