//! Which value a logged input shows at an event time (docs/runner.md, "Logged inputs"): the row
//! at t_k holds what the FMU reports after the step that ended at t_k — for an input, the value
//! it held during that step, before the events and stimuli of t_k are set (as fmpy's
//! `simulate_fmu` and the FMI Cross-Check results record it). The `/stimulus` channel's `applied`
//! at t_k is the value set at t_k for the step from t_k. So for an input the master drives,
//! `applied[k] == logged[k + 1]` at every point, bit for bit, and an event's value shows in the
//! log from the next point on. The row at t_0 is read after initialization, which set u_0.

mod common;
mod probe;

use common::*;
use dipc_plan::*;
use dipc_runner::master::{simulate, RunContext};
use probe::*;

#[test]
fn a_logged_input_shows_at_t_k_plus_1_the_value_applied_at_t_k() {
    let mut plan = probe_plan(&["a"], 1.0, 0.01);
    plan.logging.variables = vec![var("a", "ri"), var("a", "ii"), var("a", "ro")];
    plan.stimuli = vec![Stimulus {
        target: var("a", "ri"),
        signal: Signal::Sine {
            amplitude: 1.0,
            freq_hz: 1.7,
            phase: 0.3,
            offset: 0.0,
        },
        mode: StimulusMode::Set,
    }];
    plan.events = vec![Event {
        target: var("a", "ii"),
        action: EventAction::Set,
        value: Value::Integer(5),
        when: EventTimes::At(vec![0.3]),
    }];
    let fmus = dipc_runner::exec::load_fmus(&plan).unwrap();
    let ctx = RunContext::new(&fmus);
    let r = simulate(&plan, &plan.runs[0], &ctx).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let t = &r.trace;
    let logged = t.logged("a", "ri").unwrap();
    let applied = &t.stimuli[0].applied;
    assert_eq!(applied.len(), 100);
    for k in 0..100 {
        assert_eq!(
            applied.get(k).to_bits(),
            logged[k + 1].to_bits(),
            "point {k}"
        );
    }
    // At t_0 the row is read after initialization, which set u_0: it shows u_0 too.
    assert_eq!(logged[0].to_bits(), applied.get(0).to_bits());
    // The FMU's echo of the input (`ro` at t_k+1 = the input of the step from t_k) agrees.
    assert_eq!(t.logged("a", "ro").unwrap()[1..], logged[1..]);
    // The event at t = 0.3 s (k = 30): the row at 0.3 s still shows the value before it.
    let ii = t.logged("a", "ii").unwrap();
    assert_eq!((ii[30], ii[31]), (0.0, 5.0));
}
