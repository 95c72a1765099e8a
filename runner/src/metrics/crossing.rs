//! `first_exceed` / `first_enter`: the time at which |y − reference| first crosses a level, going
//! out (`exceeds`) or coming in (`enters`), measured from the window start and located by linear
//! interpolation between the two samples around the crossing, as the settling time is. `+∞` when
//! it never happens in the window; 0 when the first window sample is already on the far side
//! (`docs/metrics.md`). An accumulator over `(t, y)` samples fed in time order; it stops looking
//! after the crossing.

use dipc_plan::CrossingDirection;

#[derive(Debug, Clone)]
pub struct CrossingAccumulator {
    level: f64,
    reference: f64,
    direction: CrossingDirection,
    previous: Option<(f64, f64)>,
    /// The time of the crossing, once found.
    found: Option<f64>,
    /// The first window sample was already on the far side: the metric is 0, even when a window
    /// that starts between communication points has its first sample after its start.
    already: bool,
}

impl CrossingAccumulator {
    pub fn new(level: f64, reference: f64, direction: CrossingDirection) -> Self {
        CrossingAccumulator {
            level,
            reference,
            direction,
            previous: None,
            found: None,
            already: false,
        }
    }

    fn beyond(&self, e: f64) -> bool {
        match self.direction {
            CrossingDirection::Exceeds => e.abs() > self.level,
            CrossingDirection::Enters => e.abs() <= self.level,
        }
    }

    /// One window sample, in time order.
    pub fn push(&mut self, t: f64, y: f64) {
        if self.found.is_some() {
            return;
        }
        let e = y - self.reference;
        if self.beyond(e) {
            let at = match self.previous {
                None => {
                    self.already = true;
                    t
                }
                Some((t0, e0)) => {
                    // The chord from (t0, e0) to (t, e) meets the edge on the outer sample's side.
                    let outer = match self.direction {
                        CrossingDirection::Exceeds => e,
                        CrossingDirection::Enters => e0,
                    };
                    let edge = self.level.copysign(outer);
                    let s = ((edge - e0) / (e - e0)).clamp(0.0, 1.0);
                    t0 + s * (t - t0)
                }
            };
            self.found = Some(at);
        }
        self.previous = Some((t, e));
    }

    /// Seconds from the window start `from` to the crossing; `+∞` if there was none.
    pub fn time_from(&self, from: f64) -> f64 {
        if self.already {
            return 0.0;
        }
        self.found.map_or(f64::INFINITY, |at| (at - from).max(0.0))
    }
}

#[cfg(test)]
mod tests {
    use crate::metrics::compute;
    use dipc_plan::{CrossingDirection, Metric, MetricKind, VarRef, Window};

    fn metric(level: f64, direction: CrossingDirection, reference: f64) -> Metric {
        Metric {
            name: "cross".into(),
            signal: VarRef {
                instance: "plant".into(),
                variable: "theta1".into(),
            },
            kind: MetricKind::FirstCrossing { level, direction },
            reference,
            window: None,
        }
    }

    fn grid(n: usize, dt: f64) -> Vec<f64> {
        (0..=n).map(|k| k as f64 * dt).collect()
    }

    #[test]
    fn an_exponential_growth_exceeds_at_its_analytic_time() {
        // y = −0.01 e^{t}: |y| > 0.5 from t = ln 50; the chord of the convex |y| lies above it and
        // crosses earlier, by less than one step.
        for dt in [0.001, 0.01, 0.1] {
            let t = grid((6.0 / dt) as usize, dt);
            let y: Vec<f64> = t.iter().map(|&x| -0.01 * x.exp()).collect();
            let got = compute(&metric(0.5, CrossingDirection::Exceeds, 0.0), &t, &y).unwrap();
            let want = 50f64.ln();
            assert!(
                got <= want + 1e-12 && want - got < dt,
                "dt {dt}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn a_decay_enters_at_its_analytic_time_measured_from_the_window_start() {
        let dt = 0.001;
        let t = grid(10_000, dt);
        let y: Vec<f64> = t
            .iter()
            .map(|&x| if x < 2.0 { 1.0 } else { (-(x - 2.0)).exp() })
            .collect();
        let mut m = metric(0.1, CrossingDirection::Enters, 0.0);
        m.window = Some(Window {
            from: 2.0,
            to: 10.0,
        });
        let got = compute(&m, &t, &y).unwrap();
        let want = 10f64.ln(); // from 2 s
        assert!((got - want).abs() < dt * dt, "{got} vs {want}");
    }

    #[test]
    fn crossing_interpolates_and_uses_the_reference() {
        // e = y − 1: 0.2 then 0.8 with level 0.5 → crossing at half a step.
        let t = [0.0, 1.0, 2.0];
        let y = [1.2, 1.8, 1.0];
        let got = compute(&metric(0.5, CrossingDirection::Exceeds, 1.0), &t, &y).unwrap();
        assert!((got - 0.5).abs() < 1e-12, "{got}");
        // a sign change: from +0.2 to −0.8 crosses −0.5 at 0.7/1.0 of the step
        let y = [1.2, 0.2, 1.0];
        let got = compute(&metric(0.5, CrossingDirection::Exceeds, 1.0), &t, &y).unwrap();
        assert!((got - 0.7).abs() < 1e-12, "{got}");
    }

    #[test]
    fn never_is_infinite_and_already_is_zero() {
        let t = grid(100, 0.1);
        let small = vec![0.1; t.len()];
        let big = vec![2.0; t.len()];
        let ex = metric(1.0, CrossingDirection::Exceeds, 0.0);
        let en = metric(1.0, CrossingDirection::Enters, 0.0);
        assert_eq!(compute(&ex, &t, &small).unwrap(), f64::INFINITY);
        assert_eq!(compute(&ex, &t, &big).unwrap(), 0.0);
        assert_eq!(compute(&en, &t, &big).unwrap(), f64::INFINITY);
        assert_eq!(compute(&en, &t, &small).unwrap(), 0.0);
        // A window that starts between two points: its first sample (0.3 s) is 0.05 s after
        // its start, and already beyond: 0 as docs/metrics.md defines, not 0.05 (found by the
        // numpy referee of tests/test_metrics.py on random walks).
        let mut ex_w = ex.clone();
        ex_w.window = Some(dipc_plan::Window {
            from: 0.25,
            to: 5.0,
        });
        assert_eq!(compute(&ex_w, &t, &big).unwrap(), 0.0);
    }

    #[test]
    fn the_accumulator_agrees_with_a_scan_of_the_samples() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..300 {
            let t = grid(200, 0.01);
            let mut v = 0.0;
            let y: Vec<f64> = t
                .iter()
                .map(|_| {
                    v += (next() - 0.5) * 0.2;
                    v
                })
                .collect();
            let level = 0.05 + next() * 0.5;
            let got = compute(&metric(level, CrossingDirection::Exceeds, 0.0), &t, &y).unwrap();
            match y.iter().position(|x| x.abs() > level) {
                None => assert_eq!(got, f64::INFINITY),
                Some(0) => assert_eq!(got, 0.0),
                Some(i) => {
                    assert!(
                        got > t[i - 1] && got <= t[i],
                        "{got} not in ({}, {}]",
                        t[i - 1],
                        t[i]
                    );
                    // the chord meets the level exactly at `got`
                    let s = (got - t[i - 1]) / (t[i] - t[i - 1]);
                    let e = y[i - 1] + s * (y[i] - y[i - 1]);
                    assert!((e.abs() - level).abs() < 1e-9, "{e} vs {level}");
                }
            }
        }
    }

    #[test]
    fn a_level_must_be_positive() {
        let t = grid(10, 0.1);
        let y = vec![0.0; t.len()];
        let e = compute(&metric(0.0, CrossingDirection::Exceeds, 0.0), &t, &y).unwrap_err();
        assert!(
            e.to_string().contains("`level` must be finite and > 0"),
            "{e}"
        );
    }
}
