//! The public API for readers of the files a run leaves (`dipc-report`, scripts): what they need
//! of the master's rules without reaching into its internals. [`event_times`] expands a plan's
//! events by the master's own [`EventSchedule`] (for plot markers); [`ros1`] decodes the ROS 1
//! messages [`crate::mcap_log`] writes (the schema text → field layout → values);
//! [`read_fmu_channels`] reads the `/fmu/<instance>` channels back into values, in either
//! encoding (`dipc export`); [`RunOrigin`] says which plan and run wrote a file.

use dipc_plan::EventAction;

use crate::stimuli::EventSchedule;

mod fmu_channels;
pub use crate::master::Kind;
pub use crate::mcap_log::{RunOrigin, ORIGIN_METADATA};
pub use fmu_channels::{read_fmu_channels, FmuChannel, Values};

/// Decoding the ROS 1 messages of the `/fmu/<instance>` channels: [`ros1::Layout`] parses a
/// channel's `ros1msg` schema, [`ros1::TIME_FIELD`] is the name of field 0.
pub mod ros1 {
    pub use crate::mcap_log::ros1::{Layout, TIME_FIELD};
}

/// Times (s) of the plan's events that the master applies, with a short description each: the
/// disturbance instants of the paper experiments. Expanded by the master's own
/// [`EventSchedule`], so the markers follow its rules (grid
/// tolerance, occurrences); an event at the stop time is never applied (no step follows it). A
/// plan whose events the master would refuse gives no markers.
pub fn event_times(plan: &dipc_plan::Plan) -> Vec<(f64, String)> {
    let sim = &plan.simulation;
    let n = plan.step_count();
    let Ok(schedule) = EventSchedule::on(&plan.events, sim) else {
        return Vec::new();
    };
    schedule
        .entries()
        .iter()
        .filter(|s| s.step < n)
        .map(|s| {
            let e = &plan.events[s.event_index];
            let op = match e.action {
                EventAction::Set => "=",
                EventAction::Add => "+=",
            };
            (sim.point(s.step), format!("{} {op} {}", e.target, e.value))
        })
        .collect()
}
