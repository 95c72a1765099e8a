//! Connections and logging of every FMI base type (Real, Integer, Boolean, Enumeration, String)
//! over the probe FMU (`fixtures/probe_fmu.c`), whose outputs pass its inputs on one step later
//! and whose String output `label` changes length every step.

mod common;
mod probe;

use common::*;
use dipc_plan::*;
use dipc_runfiles::{McapOptions, MessageEncoding};
use dipc_runner::exec::{execute, ExecOptions, RunStatus};
use dipc_runner::master::{check_run, simulate, RunContext};
use probe::*;

/// What `label` is after `k` steps, written independently of the C code's loop.
fn label(k: usize) -> String {
    format!("n={k}{}", "+".repeat(k % 4))
}

fn conn(from: (&str, &str), to: (&str, &str)) -> Connection {
    Connection {
        from: var(from.0, from.1),
        to: var(to.0, to.1),
        gain: 1.0,
        offset: 0.0,
        noise: None,
    }
}

/// `a` drives `b` through one connection of each base type; `a`'s own inputs are assigned.
fn typed_plan() -> Plan {
    let mut p = probe_plan(&["a", "b"], 0.5, 0.1);
    p.parameters = vec![
        Assignment {
            target: var("a", "bi"),
            value: Value::Boolean(true),
        },
        int("a", "ei", 3),
        Assignment {
            target: var("a", "si"),
            value: Value::String("héllo".into()),
        },
    ];
    p.connections = vec![
        conn(("a", "steps"), ("b", "ii")),
        conn(("a", "bo"), ("b", "bi")),
        conn(("a", "eo"), ("b", "ei")),
        conn(("a", "label"), ("b", "si")),
    ];
    p
}

#[test]
fn connections_of_every_base_type_pass_values_on_and_every_type_is_logged() {
    for encoding in [MessageEncoding::Ros1, MessageEncoding::Json] {
        let plan = typed_plan();
        let out = tempfile::tempdir_in(scratch_dir()).unwrap();
        let opts = ExecOptions {
            out_dir: Some(out.path().to_path_buf()),
            keep_traces: true,
            mcap: McapOptions {
                encoding,
                ..Default::default()
            },
            ..Default::default()
        };
        let report = execute(&plan, &opts, None, None).unwrap();
        assert_eq!(report.runs[0].status, RunStatus::Completed, "{encoding:?}");
        let mcap = report.runs[0].mcap.as_ref().unwrap();
        let a = read_topic(mcap, "/fmu/a");
        let b = read_topic(mcap, "/fmu/b");
        assert_eq!((a.len(), b.len()), (6, 6));
        for k in 0..6 {
            let (ma, mb) = (&a[k].1, &b[k].1);
            // `a`: its assigned inputs appear one step later; `label` changes every step.
            assert_eq!(ma["steps"], k as i64, "{encoding:?} {ma}");
            assert_eq!(ma["label"], label(k), "{encoding:?}");
            assert_eq!(ma["bo"], k >= 1);
            assert_eq!(ma["eo"], if k >= 1 { 3 } else { 1 });
            assert_eq!(ma["so"], if k >= 1 { "héllo" } else { "" });
            // `b` (stepped after `a`, Gauss–Seidel): each output is `a`'s at the same point.
            assert_eq!(
                mb["io"], ma["steps"],
                "{encoding:?} Integer → Integer at {k}"
            );
            assert_eq!(mb["bo"], ma["bo"], "Boolean → Boolean at {k}");
            assert_eq!(mb["eo"], ma["eo"], "Enumeration → Enumeration at {k}");
            let expect_so = if k == 0 { String::new() } else { label(k) };
            assert_eq!(mb["so"], expect_so, "{encoding:?} String → String at {k}");
        }
    }
}

#[test]
fn the_ros1_schema_declares_strings_and_the_trace_gives_them_back() {
    let plan = typed_plan();
    let f = dipc_runner::exec::load_fmus(&plan).unwrap();
    let ctx = RunContext::new(&f);
    let r = simulate(&plan, &plan.runs[0], &ctx).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let li = r
        .trace
        .instances
        .iter()
        .find(|i| i.instance == "a")
        .unwrap();
    let j = li.vars.iter().position(|v| v.name == "label").unwrap();
    let entries = r.trace.logged("a", "label").unwrap();
    let labels: Vec<String> = entries.iter().map(|&e| li.string(j, e).unwrap()).collect();
    assert_eq!(labels, (0..6).map(label).collect::<Vec<_>>());
    // `so` changes once (from "" to "héllo"): stored twice, not once per row.
    let so = li.vars.iter().position(|v| v.name == "so").unwrap();
    assert_eq!(li.strings[so].as_ref().unwrap().len(), 2);
    let layout =
        dipc_runfiles::ros1::Layout::parse("float64 t\nstring s\nint32 n\nstring u\nbool b\n")
            .unwrap();
    assert!(layout.has_strings);
    let mut msg = 1.5f64.to_le_bytes().to_vec();
    dipc_runfiles::ros1::push_string(&mut msg, b"abc");
    msg.extend_from_slice(&7i32.to_le_bytes());
    dipc_runfiles::ros1::push_string(&mut msg, b"");
    msg.push(1);
    assert_eq!(layout.value(&msg, 0), Some(1.5));
    assert_eq!(layout.string(&msg, 1), Some(&b"abc"[..]));
    assert_eq!(layout.value(&msg, 2), Some(7.0));
    assert_eq!(layout.string(&msg, 3), Some(&b""[..]));
    assert_eq!(layout.value(&msg, 4), Some(1.0));
    assert_eq!(layout.value(&msg, 1), None, "a string has no numeric value");
}

#[test]
fn connections_between_different_base_types_and_metrics_on_strings_are_refused() {
    let f = {
        let plan = typed_plan();
        dipc_runner::exec::load_fmus(&plan).unwrap()
    };
    for (from, to) in [
        (("a", "steps"), ("b", "ei")), // Integer → Enumeration
        (("a", "label"), ("b", "ri")), // String → Real
        (("a", "bo"), ("b", "ii")),    // Boolean → Integer
    ] {
        let mut plan = typed_plan();
        plan.connections = vec![conn(from, to)];
        let e = check_run(&plan, &plan.runs[0], &f).unwrap_err().to_string();
        // plan::binding's TypesDiffer: "`a.x` is <type> but `b.y` is <type>".
        let says = format!("`{}.{}` is ", from.0, from.1);
        let but = format!(" but `{}.{}` is ", to.0, to.1);
        assert!(
            e.contains(&says) && e.contains(&but),
            "{from:?} -> {to:?}: {e}"
        );
    }
    let mut plan = typed_plan();
    plan.metrics = vec![Metric {
        name: "m".into(),
        signal: var("a", "label"),
        kind: MetricKind::Final,
        reference: 0.0,
        window: None,
    }];
    let e = check_run(&plan, &plan.runs[0], &f).unwrap_err().to_string();
    assert!(e.contains("metrics need a Real signal"), "{e}");
    // A String connection takes no gain.
    let mut plan = typed_plan();
    plan.connections[3].gain = 2.0;
    let e = check_run(&plan, &plan.runs[0], &f).unwrap_err().to_string();
    assert!(e.contains("Real connections only"), "{e}");
}
