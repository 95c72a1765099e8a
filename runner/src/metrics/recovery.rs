//! `recovered`: did a run come back to rest? 1 when every bound's signal stayed within its limit
//! over the whole window and ended inside its band over the window's trailing `tail` seconds,
//! else 0 (`docs/metrics.md`). An accumulator over `(t, y)` samples fed in time order: the
//! master's [`super::Accumulator`] feeds it one window sample per communication point.

/// The verdict of one signal, built sample by sample: no history is kept. The tail's start
/// (`to − tail`, at most the last sample) is known only at the end, so the accumulator keeps the
/// time of the latest sample outside the band: the tail is inside iff that time is before it.
#[derive(Debug, Clone)]
pub struct RecoveryAccumulator {
    limit: Option<f64>,
    band: f64,
    /// No sample so far beyond the limit (or non-finite).
    within_limit: bool,
    /// Time of the latest sample outside the band (or NaN); −∞ if none.
    last_outside: f64,
    /// Time of the latest sample; NaN before the first.
    last_t: f64,
}

impl RecoveryAccumulator {
    /// `limit` bounds |y| everywhere (None: unbounded); `band` bounds |y| over the tail.
    pub fn new(limit: Option<f64>, band: f64) -> Self {
        RecoveryAccumulator {
            limit,
            band,
            within_limit: true,
            last_outside: f64::NEG_INFINITY,
            last_t: f64::NAN,
        }
    }

    /// One sample of the window, in time order. A NaN or ±∞ counts as outside everything: a
    /// signal that diverged did not recover.
    pub fn push(&mut self, t: f64, y: f64) {
        let a = y.abs();
        if !a.is_finite() || self.limit.is_some_and(|l| a > l) {
            self.within_limit = false;
        }
        if a.is_nan() || a > self.band {
            self.last_outside = t;
        }
        self.last_t = t;
    }

    /// Recovered over a window ending at `to`: always within the limit, and inside the band
    /// over the last `tail` seconds (which always hold the last sample, even when `tail` is
    /// shorter than a step). False without samples.
    pub fn recovered(&self, to: f64, tail: f64) -> bool {
        if self.last_t.is_nan() {
            return false;
        }
        let tail_start = (to - tail).min(self.last_t);
        self.within_limit && self.last_outside < tail_start - super::WINDOW_TOLERANCE
    }
}

#[cfg(test)]
mod tests {
    use crate::metrics::evaluate;
    use dipc_plan::{Metric, MetricKind, RecoveryBound, VarRef, Window};
    use std::f64::consts::FRAC_PI_2;

    fn var(name: &str) -> VarRef {
        VarRef {
            instance: "plant".into(),
            variable: name.into(),
        }
    }

    fn metric(limit: Option<f64>, band: f64, tail: f64, also: Vec<RecoveryBound>) -> Metric {
        Metric {
            name: "rec".into(),
            signal: var("theta1"),
            kind: MetricKind::Recovered {
                limit,
                band,
                tail,
                also,
            },
            reference: 0.0,
            window: None,
        }
    }

    /// The definition, written the obvious way over whole arrays.
    fn reference(t: &[f64], y: &[f64], limit: Option<f64>, band: f64, tail: f64) -> f64 {
        let to = *t.last().unwrap();
        let ok_limit = y
            .iter()
            .all(|v| v.is_finite() && limit.is_none_or(|l| v.abs() <= l));
        let ok_band = t
            .iter()
            .zip(y)
            .filter(|(&ti, _)| ti >= to - tail - 1e-9)
            .all(|(_, v)| v.abs() <= band);
        f64::from(u8::from(ok_limit && ok_band))
    }

    fn grid(n: usize, dt: f64) -> Vec<f64> {
        (0..=n).map(|k| k as f64 * dt).collect()
    }

    #[test]
    fn a_decay_recovers_and_a_divergence_or_a_late_excursion_does_not() {
        let t = grid(1500, 0.01);
        let sig = |f: &dyn Fn(f64) -> f64| t.iter().map(|&x| f(x)).collect::<Vec<_>>();
        let decay = sig(&|x| 0.5 * (-x).exp());
        let grow = sig(&|x| 0.01 * x.exp());
        let swing = sig(&|x| 1.7 * (-x).exp() * (3.0 * x).cos()); // beyond 90° at the start
        let late = sig(&|x| if x > 14.5 { 0.05 } else { 0.0 }); // leaves the band in the tail
        let early = sig(&|x| if x < 5.0 { 0.05 } else { 0.0 }); // outside the band before it
        let m =
            |y: &[f64]| evaluate(&metric(Some(FRAC_PI_2), 0.0175, 2.0, vec![]), &t, |_| y).unwrap();
        assert_eq!(m(&decay), 1.0);
        assert_eq!(m(&grow), 0.0);
        assert_eq!(m(&swing), 0.0);
        assert_eq!(m(&late), 0.0);
        assert_eq!(m(&early), 1.0);
        let mut nan = decay.clone();
        nan[700] = f64::NAN;
        assert_eq!(m(&nan), 0.0, "a NaN is a fall, not an error");
    }

    #[test]
    fn every_bound_must_hold_and_each_has_its_own_band() {
        let t = grid(1000, 0.01);
        let theta1: Vec<f64> = t.iter().map(|&x| 0.3 * (-x).exp()).collect();
        let cart: Vec<f64> = t.iter().map(|&x| 2.0 * (-0.5 * x).exp()).collect(); // 2.2 cm at 9 s
        let sig = |v: &VarRef| -> &[f64] {
            if v.variable == "theta0" {
                &cart
            } else {
                &theta1
            }
        };
        let with_cart = |band| {
            metric(
                Some(FRAC_PI_2),
                0.0175,
                1.0,
                vec![RecoveryBound {
                    signal: var("theta0"),
                    limit: None,
                    band,
                }],
            )
        };
        assert_eq!(evaluate(&with_cart(0.01), &t, sig).unwrap(), 0.0);
        assert_eq!(evaluate(&with_cart(0.05), &t, sig).unwrap(), 1.0);
        assert_eq!(with_cart(0.05).signals().count(), 2);
    }

    #[test]
    fn a_window_limits_what_is_looked_at() {
        let t = grid(1000, 0.01);
        // falls after 6 s; recovered over [0, 5] with a 1 s tail
        let y: Vec<f64> = t
            .iter()
            .map(|&x| if x > 6.0 { 3.0 } else { 0.1 * (-2.0 * x).exp() })
            .collect();
        let mut m = metric(Some(FRAC_PI_2), 0.0175, 1.0, vec![]);
        assert_eq!(evaluate(&m, &t, |_| &y).unwrap(), 0.0);
        m.window = Some(Window { from: 0.0, to: 5.0 });
        assert_eq!(evaluate(&m, &t, |_| &y).unwrap(), 1.0);
    }

    #[test]
    fn the_accumulator_agrees_with_the_definition_on_random_walks() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut ones = 0;
        for _ in 0..400 {
            let n = 50 + (next() * 300.0) as usize;
            let t = grid(n, 0.05);
            let mut y = Vec::with_capacity(t.len());
            let mut v = (next() - 0.5) * 2.0;
            for _ in &t {
                v = 0.9 * v + (next() - 0.5) * 0.2;
                y.push(v);
            }
            // Now and then a NaN (a fall) somewhere in the run.
            if next() < 0.15 {
                let last = y.len() - 1;
                let at = (next() * y.len() as f64) as usize;
                y[at.min(last)] = f64::NAN;
            }
            let limit = (next() < 0.8).then(|| 0.3 + next());
            let band = 0.02 + 0.2 * next();
            let tail = next() * 3.0;
            let want = reference(&t, &y, limit, band, tail);
            let m = metric(limit, band, tail, vec![]);
            let got = evaluate(&m, &t, |_| &y).unwrap();
            assert_eq!(got, want, "limit {limit:?} band {band} tail {tail}");
            // Fed in blocks of random lengths, as the master does.
            let mut acc = crate::metrics::Accumulator::new(&m, t.len(), Some(0.05));
            let mut at = 0;
            while at < t.len() {
                let len = (1 + (next() * 120.0) as usize).min(t.len() - at);
                acc.push_block(&t[at..at + len], &y[at..at + len]);
                at += len;
            }
            assert_eq!(acc.finish().unwrap(), want, "in blocks");
            ones += got as usize;
        }
        assert!(ones > 20 && ones < 380, "both verdicts exercised: {ones}");
    }

    #[test]
    fn bad_parameters_are_errors_naming_the_field() {
        let t = grid(10, 0.1);
        let y = vec![0.0; t.len()];
        let e = evaluate(&metric(None, 0.0, 1.0, vec![]), &t, |_| &y).unwrap_err();
        assert!(
            e.to_string().contains("`band` must be finite and > 0"),
            "{e}"
        );
        let e = evaluate(&metric(Some(-1.0), 0.1, 1.0, vec![]), &t, |_| &y).unwrap_err();
        assert!(e.to_string().contains("`limit`"), "{e}");
        let e = evaluate(&metric(None, 0.1, f64::NAN, vec![]), &t, |_| &y).unwrap_err();
        assert!(e.to_string().contains("`tail`"), "{e}");
    }
}
