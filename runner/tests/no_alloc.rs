//! The master's step loop allocates nothing: a counting global allocator sees the same number of
//! allocations for a run of N steps and one of 100 N steps (setup cost is independent of N;
//! buffers are preallocated with capacities derived from N), so even one allocation every
//! thousand steps would show as a difference of dozens. The FMU's own C allocations do not go through
//! Rust's allocator and are not counted: this pins the runner's side.

mod common;

use common::*;
use dipc_plan::*;
use dipc_runner::column::{Column, Retention};
use dipc_runner::master::{simulate, simulate_with, RunContext};
use std::sync::atomic::{AtomicBool, Ordering};

#[global_allocator]
static GLOBAL: counting::Counting = counting::Counting;

/// A loop with everything the step path does: three instances, a noisy connection with gain,
/// set and add stimuli, periodic events on a held input, metrics, decimated logging,
/// Gauss–Seidel or Jacobi.
fn busy_plan(stop: f64, alg: Algorithm) -> Plan {
    let mut p = lag_plan(&["a", "b", "c"], stop, 0.01);
    p.simulation.algorithm = alg;
    p.logging.decimation = 3;
    p.connections = vec![Connection {
        from: var("a", "y"),
        to: var("b", "u"),
        gain: 2.0,
        offset: 0.5,
        noise: Some(Noise {
            level: NoiseLevel::Std(0.01),
            seed: 1,
        }),
    }];
    p.stimuli = vec![
        Stimulus {
            target: var("a", "u"),
            signal: Signal::Sine {
                amplitude: 1.0,
                freq_hz: 0.5,
                phase: 0.0,
                offset: 0.0,
            },
            mode: StimulusMode::Set,
        },
        Stimulus {
            target: var("b", "u"),
            signal: Signal::PulseTrain {
                amplitude: 1.0,
                period: Some(0.5),
                width: 0.1,
                start: 0.0,
            },
            mode: StimulusMode::Add,
        },
    ];
    // `c.u` is neither connected nor set by a stimulus: a periodic event adds to its held value
    // (apply_events and EventSchedule::due on the step path). The schedule is expanded at
    // setup, one entry per occurrence, so the occurrences are the last 0.5 s of the run: six in
    // every run length, and the setup allocations stay independent of N.
    p.events = vec![Event {
        target: var("c", "u"),
        action: EventAction::Add,
        value: dipc_plan::Value::Real(0.5),
        when: EventTimes::Every {
            first: stop - 0.5,
            period: 0.1,
        },
    }];
    p.metrics = vec![Metric {
        name: "rmse_b".into(),
        signal: var("b", "y"),
        kind: MetricKind::Rmse,
        reference: 0.0,
        window: None,
    }];
    p
}

fn count_allocations(plan: &Plan, logging_on: bool) -> usize {
    count_allocations_as(plan, logging_on, false)
}

/// `stream`: the trace is a ring of 16 points that a reader thread (allocating nothing) releases
/// as the loop publishes, so the loop also waits for it now and then.
fn count_allocations_as(plan: &Plan, logging_on: bool, stream: bool) -> usize {
    let fmus = dipc_runner::exec::load_fmus(plan).unwrap();
    let ctx = RunContext {
        fmus: &fmus,
        interrupt: None,
        progress: None,
        instantiate: fmi2_import::InstantiateOptions {
            logging_on,
            ..Default::default()
        },
    };
    counting::start();
    let r = if stream {
        let done = std::sync::Arc::new(AtomicBool::new(false));
        let mut reader = None;
        let r = simulate_with(
            plan,
            &plan.runs[0],
            &ctx,
            Retention::Stream { points: 16 },
            |trace| {
                let mut cols: Vec<std::sync::Arc<Column>> = vec![trace.logged_k.clone()];
                cols.extend(trace.instances.iter().map(|i| i.rows.clone()));
                for s in &trace.stimuli {
                    cols.extend([s.values.clone(), s.applied.clone()]);
                }
                let done = done.clone();
                reader = Some(std::thread::spawn(move || loop {
                    let finished = done.load(Ordering::Acquire);
                    for c in &cols {
                        c.release(c.len());
                    }
                    if finished {
                        return cols[0].len();
                    }
                    std::hint::spin_loop();
                }));
            },
        )
        .unwrap();
        done.store(true, Ordering::Release);
        let rows = reader.unwrap().join().unwrap();
        assert!(rows > 16, "the ring wrapped: {rows} rows");
        r
    } else {
        simulate(plan, &plan.runs[0], &ctx).unwrap()
    };
    counting::stop();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    assert_eq!(r.trace.completed, Some(plan.step_count()));
    if stream {
        assert!(r.trace.logged("c", "y").is_none(), "a ring keeps no rows");
        return counting::count();
    }
    // The events ran: `c` starts at rest with u = 0, so only they can move its state.
    let y_c = r.trace.logged("c", "y").unwrap();
    assert!(
        y_c.last().is_some_and(|y| *y > 0.1),
        "the events drove `c.u`: {:?}",
        y_c.last()
    );
    let per_instance = plan.step_count() as usize;
    let expected = if logging_on {
        // the ring's last messages plus the "dropped" note, per instance
        plan.instances.len()
            * (per_instance.min(fmi2_import::LOG_CAPACITY)
                + usize::from(per_instance > fmi2_import::LOG_CAPACITY))
    } else {
        0
    };
    assert_eq!(r.trace.messages.len(), expected);
    counting::count()
}

// One test function: the counter is global, parallel tests would disturb it.
#[test]
fn the_step_loop_allocates_nothing_for_either_algorithm() {
    for alg in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let n = count_allocations(&busy_plan(3.0, alg), false);
        let n2 = count_allocations(&busy_plan(300.0, alg), false);
        assert!(n > 0, "the counter must see setup allocations");
        assert_eq!(
            n, n2,
            "{alg:?}: {n} allocations for 300 steps, {n2} for 30 000"
        );
    }
    // An FMU that logs on every step (every instance; 2000 and 40 000 messages each, more than
    // the log ring holds): the messages go into preallocated slots, so the count is still
    // independent of the run length, and the kept messages are bounded.
    // Streaming into rings a reader releases (the loop waits for it when it is a ring behind).
    for alg in [Algorithm::GaussSeidel, Algorithm::Jacobi] {
        let n = count_allocations_as(&busy_plan(3.0, alg), false, true);
        let n2 = count_allocations_as(&busy_plan(300.0, alg), false, true);
        assert_eq!(
            n, n2,
            "{alg:?} streaming: {n} allocations for 300 steps, {n2} for 30 000"
        );
    }
    let n = count_allocations(&busy_plan(20.0, Algorithm::GaussSeidel), true);
    let n2 = count_allocations(&busy_plan(400.0, Algorithm::GaussSeidel), true);
    assert_eq!(
        n, n2,
        "logging FMU: {n} allocations for 2000 steps, {n2} for 40 000"
    );
}
