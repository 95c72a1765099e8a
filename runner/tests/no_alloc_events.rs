//! Events on inputs of every base type (the probe FMU, `fixtures/probe_fmu.c`, which passes each
//! input on to an output at the end of the step): the values arrive as planned, a String event's
//! start value is the input's assigned one, Integer `add`s accumulate, and applying them in the
//! step loop allocates nothing (same method as `no_alloc.rs`: as many allocations for N steps as
//! for 2N).

mod common;
mod probe;

use common::*;
use dipc_plan::*;
use dipc_runner::master::RunResult;
use probe::*;

#[global_allocator]
static GLOBAL: counting::Counting = counting::Counting;

fn event(variable: &str, action: EventAction, value: Value, when: EventTimes) -> Event {
    Event {
        target: var("a", variable),
        action,
        value,
        when,
    }
}

fn every(first: f64, period: f64) -> EventTimes {
    EventTimes::Every { first, period }
}

/// Run the probe with typed events for `stop` s at 0.01 s; the allocations during the run.
fn run(stop: f64) -> (RunResult, usize) {
    let mut plan = probe_plan(&["a"], stop, 0.01);
    plan.parameters.push(Assignment {
        target: var("a", "si"),
        value: Value::String("start".into()),
    });
    plan.events = vec![
        event("ii", EventAction::Add, Value::Integer(3), every(0.01, 0.01)),
        event(
            "bi",
            EventAction::Set,
            Value::Boolean(true),
            every(0.1, 0.2),
        ),
        event(
            "bi",
            EventAction::Set,
            Value::Boolean(false),
            every(0.2, 0.2),
        ),
        event(
            "ei",
            EventAction::Set,
            Value::Integer(3),
            EventTimes::At(vec![0.5]),
        ),
        event(
            "si",
            EventAction::Set,
            Value::String("ping".into()),
            every(0.3, 0.2),
        ),
        event(
            "si",
            EventAction::Set,
            Value::String("pong".into()),
            every(0.4, 0.2),
        ),
    ];
    counting::simulate_counted(&plan)
}

/// One test (the allocation counter is global, so no other test may run beside it).
#[test]
fn events_of_every_type_reach_their_inputs_and_allocate_nothing_per_step() {
    let (_, short) = run(2.0);
    let (_, long) = run(4.0);
    assert_eq!(short, long, "allocations grow with the step count");
    let (r, _) = run(1.0);
    let t = &r.trace;
    // The output at t_k+1 echoes the input set for the step from t_k.
    let io = t.logged("a", "io").unwrap();
    assert_eq!(
        io[2], 3.0,
        "the first add is due at t = 0.01 s: seen from 0.02 s"
    );
    assert_eq!(io[0..2], [0.0, 0.0]);
    assert_eq!(io[100], 297.0, "99 adds of 3 by t = 0.99 s");
    let bo = t.logged("a", "bo").unwrap();
    assert_eq!((bo[10], bo[11], bo[21], bo[31]), (0.0, 1.0, 0.0, 1.0));
    let eo = t.logged("a", "eo").unwrap();
    assert_eq!((eo[50], eo[51]), (1.0, 3.0));
    let li = t.instances.iter().find(|i| i.instance == "a").unwrap();
    let j = li.vars.iter().position(|v| v.name == "so").unwrap();
    let so = t.logged("a", "so").unwrap();
    let text = |k: usize| li.string(j, so[k]).unwrap();
    assert_eq!(
        text(1),
        "start",
        "the String input holds its assigned value before any event"
    );
    assert_eq!(
        (text(30), text(31), text(41), text(51)),
        ("start".into(), "ping".into(), "pong".into(), "ping".into())
    );
}
