//! Where a plan's events fall, for readers that draw them (the report's disturbance markers):
//! every occurrence the master applies, by the same grid rule ([`Simulation::event_points`]) and
//! in the master's order (communication point, then plan order), so a marker sits where the
//! master acted. An occurrence at the stop time is never applied (no step follows it).

use crate::{EventAction, Plan};

/// Times (s) of the plan's applied event occurrences, each with a short description such as
/// `plant.shift_theta0 += 0.5`. A plan with an event off the grid gives no markers (the master
/// refuses such a plan, so no run of it has a trajectory to mark).
pub fn event_markers(plan: &Plan) -> Vec<(f64, String)> {
    let sim = &plan.simulation;
    let n = sim.step_count();
    let mut points: Vec<(u64, usize)> = Vec::new();
    for (index, ev) in plan.events.iter().enumerate() {
        if sim
            .event_points(&ev.when, |k| points.push((k, index)))
            .is_err()
        {
            return Vec::new();
        }
    }
    // Stable: equal points keep plan order, as the master's schedule does.
    points.sort_by_key(|&(k, _)| k);
    points
        .into_iter()
        .filter(|&(k, _)| k < n)
        .map(|(k, index)| {
            let e = &plan.events[index];
            let op = match e.action {
                EventAction::Set => "=",
                EventAction::Add => "+=",
            };
            (sim.point(k), format!("{} {op} {}", e.target, e.value))
        })
        .collect()
}
