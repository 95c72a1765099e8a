//! The step loop sets plain Real connections (`u = gain·y + offset (+ noise)`, nothing added)
//! from a table of their own, recording a noisy one's samples there too, and every other input
//! target one by one: both ways must give the same inputs and record the same samples, bit for
//! bit.

mod common;

use common::*;
use dipc_plan::*;
use dipc_runner::exec::{execute, ExecOptions, PlanReport, RunStatus};

/// `src` driven by a sine; `plain` and `added` both get `1.5·src.y + 0.25` (`added` through an
/// `add` stimulus of 0, which takes the general path); `noisy` gets the same plus noise, and
/// `back` closes a loop from `plain`. Metrics: rmse and max |y| of each.
fn plan(output: LogOutput) -> Plan {
    let names = ["src", "plain", "added", "noisy", "back"];
    let mut p = lag_plan(&names, 4.0, 0.01);
    p.logging.output = output;
    let link = |to: &str, noise: Option<Noise>| Connection {
        from: var("src", "y"),
        to: var(to, "u"),
        gain: 1.5,
        offset: 0.25,
        noise,
    };
    p.connections = vec![
        link("plain", None),
        link("added", None),
        link(
            "noisy",
            Some(Noise {
                level: NoiseLevel::Std(0.1),
                seed: 7,
            }),
        ),
        Connection {
            from: var("plain", "y"),
            to: var("back", "u"),
            gain: -0.5,
            offset: 0.0,
            noise: None,
        },
    ];
    p.stimuli = vec![
        Stimulus {
            target: var("src", "u"),
            signal: Signal::Sine {
                amplitude: 2.0,
                freq_hz: 0.7,
                phase: 0.1,
                offset: 0.3,
            },
            mode: StimulusMode::Set,
        },
        Stimulus {
            target: var("added", "u"),
            signal: Signal::Constant { value: 0.0 },
            mode: StimulusMode::Add,
        },
    ];
    p.metrics = names[1..]
        .iter()
        .flat_map(|n| {
            [("rmse", MetricKind::Rmse), ("max", MetricKind::MaxAbs)].map(|(k, kind)| Metric {
                name: format!("{k}_{n}"),
                signal: var(n, "y"),
                kind,
                reference: 0.0,
                window: None,
            })
        })
        .collect();
    p
}

fn run(output: LogOutput) -> PlanReport {
    run_plan(&plan(output), false)
}

fn run_plan(plan: &Plan, keep_traces: bool) -> PlanReport {
    let out = tempfile::tempdir_in(scratch_dir()).unwrap();
    let opts = ExecOptions {
        out_dir: Some(out.path().to_path_buf()),
        jobs: 1,
        keep_traces,
        ..Default::default()
    };
    let report = execute(plan, &opts, None, None).unwrap();
    assert_eq!(report.runs[0].status, RunStatus::Completed);
    report
}

#[test]
fn a_plain_connection_from_the_table_equals_the_same_connection_on_the_general_path() {
    // `plain` and `noisy` come from the table; `added` has a stimulus added and takes the
    // general path.
    let r = &run(LogOutput::None).runs[0];
    let m = |name: &str| r.metric(name).unwrap();
    for k in ["rmse", "max"] {
        assert_eq!(
            m(&format!("{k}_plain")).to_bits(),
            m(&format!("{k}_added")).to_bits()
        );
    }
    // Not trivially equal: the signals move, the noise and the loop change them.
    assert!(m("max_plain") > 0.5, "{}", m("max_plain"));
    assert_ne!(m("rmse_noisy"), m("rmse_plain"));
    assert_ne!(m("rmse_back"), m("rmse_plain"));
}

#[test]
fn recording_a_noisy_connections_samples_changes_no_metric() {
    // With MCAP the noisy connection's samples are recorded; without, they are not. Every
    // metric, bit for bit.
    let (logged, bare) = (run(LogOutput::Mcap), run(LogOutput::None));
    let (l, b) = (&logged.runs[0], &bare.runs[0]);
    assert!(l.mcap.is_some() && b.mcap.is_none());
    assert_eq!(l.metrics.len(), 8);
    for ((name, lv), (_, bv)) in l.metrics.iter().zip(&b.metrics) {
        let (lv, bv) = (lv.as_ref().unwrap(), bv.as_ref().unwrap());
        assert_eq!(lv.to_bits(), bv.to_bits(), "{name}");
    }
}

#[test]
fn a_noisy_connection_records_the_same_samples_from_the_table_as_on_the_general_path() {
    // The same plan twice, the second with `add 0` on `noisy.u`, which sends that target down
    // the general path; the recorded noise and applied values must match bit for bit.
    let table = plan(LogOutput::Mcap);
    let mut general = table.clone();
    general.stimuli.push(Stimulus {
        target: var("noisy", "u"),
        signal: Signal::Constant { value: 0.0 },
        mode: StimulusMode::Add,
    });
    let samples = |p: &Plan| {
        let report = run_plan(p, true);
        let trace = report.runs[0].trace.as_ref().expect("kept").clone();
        let st = trace
            .stimuli
            .iter()
            .find(|s| s.target == var("noisy", "u"))
            .expect("noisy.u is recorded")
            .clone();
        (st.values.to_vec(), st.applied.to_vec())
    };
    let ((tv, ta), (gv, ga)) = (samples(&table), samples(&general));
    assert_eq!(tv.len(), 400, "every step of 4 s at 10 ms");
    assert!(tv.iter().any(|&w| w.abs() > 0.05), "the noise is there");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&tv), bits(&gv), "noise samples");
    assert_eq!(bits(&ta), bits(&ga), "applied values");
}
