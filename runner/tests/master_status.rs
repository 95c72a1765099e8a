//! How the master maps the status of fmi2DoStep (docs/master-algorithm.md, "Step statuses"),
//! over the probe FMU (`fixtures/probe_fmu.c`), which returns the status a test asks for from a
//! chosen time on.

mod common;
mod probe;

use common::*;
use dipc_plan::*;
use dipc_runner::exec::{execute, ExecOptions, RunStatus};
use dipc_runner::master::{simulate, RunContext, RunFailure};
use probe::*;

/// Probe `p` with `mode` from t = `at` on, 1 s in steps of 0.1 s, logging everything, with a
/// `final` metric on `time` and the expectation `final_time > 0.35`.
fn status_plan(mode: i32, at: f64) -> Plan {
    let mut p = probe_plan(&["p"], 1.0, 0.1);
    p.parameters = vec![int("p", "mode", mode), real("p", "at", at)];
    p.metrics = vec![Metric {
        name: "final_time".into(),
        signal: var("p", "time"),
        kind: MetricKind::Final,
        reference: 0.0,
        window: None,
    }];
    p.expectations = vec![Expectation {
        metric: "final_time".into(),
        op: CompareOp::Gt,
        value: 0.35,
        runs: vec![],
        text: String::new(),
        aggregate: None,
    }];
    p
}

fn run(plan: &Plan) -> (dipc_runner::exec::PlanReport, tempfile::TempDir) {
    let out = tempfile::tempdir_in(scratch_dir()).unwrap();
    let opts = ExecOptions {
        out_dir: Some(out.path().to_path_buf()),
        keep_traces: true,
        ..Default::default()
    };
    (execute(plan, &opts, None, None).unwrap(), out)
}

fn log_messages(report: &dipc_runner::exec::PlanReport) -> Vec<serde_json::Value> {
    let mcap = report.runs[0].mcap.as_ref().expect("an MCAP file");
    read_topic(mcap, "/log")
        .into_iter()
        .map(|(_, m)| m)
        .collect()
}

#[test]
fn a_termination_request_after_a_full_step_ends_the_run_there_with_status_terminated() {
    // The step from 0.4 reaches 0.5, then the FMU asks to end: points 0..=5 are the run.
    let plan = status_plan(2, 0.4);
    let (report, _dir) = run(&plan);
    let r = &report.runs[0];
    let RunStatus::Terminated(why) = &r.status else {
        panic!("expected terminated, got {:?}", r.status)
    };
    assert!(why.contains("`p`") && why.contains("t = 0.4"), "{why}");
    assert!(why.contains("ended at t = 0.5"), "{why}");
    assert_eq!(r.status.label(), "terminated");
    let trace = r.trace.as_ref().unwrap();
    assert_eq!(trace.completed, Some(5));
    let time = trace.logged("p", "time").unwrap();
    assert_eq!(time.len(), 6);
    assert!((time[5] - 0.5).abs() < 1e-12, "{time:?}");
    // Metrics over what ran, expectations apply, the plan succeeds (exit 0).
    assert!((r.metric("final_time").unwrap() - 0.5).abs() < 1e-12);
    assert!(report.expectations[0].holds);
    assert!(report.success());
    let results = report.results();
    assert_eq!(results.runs[0].status.label(), "terminated");
    assert!(results.runs[0].error.is_none());
    assert!(results.runs[0]
        .terminated
        .as_deref()
        .unwrap()
        .contains("`p`"));
    let logs = log_messages(&report);
    assert!(
        logs.iter().any(|m| m["name"] == "dipc"
            && m["message"]
                .as_str()
                .unwrap()
                .starts_with("run terminated:")),
        "{logs:?}"
    );
    let mcap = r.mcap.as_ref().unwrap();
    assert_eq!(read_topic(mcap, "/fmu/p").len(), 6);
}

#[test]
fn a_termination_request_halfway_through_a_step_ends_the_run_at_the_step_start() {
    let plan = status_plan(3, 0.4);
    let (report, _dir) = run(&plan);
    let r = &report.runs[0];
    let RunStatus::Terminated(why) = &r.status else {
        panic!("expected terminated, got {:?}", r.status)
    };
    assert!(why.contains("fmi2LastSuccessfulTime = 0.45"), "{why}");
    assert!(why.contains("ended at t = 0.4"), "{why}");
    assert_eq!(r.trace.as_ref().unwrap().completed, Some(4));
    assert!((r.metric("final_time").unwrap() - 0.4).abs() < 1e-12);
    assert!(report.success());
    // The same plan whose expectation cannot hold on what ran: the plan fails on it.
    let mut plan = status_plan(3, 0.2);
    plan.expectations[0].value = 0.25;
    let (report, _dir) = run(&plan);
    assert_eq!(report.runs[0].status.label(), "terminated");
    assert!(!report.expectations[0].holds);
    assert!(!report.success());
}

#[test]
fn a_discard_without_a_termination_request_fails_the_run_and_says_why() {
    let plan = status_plan(4, 0.3);
    let (report, _dir) = run(&plan);
    let r = &report.runs[0];
    let RunStatus::Failed(msg) = &r.status else {
        panic!("expected a failure, got {:?}", r.status)
    };
    assert!(
        msg.contains("fmi2Discard") && msg.contains("t = 0.3"),
        "{msg}"
    );
    assert!(msg.contains("fmi2Terminated) is false"), "{msg}");
    assert_eq!(r.trace.as_ref().unwrap().completed, Some(3));
    assert!(!report.success());
    let f = dipc_runner::exec::load_fmus(&plan).unwrap();
    let ctx = RunContext::new(&f);
    let res = simulate(&plan, &plan.runs[0], &ctx).unwrap();
    assert!(
        matches!(res.failure, Some(RunFailure::Discarded(_))),
        "{:?}",
        res.failure
    );
    assert!(res.terminated.is_none());
}

#[test]
fn a_pending_step_is_refused_as_unsupported() {
    let plan = status_plan(5, 0.2);
    let (report, _dir) = run(&plan);
    let RunStatus::Failed(msg) = &report.runs[0].status else {
        panic!("expected a failure, got {:?}", report.runs[0].status)
    };
    assert!(msg.contains("fmi2Pending"), "{msg}");
    assert!(msg.contains("asynchronous step is not supported"), "{msg}");
    assert_eq!(report.runs[0].trace.as_ref().unwrap().completed, Some(2));
}

#[test]
fn a_warning_is_logged_and_the_run_goes_on() {
    let plan = status_plan(1, 0.5);
    let (report, _dir) = run(&plan);
    let r = &report.runs[0];
    assert_eq!(r.status, RunStatus::Completed);
    assert_eq!(r.trace.as_ref().unwrap().completed, Some(10));
    assert!(report.success());
    let logs = log_messages(&report);
    // The FMU's own message of each warned step (t = 0.5 .. 0.9), and the master's count.
    let fmu_warnings = logs
        .iter()
        .filter(|m| m["name"] == "p" && m["message"].as_str().unwrap().contains("on purpose"))
        .count();
    assert_eq!(fmu_warnings, 5, "{logs:?}");
    let counted = logs
        .iter()
        .find(|m| {
            m["message"]
                .as_str()
                .unwrap()
                .contains("returned fmi2Warning")
        })
        .unwrap_or_else(|| panic!("no master warning record in {logs:?}"));
    assert_eq!(counted["name"], "p");
    assert_eq!(counted["level"], 3);
    let text = counted["message"].as_str().unwrap();
    assert!(
        text.contains("5 times") && text.contains("t = 0.5"),
        "{text}"
    );
}

#[test]
fn under_jacobi_a_full_step_termination_still_completes_the_point_for_every_instance() {
    let mut plan = status_plan(2, 0.2);
    plan.instances.push(Instance {
        name: "q".into(),
        fmu: plan.instances[0].fmu.clone(),
    });
    plan.simulation.algorithm = Algorithm::Jacobi;
    let (report, _dir) = run(&plan);
    let r = &report.runs[0];
    assert_eq!(r.status.label(), "terminated", "{:?}", r.status);
    let trace = r.trace.as_ref().unwrap();
    assert_eq!(trace.completed, Some(3));
    // `q` did its step to 0.3 too, and it was read.
    assert_eq!(
        trace.logged("q", "steps").unwrap(),
        vec![0.0, 1.0, 2.0, 3.0]
    );
}

/// The master hands the metrics' samples to their accumulators a block of points at a time
/// (`master/metric_block.rs`): a run that ends early after some full blocks and part of the
/// next still has metrics over every point that ran. RMSE, max |y| and the final value of the
/// probe's `time`, against sums over the logged full-rate values.
#[test]
fn metrics_cover_every_point_of_a_run_that_ends_early_past_several_blocks() {
    let mut plan = probe_plan(&["p"], 100.0, 0.1);
    // A termination request after the step from 61.2: points 0 ..= 613 ran.
    plan.parameters = vec![int("p", "mode", 2), real("p", "at", 61.2)];
    let of_time = |name: &str, kind| metric(name, var("p", "time"), kind);
    plan.metrics = vec![
        of_time("rmse", MetricKind::Rmse),
        of_time("max", MetricKind::MaxAbs),
        of_time("final", MetricKind::Final),
    ];
    let (report, _dir) = run(&plan);
    let r = &report.runs[0];
    assert_eq!(r.status.label(), "terminated");
    let trace = r.trace.as_ref().unwrap();
    assert_eq!(trace.completed, Some(613));
    let y = trace.logged("p", "time").unwrap();
    assert_eq!(y.len(), 614);
    let rmse = (y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64).sqrt();
    let max = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let last = *y.last().unwrap();
    assert!((last - 61.3).abs() < 1e-9, "{last}");
    assert!((r.metric("rmse").unwrap() - rmse).abs() < 1e-12 * rmse);
    assert_eq!(r.metric("max").unwrap(), max);
    assert_eq!(r.metric("final").unwrap(), last);
}
