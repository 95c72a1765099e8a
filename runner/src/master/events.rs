//! Events in the master (docs/master-algorithm.md, "Value of an input target at point k"): which
//! input each plan event changes — an input of any base type, with a value of that type
//! ([`binding::event_value`]) — and applying the occurrences due at a point to the targets' held
//! values. A Real, Integer, enumeration or Boolean held value is a number (`Target::held`); a
//! String's held value lives in the input's own fixed-size buffer, which the master passes to
//! fmi2SetString, so an event copies the bytes its schedule prepared at setup and allocates
//! nothing.

use dipc_plan::binding;
use dipc_plan::{EventAction, Value};
use fmi2_md::ScalarVariable;

use super::{kind_of, Kind, Prepared, SetupError};
use crate::stimuli::EventValue;

/// The master's kind of an event's target, once the binding rules hold for the event.
pub(super) fn event_kind(e: &dipc_plan::Event, sv: &ScalarVariable) -> Result<Kind, SetupError> {
    binding::event_value(&e.target, sv, e.action, &e.value)?;
    let bt = binding::base_type(&e.target, sv)?;
    kind_of(bt).ok_or_else(|| SetupError::Plan(format!("internal: event on `{}`", e.target)))
}

/// The value a String input holds before any event: its last assignment (parameters, then the
/// run's overrides), else its modelDescription start, else "".
pub(super) fn initial_string<'a>(
    sv: &'a ScalarVariable,
    assigned: impl DoubleEndedIterator<Item = (&'a dipc_plan::VarRef, &'a Value)>,
    target: &dipc_plan::VarRef,
) -> &'a str {
    assigned
        .rev()
        .find_map(|(v, value)| match value {
            Value::String(s) if v == target => Some(s.as_str()),
            _ => None,
        })
        .or_else(|| sv.string.as_ref()?.start.as_deref())
        .unwrap_or("")
}

/// `held + x` for an `add` event: Reals add in f64; Integers add exactly (both are integers far
/// below 2^53) and saturate at the i32 range, so a long `every … += 1` cannot wrap around.
fn added(kind: Kind, held: f64, x: f64) -> f64 {
    match kind {
        Kind::Int => (held + x).clamp(i32::MIN as f64, i32::MAX as f64),
        _ => held + x,
    }
}

impl Prepared {
    /// Apply the events due at point k, in plan order, to the held values of their targets.
    pub(super) fn apply_events(&mut self, k: u64) {
        for j in self.schedule.due_range(k) {
            let e = self.schedule.entries()[j];
            let t = &mut self.targets[self.event_target[e.event_index]];
            match (e.value, e.action) {
                (EventValue::Number(x), EventAction::Set) => t.held = x,
                (EventValue::Number(x), EventAction::Add) => t.held = added(t.kind, t.held, x),
                // Strings are set only (the schedule refuses `add`).
                (EventValue::Text(i), _) => {
                    self.ins[t.inst].s_val[t.slot].store(self.schedule.text(i));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integer_adds_saturate_and_real_adds_do_not() {
        assert_eq!(added(Kind::Int, 3.0, -5.0), -2.0);
        assert_eq!(added(Kind::Int, i32::MAX as f64, 1.0), i32::MAX as f64);
        assert_eq!(added(Kind::Int, i32::MIN as f64, -7.0), i32::MIN as f64);
        assert_eq!(added(Kind::Real, 1e300, 1e300), 2e300);
    }
}
