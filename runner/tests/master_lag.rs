//! The master over the hand-written C FMU (`fixtures/lag_fmu.c`): algorithms against an
//! independent recurrence, stimuli and events, failure paths, MCAP contents.

mod common;

use common::*;
use dipc_plan::results::RunOutcome;
use dipc_plan::*;
use dipc_runfiles::{McapOptions, MessageEncoding};
use dipc_runner::exec::{execute, ExecOptions, RunStatus};
use dipc_runner::master::{simulate, RunContext, RunFailure};
use fmi2_import::Fmu;
use std::collections::BTreeMap;

fn fmus(plan: &Plan) -> BTreeMap<String, Fmu> {
    dipc_runner::exec::load_fmus(plan).unwrap()
}

fn ctx(f: &BTreeMap<String, Fmu>) -> RunContext<'_> {
    RunContext::new(f)
}

/// Two integrators in a loop: `a.u = -b.y`, `b.u = a.y` (a harmonic oscillator).
fn oscillator(alg: Algorithm) -> Plan {
    let mut p = lag_plan(&["a", "b"], 1.0, 0.01);
    p.simulation.algorithm = alg;
    p.parameters = vec![
        real("a", "a", 0.0),
        real("b", "a", 0.0),
        real("a", "x0", 1.0),
    ];
    p.connections = vec![
        Connection {
            from: var("b", "y"),
            to: var("a", "u"),
            gain: -1.0,
            offset: 0.0,
            noise: None,
        },
        Connection {
            from: var("a", "y"),
            to: var("b", "u"),
            gain: 1.0,
            offset: 0.0,
            noise: None,
        },
    ];
    p
}

/// The recurrence the master must realise, written independently of it (`gain * y + offset`
/// spelled out as the algorithm document does).
#[allow(clippy::neg_multiply)]
fn reference(gauss_seidel: bool, n: usize, h: f64) -> (Vec<f64>, Vec<f64>) {
    let (mut xa, mut xb) = (vec![1.0], vec![0.0]);
    for k in 0..n {
        // fmi2DoStep gets the distance between the points, t_{k+1} − t_k, not h itself.
        let h_k = (k + 1) as f64 * h - k as f64 * h;
        let a_next = xa[k] + h_k * (-1.0 * xb[k] + 0.0);
        let b_in = if gauss_seidel { a_next } else { xa[k] };
        let b_next = xb[k] + h_k * (1.0 * b_in + 0.0);
        xa.push(a_next);
        xb.push(b_next);
    }
    (xa, xb)
}

#[test]
fn gauss_seidel_and_jacobi_follow_their_recurrences_exactly_and_differ() {
    let mut results = vec![];
    for (alg, gs) in [(Algorithm::GaussSeidel, true), (Algorithm::Jacobi, false)] {
        let plan = oscillator(alg);
        let f = fmus(&plan);
        let r = simulate(&plan, &plan.runs[0], &ctx(&f)).unwrap();
        assert!(r.failure.is_none(), "{:?}", r.failure);
        let (xa, xb) = reference(gs, 100, 0.01);
        let ya = r.trace.logged("a", "y").unwrap();
        let yb = r.trace.logged("b", "y").unwrap();
        assert_eq!(ya.len(), 101);
        assert_eq!(ya, xa, "{alg:?}: a.y");
        assert_eq!(yb, xb, "{alg:?}: b.y");
        let steps = r.trace.logged("a", "steps").unwrap();
        assert_eq!(steps[100], 100.0);
        results.push(yb);
    }
    // Gauss–Seidel feeds a's new value to b within the same step, Jacobi does not; the first
    // difference appears at t_2.
    assert_eq!(results[0][1], results[1][1]);
    assert_ne!(results[0][2], results[1][2]);
    let diff = (results[0][100] - results[1][100]).abs();
    assert!(
        diff > 1e-3,
        "the algorithms should differ visibly, got {diff}"
    );
}

#[test]
fn stimuli_events_and_noise_are_applied_and_recorded() {
    // Integrator: y_{k+1} = y_k + h * u_k, so every applied u_k is recoverable from y.
    let mut p = lag_plan(&["a"], 1.0, 0.1);
    p.parameters = vec![real("a", "a", 0.0)];
    p.stimuli = vec![
        Stimulus {
            target: var("a", "u"),
            signal: Signal::Step {
                time: 0.5,
                before: 1.0,
                after: 3.0,
            },
            mode: StimulusMode::Set,
        },
        Stimulus {
            target: var("a", "u"),
            signal: Signal::Noise(Noise {
                level: NoiseLevel::Std(0.1),
                seed: 7,
            }),
            mode: StimulusMode::Add,
        },
    ];
    let f = fmus(&p);
    let r = simulate(&p, &p.runs[0], &ctx(&f)).unwrap();
    assert!(r.failure.is_none());
    let st = &r.trace.stimuli[0];
    assert_eq!(st.target, var("a", "u"));
    assert_eq!(st.applied.len(), 10);
    // The noise part is what a fresh NoiseSource with the same seed draws, point by point.
    let mut noise = dipc_runner::stimuli::NoiseSource::new(
        &Noise {
            level: NoiseLevel::Std(0.1),
            seed: 7,
        },
        NoiseSourceId::stimulus(&var("a", "u")),
        0,
    )
    .unwrap();
    let y = r.trace.logged("a", "y").unwrap();
    for k in 0..10 {
        let t = k as f64 * 0.1;
        let step = if t < 0.5 { 1.0 } else { 3.0 };
        let w = noise.next();
        assert_eq!(st.values.get(k), step + w, "k={k}");
        assert_eq!(st.applied.get(k), step + w, "k={k}");
        let h_k = (k + 1) as f64 * 0.1 - t;
        assert_eq!(y[k + 1], y[k] + h_k * st.applied.get(k), "k={k}");
    }

    // Events on a held input: add 2 at t = 0.3, set -1 at t = 0.6.
    let mut p = lag_plan(&["a"], 1.0, 0.1);
    p.parameters = vec![real("a", "a", 0.0), real("a", "u", 0.5)];
    p.events = vec![
        Event {
            target: var("a", "u"),
            action: EventAction::Add,
            value: dipc_plan::Value::Real(2.0),
            when: EventTimes::At(vec![0.3]),
        },
        Event {
            target: var("a", "u"),
            action: EventAction::Set,
            value: dipc_plan::Value::Real(-1.0),
            when: EventTimes::At(vec![0.6]),
        },
    ];
    let f = fmus(&p);
    let r = simulate(&p, &p.runs[0], &ctx(&f)).unwrap();
    let y = r.trace.logged("a", "y").unwrap();
    let u: Vec<f64> = (0..10).map(|k| (y[k + 1] - y[k]) / 0.1).collect();
    for (k, uk) in u.iter().enumerate() {
        let expect = if k < 3 {
            0.5
        } else if k < 6 {
            2.5
        } else {
            -1.0
        };
        assert!(
            (uk - expect).abs() < 1e-9,
            "k={k}: u={uk}, expected {expect}"
        );
    }
}

#[test]
fn an_fmu_error_midway_stops_the_run_naming_instance_time_and_message_and_the_mcap_is_readable() {
    let mut p = lag_plan(&["plant"], 1.0, 0.1);
    p.parameters = vec![real("plant", "fail_at", 0.5)];
    p.stimuli = vec![Stimulus {
        target: var("plant", "u"),
        signal: Signal::Constant { value: 1.0 },
        mode: StimulusMode::Set,
    }];
    let out = tempfile::tempdir_in(scratch_dir()).unwrap();
    let opts = ExecOptions {
        out_dir: Some(out.path().to_path_buf()),
        keep_traces: true,
        ..Default::default()
    };
    let report = execute(&p, &opts, None, None).unwrap();
    let run = &report.runs[0];
    let RunStatus::Failed(msg) = &run.status else {
        panic!("expected a failure, got {:?}", run.status)
    };
    assert!(msg.contains("fmi2DoStep"), "{msg}");
    assert!(msg.contains("`plant`"), "{msg}");
    assert!(msg.contains("fmi2Error"), "{msg}");
    assert!(msg.contains("t = 0.5"), "{msg}");
    // Formatted by the C shim from "%g" arguments.
    assert!(
        msg.contains("step from t=0.5 failed on purpose (fail_at=0.5)"),
        "{msg}"
    );
    assert!(!report.success());
    // Points 0..=5 were simulated (the step from t_5 failed) and all are in the file.
    let trace = run.trace.as_ref().unwrap();
    assert_eq!(trace.completed, Some(5));
    let mcap = run.mcap.as_ref().unwrap();
    let msgs = read_topic(mcap, "/fmu/plant");
    assert_eq!(msgs.len(), 6);
    let y = trace.logged("plant", "y").unwrap();
    for (i, (log_time, m)) in msgs.iter().enumerate() {
        assert_eq!(m["t"].as_f64().unwrap(), i as f64 * 0.1);
        assert_eq!(*log_time, (i as f64 * 0.1 * 1e9).round() as u64);
        assert_eq!(m["y"].as_f64().unwrap(), y[i]);
        assert_eq!(m["steps"].as_i64().unwrap(), i as i64);
    }
    let logs = read_topic(mcap, "/log");
    assert!(
        logs.iter().any(
            |(_, m)| m["message"].as_str().unwrap().contains("failed on purpose")
                && m["level"] == 4
                && m["name"] == "plant"
        ),
        "{logs:?}"
    );
    assert!(logs.iter().any(|(_, m)| m["name"] == "dipc"));
}

#[test]
fn a_nan_output_stops_the_run_with_the_variable_named() {
    let mut p = lag_plan(&["lag"], 1.0, 0.1);
    p.parameters = vec![real("lag", "nan_at", 0.3)];
    let f = fmus(&p);
    let r = simulate(&p, &p.runs[0], &ctx(&f)).unwrap();
    match r.failure {
        Some(RunFailure::NaN {
            ref instance,
            ref variable,
            time,
            ..
        }) => {
            assert_eq!(instance, "lag");
            assert_eq!(variable, "y");
            assert!((time - 0.3).abs() < 1e-12);
        }
        ref other => panic!("expected a NaN failure, got {other:?}"),
    }
    // t_0, t_1, t_2 are valid; the NaN point is not recorded.
    assert_eq!(r.trace.completed, Some(2));
}

#[test]
fn connecting_an_input_to_an_input_or_across_types_is_refused_before_running() {
    let mut p = lag_plan(&["a", "b"], 1.0, 0.1);
    p.connections = vec![Connection {
        from: var("a", "u"),
        to: var("b", "u"),
        gain: 1.0,
        offset: 0.0,
        noise: None,
    }];
    let f = fmus(&p);
    let e = simulate(&p, &p.runs[0], &ctx(&f)).unwrap_err().to_string();
    // The rules and messages of `dipc_plan::binding`, which the DSL checker reports too.
    assert!(
        e.contains("a connection starts at an output, but `a.u` is an input"),
        "{e}"
    );

    p.connections[0].from = var("a", "steps");
    let e = simulate(&p, &p.runs[0], &ctx(&f)).unwrap_err().to_string();
    assert!(
        e.contains("`a.steps` is an Integer but `b.u` is a Real"),
        "{e}"
    );

    p.connections[0].from = var("a", "nope");
    let e = simulate(&p, &p.runs[0], &ctx(&f)).unwrap_err().to_string();
    assert!(e.contains("has no variable `nope`"), "{e}");
}

#[test]
fn a_plan_breaking_a_binding_rule_is_refused_with_the_checkers_message() {
    // Hand-written plans meet the rules of `dipc_plan::binding` in the master, worded as the
    // DSL checker words them.
    let mut p = lag_plan(&["a", "b"], 1.0, 0.1);
    p.connections = vec![connection(("a", "y"), ("b", "u"))];
    p.events = vec![Event {
        target: var("b", "u"),
        action: EventAction::Set,
        value: dipc_plan::Value::Real(1.0),
        when: EventTimes::At(vec![0.5]),
    }];
    let f = fmus(&p);
    let e = simulate(&p, &p.runs[0], &ctx(&f)).unwrap_err().to_string();
    assert_eq!(
        e,
        "an event cannot change `b.u`: it is driven by the connection"
    );
    p.events.clear();
    p.parameters = vec![real("a", "y", 1.0)];
    let e = simulate(&p, &p.runs[0], &ctx(&f)).unwrap_err().to_string();
    assert_eq!(e, "cannot set `a.y`: it is an output");
}

#[test]
fn sweeps_run_in_parallel_and_merge_into_one_report_with_expectations() {
    let mut p = lag_plan(&["lag"], 2.0, 0.01);
    p.stimuli = vec![Stimulus {
        target: var("lag", "u"),
        signal: Signal::Constant { value: 1.0 },
        mode: StimulusMode::Set,
    }];
    p.metrics = vec![Metric {
        name: "y_end".into(),
        signal: var("lag", "y"),
        kind: MetricKind::Final,
        reference: 0.0,
        window: None,
    }];
    p.expectations = vec![Expectation {
        metric: "y_end".into(),
        op: CompareOp::Gt,
        value: 0.5,
        runs: vec![],
        text: "y_end > 0.5".into(),
        aggregate: None,
    }];
    p.runs = [0.5, 1.0, 4.0]
        .iter()
        .map(|a| Run {
            labels: [("a".to_string(), a.to_string())].into(),
            ..Run::new(format!("a={a}"), vec![real("lag", "a", *a)])
        })
        .collect();
    let out = tempfile::tempdir_in(scratch_dir()).unwrap();
    let opts = ExecOptions {
        out_dir: Some(out.path().to_path_buf()),
        jobs: 2,
        ..Default::default()
    };
    let report = execute(&p, &opts, None, None).unwrap();
    assert_eq!(report.runs.len(), 3);
    for (r, a) in report.runs.iter().zip([0.5f64, 1.0, 4.0]) {
        // Exact ZOH lag step response: y(t) = (1 - e^{-a t}) / a.
        let expect = (1.0 - (-a * 2.0).exp()) / a;
        let got = r.metric("y_end").unwrap();
        assert!((got - expect).abs() < 1e-9, "{}: {got} vs {expect}", r.name);
        assert!(r.mcap.as_ref().unwrap().is_file());
    }
    // y_end = (1 - e^-8) / 4 = 0.2499 for a = 4 fails the expectation; the others hold.
    let holds: Vec<bool> = report.expectations.iter().map(|e| e.holds).collect();
    assert_eq!(holds, vec![true, true, false]);
    assert!(!report.success());
    let results = report.results();
    assert_eq!(results.runs[2].name, "a=4");
    assert!(!results.success);
}

#[test]
fn interrupt_flag_stops_the_loop_and_keeps_the_trace() {
    let p = lag_plan(&["lag"], 1.0, 0.1);
    let f = fmus(&p);
    let flag = std::sync::atomic::AtomicBool::new(true);
    let mut c = ctx(&f);
    c.interrupt = Some(&flag);
    let r = simulate(&p, &p.runs[0], &c).unwrap();
    assert!(r.interrupted);
    assert_eq!(r.trace.completed, Some(0));
}

#[test]
fn an_fmu_logging_every_step_keeps_only_the_last_messages_and_says_how_many_were_dropped() {
    use fmi2_import::{InstantiateOptions, LOG_CAPACITY};
    // 3000 steps, one message each: more than the ring holds.
    let mut p = lag_plan(&["lag"], 3.0, 0.001);
    p.parameters = vec![real("lag", "fail_at", 2.9985)];
    let out = tempfile::tempdir_in(scratch_dir()).unwrap();
    let opts = ExecOptions {
        out_dir: Some(out.path().to_path_buf()),
        keep_traces: true,
        instantiate: InstantiateOptions {
            logging_on: true,
            ..Default::default()
        },
        ..Default::default()
    };
    let report = execute(&p, &opts, None, None).unwrap();
    let run = &report.runs[0];
    // The step from t_2999 fails; the error carries only what the FMU said during that call,
    // not the 2999 step messages before it.
    let RunStatus::Failed(msg) = &run.status else {
        panic!("expected a failure, got {:?}", run.status)
    };
    assert_eq!(msg.matches("\n  [").count(), 1, "{msg}");
    assert!(msg.contains("failed on purpose"), "{msg}");
    let trace = run.trace.as_ref().unwrap();
    assert_eq!(trace.completed, Some(2999));
    // 2999 step messages + 1 failure message were logged; the ring kept the last LOG_CAPACITY.
    let m = &trace.messages;
    assert_eq!(
        m.len(),
        LOG_CAPACITY + 1,
        "kept messages + the dropped note"
    );
    let dropped = 3000 - LOG_CAPACITY;
    assert_eq!(
        m.last().unwrap().message,
        format!(
            "{dropped} messages dropped (the importer keeps the last {LOG_CAPACITY} messages of \
             an instance)"
        )
    );
    // The first kept message is that of step dropped + 1 (its time is printed by C's %g, whose
    // digits Rust's formatting does not reproduce in general).
    assert!(
        m[0].message
            .starts_with(&format!("step {} from t=", dropped + 1)),
        "{}",
        m[0].message
    );
    assert!(m[LOG_CAPACITY - 1].message.contains("failed on purpose"));
    let logs = read_topic(run.mcap.as_ref().unwrap(), "/log");
    let texts: Vec<&str> = logs
        .iter()
        .map(|(_, m)| m["message"].as_str().unwrap())
        .collect();
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with(&format!("{dropped} messages dropped"))),
        "{texts:?}"
    );
    // kept FMU messages + dropped note + the runner's failure line
    assert_eq!(logs.len(), LOG_CAPACITY + 2);
}

#[test]
fn a_run_that_fails_to_set_up_or_to_write_its_mcap_is_failed_and_the_others_keep_their_results() {
    let mut p = lag_plan(&["lag"], 1.0, 0.01);
    p.metrics = vec![Metric {
        name: "y_end".into(),
        signal: var("lag", "y"),
        kind: MetricKind::Final,
        reference: 0.0,
        window: None,
    }];
    let run = Run::new;
    p.runs = vec![
        run("good", vec![real("lag", "x0", 1.0)]),
        // a Boolean for a Real parameter: refused in setup, before any FMI call
        run(
            "bad",
            vec![Assignment {
                target: var("lag", "a"),
                value: Value::Boolean(true),
            }],
        ),
        run("nofile", vec![real("lag", "x0", 2.0)]),
    ];
    let out = tempfile::tempdir_in(scratch_dir()).unwrap();
    // A directory where the MCAP file of `nofile` should go: creating the file fails.
    std::fs::create_dir(out.path().join("nofile.mcap")).unwrap();
    let opts = ExecOptions {
        out_dir: Some(out.path().to_path_buf()),
        jobs: 3,
        ..Default::default()
    };
    let report = execute(&p, &opts, None, None).unwrap();
    let names: Vec<&str> = report.runs.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["good", "bad", "nofile"]);
    let good = &report.runs[0];
    assert_eq!(good.status, RunStatus::Completed);
    assert!(good.mcap.as_ref().unwrap().is_file());
    assert!((good.metric("y_end").unwrap() - (-1.0f64).exp()).abs() < 1e-12);
    let RunStatus::Failed(msg) = &report.runs[1].status else {
        panic!("{:?}", report.runs[1].status)
    };
    assert!(
        msg.contains("`lag.a` is a Real but is assigned `true`"),
        "{msg}"
    );
    assert!(report.runs[1].mcap.is_none());
    assert_eq!(report.runs[1].metric("y_end"), None);
    let nofile = &report.runs[2];
    let RunStatus::Failed(msg) = &nofile.status else {
        panic!("{:?}", nofile.status)
    };
    assert!(
        msg.starts_with("the MCAP file was not written: cannot create"),
        "{msg}"
    );
    assert!(nofile.mcap.is_none());
    // the simulation itself completed: its metric is kept
    assert!((nofile.metric("y_end").unwrap() - 2.0 * (-1.0f64).exp()).abs() < 1e-12);
    assert!(!report.success());
    let results = report.results();
    assert_eq!(results.runs[1].status, RunOutcome::Failed);
    assert_eq!(results.runs[0].status, RunOutcome::Ok);

    // When no run can even be set up, nothing ran: an error, as before.
    p.runs.retain(|r| r.name == "bad");
    let err = execute(&p, &opts, None, None).unwrap_err().to_string();
    assert!(err.contains("run `bad`"), "{err}");
}

#[test]
fn a_plan_too_large_to_keep_in_memory_is_refused_in_setup_instead_of_aborting() {
    // 10^10 steps, both outputs logged at every point: 24 bytes × 10^10 (with the row index).
    let mut p = lag_plan(&["lag"], 1e7, 1e-3);
    assert_eq!(p.step_count(), 10_000_000_000);
    let f = fmus(&p);
    let err = match simulate(&p, &p.runs[0], &ctx(&f)) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a 10^10-step run was accepted"),
    };
    assert!(
        err.starts_with("the run would keep about 223.5 GiB"),
        "{err}"
    );
    assert!(err.contains("(limit 8.0 GiB)"), "{err}");
    assert!(err.contains("10000000000 steps"), "{err}");
    assert!(err.contains("raise `logging.decimation`"), "{err}");
    // The same check without running keeping the whole trace refuses it as well, and execute
    // reports it as an error before running when it is asked to keep the trace.
    let whole = dipc_runner::column::Retention::Whole;
    assert!(dipc_runner::master::check_run_as(&p, &p.runs[0], &f, whole).is_err());
    let keep = ExecOptions {
        keep_traces: true,
        ..Default::default()
    };
    let e = execute(&p, &keep, None, None).unwrap_err();
    let text = dipc_runner::exec::error_chain(&e);
    assert!(text.starts_with("run `main`: the run would keep"), "{text}");
    // Streamed to an MCAP file, as `dipc run` does (and `dipc check` checks), its memory does
    // not depend on its length: accepted.
    dipc_runner::master::check_run(&p, &p.runs[0], &f).unwrap();
    // Decimated it fits whole: accepted by the check, which allocates nothing (a 10^10-step
    // simulate would reserve only 240 KB).
    p.logging.decimation = 1_000_000;
    dipc_runner::master::check_run_as(&p, &p.runs[0], &f, whole).unwrap();
}

#[test]
fn an_error_chain_prints_each_cause_once() {
    let mut p = lag_plan(&["lag"], 1.0, 0.1);
    p.events = vec![Event {
        target: var("lag", "u"),
        action: EventAction::Set,
        value: dipc_plan::Value::Real(1.0),
        when: EventTimes::At(vec![500.0]),
    }];
    let e = execute(&p, &ExecOptions::default(), None, None).unwrap_err();
    // As `dipc` prints it (anyhow, `{:#}`: every message of the source chain).
    let cli = format!("{:#}", anyhow::Error::new(e));
    assert_eq!(
        cli,
        "run `main`: stimulus or event is invalid: event #0 on `lag.u`: time 500 s is outside \
         the simulation [0, 1] s; move it inside or remove it"
    );
    // No message of the chain repeats its source's text.
    let e = execute(&p, &ExecOptions::default(), None, None).unwrap_err();
    let mut cur: Option<&dyn std::error::Error> = Some(&e);
    while let Some(c) = cur {
        if let Some(s) = c.source() {
            assert!(!c.to_string().contains(&s.to_string()), "{c} repeats {s}");
        }
        cur = c.source();
    }
    // A plan JSON error names the parse error once.
    let err = Plan::from_json("{").unwrap_err();
    let cli = format!("{:#}", anyhow::Error::new(err));
    assert_eq!(cli.matches("EOF while parsing").count(), 1, "{cli}");
}

fn connection(from: (&str, &str), to: (&str, &str)) -> Connection {
    Connection {
        from: var(from.0, from.1),
        to: var(to.0, to.1),
        gain: 1.0,
        offset: 0.0,
        noise: None,
    }
}

#[test]
fn timing_warnings_flag_a_controller_stepped_before_its_plant_or_under_jacobi() {
    use dipc_runner::master::timing_warnings;
    let ids = |n: &str| Some(if n == "ctrl" { "FlqgController" } else { "Lag" }.to_string());
    // The intended wiring: plant declared first, Gauss–Seidel. The ctrl → plant connection is
    // one step old, but it is on a loop: nothing to warn about.
    let mut p = lag_plan(&["plant", "ctrl"], 1.0, 0.1);
    p.connections = vec![
        connection(("plant", "y"), ("ctrl", "y_theta1")),
        connection(("ctrl", "u"), ("plant", "u")),
    ];
    assert_eq!(timing_warnings(&p, &ids), Vec::<String>::new());
    // The controller declared first.
    p.instances.reverse();
    let w = timing_warnings(&p, &ids);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].starts_with("FlqgController `ctrl` expects its measurements (`ctrl.y_theta1`)"));
    assert!(w[0].contains("`plant` is declared after it"), "{}", w[0]);
    // Jacobi, either order.
    p.simulation.algorithm = Algorithm::Jacobi;
    for _ in 0..2 {
        let w = timing_warnings(&p, &ids);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("Jacobi"), "{}", w[0]);
        p.instances.reverse();
    }
    // Not a controller: no controller warning.
    let not_ctrl = |_: &str| Some("Lag".to_string());
    assert_eq!(timing_warnings(&p, &not_ctrl), Vec::<String>::new());
}

#[test]
fn timing_warnings_note_an_avoidable_one_step_delay_under_gauss_seidel() {
    use dipc_runner::master::timing_warnings;
    let ids = |_: &str| Some("Lag".to_string());
    // a ← b only (no loop), a declared first: a sees b one step old; swapping removes it.
    let mut p = lag_plan(&["a", "b"], 1.0, 0.1);
    p.connections = vec![connection(("b", "y"), ("a", "u"))];
    let w = timing_warnings(&p, &ids);
    assert_eq!(
        w,
        ["`a` is declared before `b`, which drives `a.u`: under Gauss–Seidel `a` steps first and \
          sees those outputs one step old; declare `b` first to remove the delay"]
    );
    p.instances.reverse();
    assert_eq!(timing_warnings(&p, &ids), Vec::<String>::new());
    // The two-integrator loop: unavoidable, not reported.
    let p = oscillator(Algorithm::GaussSeidel);
    assert_eq!(timing_warnings(&p, &ids), Vec::<String>::new());
}

#[test]
fn ros1_and_json_mcap_files_carry_the_same_values_and_the_report_reader_reads_both() {
    let mut p = lag_plan(&["plant"], 1.0, 0.1);
    p.stimuli = vec![Stimulus {
        target: var("plant", "u"),
        signal: Signal::Constant { value: 0.75 },
        mode: StimulusMode::Set,
    }];
    let mut files = Vec::new();
    let dirs: Vec<_> = (0..2)
        .map(|_| tempfile::tempdir_in(scratch_dir()).unwrap())
        .collect();
    for (encoding, dir) in [MessageEncoding::Ros1, MessageEncoding::Json]
        .into_iter()
        .zip(&dirs)
    {
        let opts = ExecOptions {
            out_dir: Some(dir.path().to_path_buf()),
            mcap: McapOptions {
                encoding,
                ..Default::default()
            },
            ..Default::default()
        };
        let report = execute(&p, &opts, None, None).unwrap();
        assert!(report.success());
        files.push(report.runs[0].mcap.clone().unwrap());
    }
    let encodings = |f: &std::path::Path| {
        let bytes = std::fs::read(f).unwrap();
        let mut e: Vec<(String, String)> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| {
                let m = m.unwrap();
                (m.channel.topic.clone(), m.channel.message_encoding.clone())
            })
            .collect();
        e.dedup();
        e
    };
    assert!(encodings(&files[0]).contains(&("/fmu/plant".into(), "ros1".into())));
    assert!(encodings(&files[1]).contains(&("/fmu/plant".into(), "json".into())));
    // 11 communication points; a stimulus sample is applied before each of the 10 steps.
    for (topic, n) in [("/fmu/plant", 11), ("/stimulus/plant", 10)] {
        let (r, j) = (read_topic(&files[0], topic), read_topic(&files[1], topic));
        assert_eq!(r.len(), n, "{topic}");
        assert_eq!(r, j, "{topic}");
    }
}

#[cfg(target_os = "linux")]
#[test]
fn an_mcap_that_cannot_be_written_fails_the_run_keeps_its_metrics_and_leaves_no_partial_file() {
    // The run's file is a symlink to /dev/full: it opens, and every write fails with ENOSPC.
    let mut p = lag_plan(&["plant"], 20.0, 0.01);
    p.stimuli = vec![Stimulus {
        target: var("plant", "u"),
        signal: Signal::Constant { value: 1.0 },
        mode: StimulusMode::Set,
    }];
    p.metrics = vec![Metric {
        name: "rmse_y".into(),
        kind: MetricKind::Rmse,
        signal: var("plant", "y"),
        reference: 0.0,
        window: None,
    }];
    let out = tempfile::tempdir_in(scratch_dir()).unwrap();
    let file = out.path().join("main.mcap");
    std::os::unix::fs::symlink("/dev/full", &file).unwrap();
    let opts = ExecOptions {
        out_dir: Some(out.path().to_path_buf()),
        ..Default::default()
    };
    let report = execute(&p, &opts, None, None).unwrap();
    let run = &report.runs[0];
    let RunStatus::Failed(msg) = &run.status else {
        panic!("expected a failure, got {:?}", run.status)
    };
    assert!(msg.contains("MCAP file was not written"), "{msg}");
    assert!(msg.contains("partial file was removed"), "{msg}");
    assert!(run.mcap.is_none());
    assert!(
        std::fs::symlink_metadata(&file).is_err(),
        "nothing left at {file:?}"
    );
    let rmse = run
        .metric("rmse_y")
        .expect("the simulation's metrics are kept");
    // The same run with a writable file: the metric is the one the failed write kept.
    let ok_dir = tempfile::tempdir_in(scratch_dir()).unwrap();
    let ok_opts = ExecOptions {
        out_dir: Some(ok_dir.path().to_path_buf()),
        ..Default::default()
    };
    let ok = execute(&p, &ok_opts, None, None).unwrap();
    assert!(ok.success());
    assert!(rmse > 0.0, "{rmse}");
    assert_eq!(ok.runs[0].metric("rmse_y"), Some(rmse));
}

#[test]
fn a_streaming_run_whose_mcap_cannot_be_created_still_runs_to_its_end() {
    // 50 000 steps: more than a stream ring holds, so a loop waiting for a writer that never
    // started would hang here.
    let mut p = lag_plan(&["lag"], 50.0, 0.001);
    assert!(p.step_count() > dipc_runner::column::STREAM_POINTS as u64);
    p.metrics = vec![Metric {
        name: "y_end".into(),
        signal: var("lag", "y"),
        kind: MetricKind::Final,
        reference: 0.0,
        window: None,
    }];
    let out = tempfile::tempdir_in(scratch_dir()).unwrap();
    std::fs::create_dir(out.path().join("main.mcap")).unwrap();
    let opts = ExecOptions {
        out_dir: Some(out.path().to_path_buf()),
        ..Default::default()
    };
    let report = execute(&p, &opts, None, None).unwrap();
    let run = &report.runs[0];
    let RunStatus::Failed(msg) = &run.status else {
        panic!("{:?}", run.status)
    };
    assert!(msg.contains("cannot create"), "{msg}");
    assert!(run.metric("y_end").is_some(), "the simulation completed");
}
