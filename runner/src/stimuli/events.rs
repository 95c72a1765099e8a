//! Timed events: each `at`/`every` of the plan expanded, once at setup, into occurrences at
//! communication points (the grid rules of [`Simulation::event_points`]), sorted by point and plan
//! order, with the value of each prepared in the form the master stores ([`EventValue`]: a number,
//! or the index of a String's bytes), so that [`EventSchedule::due`] and applying what it returns
//! allocate nothing.

use super::StimulusError;
use dipc_plan::{Algorithm, Event, EventAction, GridError, Simulation, Value};

/// What an occurrence writes into (or adds to) its target's held value, prepared when the
/// schedule is built so that applying it copies a number or bytes and allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventValue {
    /// A Real; an Integer or enumeration item (exact in an f64); a Boolean as 0 or 1.
    Number(f64),
    /// A String: its bytes are [`EventSchedule::text`] of this index.
    Text(usize),
}

/// One event occurrence mapped to the communication point at index `step`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduledEvent {
    /// Index of the event in the plan's `events`.
    pub event_index: usize,
    /// Communication-point index k, `t_k = start + k·step`.
    pub step: u64,
    pub action: EventAction,
    pub value: EventValue,
}

/// All event occurrences of a run, sorted by communication point and then plan order.
#[derive(Debug, Clone, Default)]
pub struct EventSchedule {
    entries: Vec<ScheduledEvent>,
    /// Index of the first entry at or after the last point asked for.
    cursor: usize,
    /// The String values of the events, one per String event (not per occurrence).
    texts: Vec<Box<[u8]>>,
}

impl EventSchedule {
    /// Maps event times to communication-point indices k (t_k = start + k*step, k in 0..=n_steps)
    /// by the plan's grid rules ([`Simulation::event_points`], which the DSL's checker applies
    /// too): a time not on the grid (tolerance [`dipc_plan::GRID_TOLERANCE`]·step) or outside
    /// [start, stop] is an error naming the event; `every` expands from `first` by `period` while
    /// t ≤ stop (computed as first + i·period, no drift).
    pub fn new(
        events: &[Event],
        start: f64,
        step: f64,
        n_steps: u64,
    ) -> Result<Self, StimulusError> {
        let sim = Simulation {
            start,
            stop: start + n_steps as f64 * step,
            step,
            algorithm: Algorithm::GaussSeidel,
            tolerance: None,
        };
        EventSchedule::on(events, &sim)
    }

    /// The same on the grid of `sim` itself, a shorter final step included.
    pub fn on(events: &[Event], sim: &Simulation) -> Result<Self, StimulusError> {
        let (start, step) = (sim.start, sim.step);
        if !(start.is_finite() && step.is_finite() && step > 0.0) {
            return Err(StimulusError::InvalidGrid { start, step });
        }
        // Sized once (a count first), so that setup allocates the same whatever the run's length.
        let mut count = 0usize;
        for ev in events {
            let _ = sim.event_points(&ev.when, |_| count += 1);
        }
        let mut entries = Vec::with_capacity(count);
        let mut texts = Vec::new();
        for (index, ev) in events.iter().enumerate() {
            let target = || ev.target.to_string();
            let invalid = |message: String| StimulusError::InvalidEvent {
                index,
                target: target(),
                message,
            };
            let value = match &ev.value {
                Value::Real(x) if !x.is_finite() => {
                    return Err(invalid(format!("value must be finite, got {x}")))
                }
                Value::Real(x) => EventValue::Number(*x),
                Value::Integer(i) => EventValue::Number(*i as f64),
                Value::Boolean(b) => EventValue::Number(*b as i32 as f64),
                Value::String(_) if ev.action == EventAction::Add => {
                    return Err(invalid("a String value cannot be added; use `set`".into()))
                }
                Value::String(s) if s.contains('\0') => {
                    return Err(invalid(format!(
                        "a String value cannot contain a NUL character, got {s:?}"
                    )))
                }
                Value::String(s) => {
                    texts.push(s.as_bytes().into());
                    EventValue::Text(texts.len() - 1)
                }
            };
            if ev.action == EventAction::Add && matches!(ev.value, Value::Boolean(_)) {
                return Err(invalid("a Boolean value cannot be added; use `set`".into()));
            }
            let each = |k: u64| {
                entries.push(ScheduledEvent {
                    event_index: index,
                    step: k,
                    action: ev.action,
                    value,
                })
            };
            sim.event_points(&ev.when, each).map_err(|(_, e)| match e {
                GridError::Outside { time, start, stop } => StimulusError::EventOutsideRun {
                    index,
                    target: target(),
                    time,
                    start,
                    stop,
                },
                GridError::OffGrid { time, below, above } => StimulusError::EventOffGrid {
                    index,
                    target: target(),
                    time,
                    step,
                    below,
                    above,
                },
                GridError::Period { period, step } => StimulusError::InvalidEvent {
                    index,
                    target: target(),
                    message: format!(
                        "`period` ({period} s) must be finite and at least one communication \
                             step ({step} s)"
                    ),
                },
            })?;
        }
        // Stable: equal points keep plan order (and list order within one event).
        entries.sort_by_key(|e| (e.step, e.event_index));
        Ok(EventSchedule {
            entries,
            cursor: 0,
            texts,
        })
    }

    /// The bytes of the String value [`EventValue::Text`]`(i)` (UTF-8, no NUL).
    pub fn text(&self, i: usize) -> &[u8] {
        &self.texts[i]
    }

    /// The events due at point k, in plan order; cheap, no allocation (keep a cursor into a sorted Vec).
    ///
    /// Asking for the same k again returns the same events; asking for increasing k costs O(1)
    /// amortized, any other order a binary search.
    pub fn due(&mut self, k: u64) -> &[ScheduledEvent] {
        let r = self.due_range(k);
        &self.entries[r]
    }

    /// [`EventSchedule::due`] as indices into [`EventSchedule::entries`], for callers that also
    /// need [`EventSchedule::text`] while they go through the occurrences.
    pub fn due_range(&mut self, k: u64) -> std::ops::Range<usize> {
        let e = &self.entries;
        let mut c = self.cursor.min(e.len());
        if c > 0 && e[c - 1].step >= k {
            c = e.partition_point(|x| x.step < k);
        }
        while c < e.len() && e[c].step < k {
            c += 1;
        }
        let mut end = c;
        while end < e.len() && e[end].step == k {
            end += 1;
        }
        self.cursor = c;
        c..end
    }

    /// Every occurrence, sorted by point and plan order.
    pub fn entries(&self) -> &[ScheduledEvent] {
        &self.entries
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dipc_plan::{EventTimes, VarRef};
    use rand_chacha::rand_core::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn ev(action: EventAction, value: f64, when: EventTimes) -> Event {
        typed(action, Value::Real(value), when)
    }

    fn typed(action: EventAction, value: Value, when: EventTimes) -> Event {
        Event {
            target: VarRef {
                instance: "plant".into(),
                variable: "shift_theta0".into(),
            },
            action,
            value,
            when,
        }
    }

    #[test]
    fn typed_values_are_prepared_as_numbers_and_strings_once_per_event() {
        let at = |t: f64| EventTimes::At(vec![t]);
        let evs = [
            typed(EventAction::Set, Value::Integer(-4), at(0.1)),
            typed(EventAction::Set, Value::Boolean(true), at(0.1)),
            typed(EventAction::Set, Value::String("on".into()), at(0.2)),
            typed(
                EventAction::Set,
                Value::String("off".into()),
                EventTimes::Every {
                    first: 0.3,
                    period: 0.3,
                },
            ),
        ];
        let mut s = EventSchedule::new(&evs, 0.0, 0.1, 10).unwrap();
        let values: Vec<EventValue> = s.due(1).iter().map(|e| e.value).collect();
        assert_eq!(values, [EventValue::Number(-4.0), EventValue::Number(1.0)]);
        assert_eq!(s.due(2)[0].value, EventValue::Text(0));
        assert_eq!(s.text(0), b"on");
        // Three occurrences of the `every`, one stored String.
        let off: Vec<_> = s.entries().iter().filter(|e| e.event_index == 3).collect();
        assert_eq!(off.len(), 3);
        assert!(off.iter().all(|e| e.value == EventValue::Text(1)));
        assert_eq!(s.text(1), b"off");
        for (value, word) in [
            (Value::String("x".into()), "String"),
            (Value::Boolean(false), "Boolean"),
        ] {
            let e = EventSchedule::new(&[typed(EventAction::Add, value, at(0.1))], 0.0, 0.1, 10);
            assert!(e.unwrap_err().to_string().contains(word));
        }
        let nul = typed(EventAction::Set, Value::String("a\0b".into()), at(0.1));
        let e = EventSchedule::new(&[nul], 0.0, 0.1, 10).unwrap_err();
        assert!(e.to_string().contains("NUL"), "{e}");
    }

    #[test]
    fn explicit_times_map_to_grid_indices() {
        let evs = [ev(
            EventAction::Set,
            1.0,
            EventTimes::At(vec![0.0, 0.3, 1.2]),
        )];
        let s = EventSchedule::new(&evs, 0.0, 0.1, 20).unwrap();
        let ks: Vec<u64> = s.entries().iter().map(|e| e.step).collect();
        assert_eq!(ks, [0, 3, 12]);
    }

    #[test]
    fn grid_with_nonzero_start_is_respected() {
        let evs = [ev(EventAction::Add, 1.0, EventTimes::At(vec![10.5]))];
        let s = EventSchedule::new(&evs, 10.0, 0.25, 8).unwrap();
        assert_eq!(s.entries()[0].step, 2);
    }

    #[test]
    fn every_expands_up_to_and_including_stop_without_drift() {
        // The paper's disturbance: every 40 s in a 120 s run at a 1 ms step.
        let evs = [ev(
            EventAction::Add,
            0.5,
            EventTimes::Every {
                first: 40.0,
                period: 40.0,
            },
        )];
        let s = EventSchedule::new(&evs, 0.0, 0.001, 120_000).unwrap();
        let ks: Vec<u64> = s.entries().iter().map(|e| e.step).collect();
        assert_eq!(ks, [40_000, 80_000, 120_000]);
        // A period of 0.1 s over 1000 s: repeated addition would drift off the grid.
        let evs = [ev(
            EventAction::Set,
            0.0,
            EventTimes::Every {
                first: 0.0,
                period: 0.1,
            },
        )];
        let s = EventSchedule::new(&evs, 0.0, 0.001, 1_000_000).unwrap();
        assert_eq!(s.entries().len(), 10_001);
        assert!(s
            .entries()
            .iter()
            .enumerate()
            .all(|(i, e)| e.step == 100 * i as u64));
    }

    #[test]
    fn off_grid_time_is_an_error_naming_event_and_neighbours() {
        let evs = [
            ev(EventAction::Set, 1.0, EventTimes::At(vec![0.2])),
            ev(EventAction::Set, 1.0, EventTimes::At(vec![0.25])),
        ];
        let e = EventSchedule::new(&evs, 0.0, 0.1, 10).unwrap_err();
        match &e {
            StimulusError::EventOffGrid {
                index,
                below,
                above,
                ..
            } => {
                assert_eq!(*index, 1);
                assert!((below - 0.2).abs() < 1e-12 && (above - 0.3).abs() < 1e-12);
            }
            other => panic!("wrong error {other:?}"),
        }
        assert!(e.to_string().contains("plant.shift_theta0"), "{e}");
        // Every with a period that is not a multiple of the step fails on its second time.
        let evs = [ev(
            EventAction::Set,
            1.0,
            EventTimes::Every {
                first: 0.0,
                period: 0.15,
            },
        )];
        assert!(matches!(
            EventSchedule::new(&evs, 0.0, 0.1, 10),
            Err(StimulusError::EventOffGrid { .. })
        ));
    }

    #[test]
    fn time_outside_the_run_is_an_error() {
        for t in [-0.1, 1.1, f64::NAN] {
            let evs = [ev(EventAction::Set, 1.0, EventTimes::At(vec![t]))];
            assert!(
                matches!(
                    EventSchedule::new(&evs, 0.0, 0.1, 10),
                    Err(StimulusError::EventOutsideRun { .. })
                ),
                "t = {t}"
            );
            let every = EventTimes::Every {
                first: t,
                period: 0.1,
            };
            let e = EventSchedule::new(&[ev(EventAction::Set, 1.0, every)], 0.0, 0.1, 10);
            assert!(
                matches!(e, Err(StimulusError::EventOutsideRun { .. })),
                "every from {t}: {e:?}"
            );
        }
    }

    #[test]
    fn invalid_period_and_value_are_errors() {
        for period in [0.0, -1.0, f64::NAN, 1e-15, 0.05] {
            let evs = [ev(
                EventAction::Set,
                1.0,
                EventTimes::Every { first: 0.0, period },
            )];
            let e = EventSchedule::new(&evs, 0.0, 0.1, 10).unwrap_err();
            assert!(e.to_string().contains("period"), "{e}");
        }
        let evs = [ev(EventAction::Set, f64::NAN, EventTimes::At(vec![0.0]))];
        let e = EventSchedule::new(&evs, 0.0, 0.1, 10).unwrap_err();
        assert!(
            matches!(e, StimulusError::InvalidEvent { index: 0, ref message, .. } if message.contains("finite")),
            "{e}"
        );
        assert!(matches!(
            EventSchedule::new(&[], 0.0, 0.0, 10),
            Err(StimulusError::InvalidGrid { .. })
        ));
    }

    #[test]
    fn due_returns_each_occurrence_once_in_point_then_plan_order() {
        let evs = [
            ev(EventAction::Set, 1.0, EventTimes::At(vec![0.5, 0.2])),
            ev(
                EventAction::Add,
                2.0,
                EventTimes::Every {
                    first: 0.2,
                    period: 0.3,
                },
            ),
        ];
        let mut s = EventSchedule::new(&evs, 0.0, 0.1, 10).unwrap();
        let ks: Vec<(u64, usize)> = s
            .entries()
            .iter()
            .map(|e| (e.step, e.event_index))
            .collect();
        assert_eq!(ks, [(2, 0), (2, 1), (5, 0), (5, 1), (8, 1)]);
        let mut seen = Vec::new();
        for k in 0..=10 {
            for e in s.due(k) {
                assert_eq!(e.step, k);
                seen.push((e.step, e.event_index));
            }
        }
        assert_eq!(seen, ks);
        let at2: Vec<usize> = s.due(2).iter().map(|e| e.event_index).collect();
        assert_eq!(
            at2,
            [0, 1],
            "asking again (and going back) gives the same events"
        );
        assert!(s.due(3).is_empty());
        assert_eq!(s.due(8).len(), 1);
        assert!(s.due(11).is_empty());
        assert_eq!(s.due(5).len(), 2);
    }

    #[test]
    fn due_matches_a_brute_force_filter_for_random_schedules_and_queries() {
        let mut rng = ChaCha8Rng::seed_from_u64(2024);
        let mut below = |n: u64| rng.next_u64() % n;
        for _ in 0..50 {
            let n_steps = 1 + below(200);
            let step = 0.01;
            let evs: Vec<Event> = (0..below(6))
                .map(|_| {
                    let when = if below(3) == 0 {
                        EventTimes::Every {
                            first: below(n_steps + 1) as f64 * step,
                            period: (1 + below(50)) as f64 * step,
                        }
                    } else {
                        EventTimes::At(
                            (0..below(5))
                                .map(|_| below(n_steps + 1) as f64 * step)
                                .collect(),
                        )
                    };
                    ev(EventAction::Add, below(100) as f64, when)
                })
                .collect();
            let mut s = EventSchedule::new(&evs, 0.0, step, n_steps).unwrap();
            let all = s.entries().to_vec();
            for (i, e) in evs.iter().enumerate() {
                let want = match e.when {
                    EventTimes::At(ref v) => v.len() as u64,
                    EventTimes::Every { first, period } => {
                        let (f, p) = (
                            (first / step).round() as u64,
                            (period / step).round() as u64,
                        );
                        (n_steps - f) / p + 1
                    }
                };
                let got = all.iter().filter(|x| x.event_index == i).count() as u64;
                assert_eq!(got, want, "occurrences of event {i}: {:?}", e.when);
            }
            assert!(all
                .windows(2)
                .all(|w| (w[0].step, w[0].event_index) <= (w[1].step, w[1].event_index)));
            // Mostly increasing queries with repeats, skips and jumps back.
            let mut k = 0u64;
            for _ in 0..400 {
                k = match below(10) {
                    0 => below(n_steps + 2),
                    1 => k,
                    2 => k + below(5),
                    _ => k + 1,
                };
                let want: Vec<ScheduledEvent> =
                    all.iter().copied().filter(|e| e.step == k).collect();
                assert_eq!(s.due(k), &want[..], "k = {k}");
            }
        }
    }
}
