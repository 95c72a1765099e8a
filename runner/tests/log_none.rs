//! `log none` (`Logging::output = none`): a run writes no file and keeps no logged rows, and its
//! metrics are those of the same run with an MCAP file, bit for bit.

mod common;

use common::*;
use dipc_plan::*;
use dipc_runner::exec::{execute, ExecOptions, RunStatus};

fn plan(output: LogOutput) -> Plan {
    let mut p = lag_plan(&["lag"], 3.0, 0.01);
    p.logging.output = output;
    p.stimuli = vec![Stimulus {
        target: var("lag", "u"),
        signal: Signal::Sine {
            amplitude: 2.0,
            freq_hz: 0.5,
            phase: 0.0,
            offset: 0.2,
        },
        mode: StimulusMode::Set,
    }];
    let of_y = |name: &str, kind| metric(name, var("lag", "y"), kind);
    p.metrics = vec![
        of_y("rmse", MetricKind::Rmse),
        of_y(
            "ts",
            MetricKind::SettlingTime {
                band: Band::PercentOfPeak(2.0),
            },
        ),
        of_y(
            "rec",
            MetricKind::Recovered {
                limit: Some(5.0),
                band: 2.0,
                tail: 0.5,
                also: vec![],
            },
        ),
        of_y(
            "cross",
            MetricKind::FirstCrossing {
                level: 0.3,
                direction: CrossingDirection::Exceeds,
            },
        ),
    ];
    p.runs = [0.5, 2.0]
        .iter()
        .map(|a| Run::new(format!("a={a}"), vec![real("lag", "a", *a)]))
        .collect();
    p
}

#[test]
fn log_none_writes_no_file_and_computes_the_metrics_of_the_logged_run_bit_for_bit() {
    let run = |output| {
        let out = tempfile::tempdir_in(scratch_dir()).unwrap();
        let opts = ExecOptions {
            out_dir: Some(out.path().to_path_buf()),
            jobs: 2,
            keep_traces: true,
            ..Default::default()
        };
        let report = execute(&plan(output), &opts, None, None).unwrap();
        // The journal of finished runs (`<plan>.runs.jsonl`, for `--resume`) is written either way.
        let files = std::fs::read_dir(out.path())
            .unwrap()
            .filter(|e| {
                let path = e.as_ref().unwrap().path();
                path.extension().is_some_and(|x| x == "mcap")
            })
            .count();
        (report, files)
    };
    let (logged, logged_files) = run(LogOutput::Mcap);
    let (bare, bare_files) = run(LogOutput::None);
    assert_eq!(logged_files, 2, "one MCAP per run when logging");
    assert_eq!(bare_files, 0, "`log none` creates no MCAP file");
    // zip stops at the shorter side: the runs and the metrics must pair up one to one.
    assert_eq!(logged.runs.len(), 2);
    assert_eq!(bare.runs.len(), logged.runs.len());
    for (l, b) in logged.runs.iter().zip(&bare.runs) {
        assert_eq!(l.name, b.name);
        assert_eq!(b.status, RunStatus::Completed);
        assert!(l.mcap.is_some() && b.mcap.is_none());
        assert_eq!(l.metrics.len(), 4);
        assert_eq!(b.metrics.len(), l.metrics.len(), "{}", l.name);
        for ((name, lv), (bname, bv)) in l.metrics.iter().zip(&b.metrics) {
            assert_eq!(name, bname, "{}", l.name);
            let (lv, bv) = (lv.as_ref().unwrap(), bv.as_ref().unwrap());
            assert_eq!(lv.to_bits(), bv.to_bits(), "{}: {name}", l.name);
        }
        // No logged rows are kept; the metrics are accumulated from their signals as they run.
        let trace = b.trace.as_ref().unwrap();
        assert!(trace.instances.iter().all(|i| i.vars.is_empty()));
        assert_eq!(trace.metrics.len(), 4);
        let logged_vars: usize = l
            .trace
            .as_ref()
            .unwrap()
            .instances
            .iter()
            .map(|i| i.vars.len())
            .sum();
        assert!(logged_vars > 0);
    }
    // The sine drives y through 0.3 early and a = 0.5 lets y grow past a band of 2 less often:
    // the metrics differ between the runs, so equality above is not a trivial one.
    let cross = |r: &dipc_runner::exec::RunReport| r.metric("cross").unwrap();
    assert!(cross(&bare.runs[0]).is_finite());
    assert_ne!(cross(&bare.runs[0]), cross(&bare.runs[1]));
}

#[test]
fn an_old_plan_without_output_still_reads_and_logs_to_mcap() {
    let mut json: serde_json::Value =
        serde_json::from_str(&plan(LogOutput::Mcap).to_json()).unwrap();
    json["logging"].as_object_mut().unwrap().remove("output");
    let back = Plan::from_json(&json.to_string()).unwrap();
    assert_eq!(back.logging.output, LogOutput::Mcap);
    assert!(back.logging.writes_file());
}
