//! What a run keeps of its trace does not change what it computes: the same plan simulated
//! keeping the whole trace and keeping nothing (a run without MCAP, [`Retention::Discard`],
//! where the loop records no rows) completes the same points with the same metric values.

mod common;

use common::*;
use dipc_plan::*;
use dipc_runner::column::Retention;
use dipc_runner::master::{simulate_with, RunContext};

#[test]
fn a_run_that_keeps_no_trace_has_the_metrics_and_points_of_one_that_keeps_it_all() {
    let mut p = lag_plan(&["lag"], 2.0, 0.01);
    p.stimuli = vec![Stimulus {
        target: var("lag", "u"),
        signal: Signal::Sine {
            amplitude: 1.0,
            freq_hz: 1.5,
            phase: 0.0,
            offset: 0.2,
        },
        mode: StimulusMode::Set,
    }];
    p.metrics = [
        ("rmse", MetricKind::Rmse),
        ("max", MetricKind::MaxAbs),
        ("end", MetricKind::Final),
    ]
    .into_iter()
    .map(|(name, kind)| Metric {
        name: name.into(),
        signal: var("lag", "y"),
        kind,
        reference: 0.0,
        window: None,
    })
    .collect();
    let fmus = dipc_runner::exec::load_fmus(&p).unwrap();
    let ctx = RunContext::new(&fmus);
    let run = |retention| simulate_with(&p, &p.runs[0], &ctx, retention, |_| {}).unwrap();
    let whole = run(Retention::Whole);
    let none = run(Retention::Discard);
    assert!(whole.failure.is_none() && none.failure.is_none());
    assert_eq!(whole.trace.completed, Some(200));
    assert_eq!(none.trace.completed, whole.trace.completed);
    let values = |r: &dipc_runner::master::RunResult| -> Vec<(String, u64)> {
        r.trace
            .metric_values()
            .into_iter()
            .map(|(n, v)| (n, v.unwrap().to_bits()))
            .collect()
    };
    assert_eq!(values(&none), values(&whole));
    // The whole trace has every point; the discarding one kept none.
    assert_eq!(whole.trace.logged("lag", "y").map(|v| v.len()), Some(201));
    assert_eq!(none.trace.logged("lag", "y"), None);
    assert_eq!(none.trace.logged_k.len(), 0);
}
