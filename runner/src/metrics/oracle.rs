//! The implementation of `compute` on whole slices that the streaming [`super::Accumulator`]
//! replaced, kept verbatim as the test oracle: the accumulator must give the same bits and the
//! same errors (`super::tests`, randomized).

use super::*;

/// Evaluates `metric` on the samples `y[i]` taken at times `t[i]` (strictly increasing, seconds).
///
/// Samples with `from ≤ t ≤ to` (tolerance [`WINDOW_TOLERANCE`]) make up the window; without a
/// window it is `[t[0], t[last]]`. Only the window's `y` values need be finite.
pub fn compute_slices(metric: &Metric, t: &[f64], y: &[f64]) -> Result<f64, MetricError> {
    let name = || metric.name.clone();
    if t.len() != y.len() {
        return Err(MetricError::LengthMismatch {
            metric: name(),
            t: t.len(),
            y: y.len(),
        });
    }
    for (index, &v) in t.iter().enumerate() {
        if !v.is_finite() {
            return Err(MetricError::NotFinite {
                metric: name(),
                what: "time",
                index,
                value: v,
            });
        }
    }
    if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
        return Err(MetricError::NonMonotonicTime {
            metric: name(),
            index: i + 1,
            previous: t[i],
            next: t[i + 1],
        });
    }
    let reference = metric.reference;
    if !reference.is_finite() {
        return Err(MetricError::InvalidParameter {
            metric: name(),
            field: "reference",
            rule: "finite",
            value: reference,
        });
    }
    let (from, to) = match metric.window {
        Some(ref w) => {
            if !(w.from.is_finite() && w.to.is_finite() && w.from <= w.to) {
                return Err(MetricError::InvalidWindow {
                    metric: name(),
                    from: w.from,
                    to: w.to,
                });
            }
            (w.from, w.to)
        }
        None if t.is_empty() => (f64::NAN, f64::NAN),
        None => (t[0], t[t.len() - 1]),
    };
    if let (Some(&first), Some(&last)) = (t.first(), t.last()) {
        // A window past the data would silently measure less than it says (a run that failed
        // midway, a typo in the window): refuse it.
        if from < first - WINDOW_TOLERANCE || to > last + WINDOW_TOLERANCE {
            return Err(MetricError::WindowOutsideSignal {
                metric: name(),
                from,
                to,
                first,
                last,
            });
        }
    }
    let lo = t.partition_point(|&x| x < from - WINDOW_TOLERANCE);
    let hi = t.partition_point(|&x| x <= to + WINDOW_TOLERANCE);
    if lo >= hi {
        let span = match (t.first(), t.last()) {
            (Some(a), Some(b)) => format!(" over [{a}, {b}] s"),
            _ => String::new(),
        };
        return Err(MetricError::EmptyWindow {
            metric: name(),
            from,
            to,
            len: t.len(),
            span,
        });
    }
    let (tw, yw) = (&t[lo..hi], &y[lo..hi]);
    if let Some(i) = yw.iter().position(|v| !v.is_finite()) {
        return Err(MetricError::NotFinite {
            metric: name(),
            what: "signal value",
            index: lo + i,
            value: yw[i],
        });
    }
    let e = |i: usize| yw[i] - reference;
    let n = yw.len();
    let max_abs_e = || (0..n).map(|i| e(i).abs()).fold(0.0, f64::max);

    let value = match metric.kind {
        MetricKind::SettlingTime { ref band } => {
            let (field, b) = match *band {
                Band::Absolute(a) => ("band.absolute", a),
                Band::PercentOfPeak(p) => ("band.percent_of_peak", p),
            };
            if !(b.is_finite() && b >= 0.0) {
                return Err(MetricError::InvalidParameter {
                    metric: name(),
                    field,
                    rule: "finite and >= 0",
                    value: b,
                });
            }
            let half_width = match *band {
                Band::Absolute(a) => a,
                Band::PercentOfPeak(p) => p / 100.0 * max_abs_e(),
            };
            settling_time(tw, yw, reference, half_width, from)
        }
        MetricKind::Overshoot => max_abs_e(),
        MetricKind::SteadyStateError { tail } => {
            if !(tail.is_finite() && tail >= 0.0) {
                return Err(MetricError::InvalidParameter {
                    metric: name(),
                    field: "tail",
                    rule: "finite and >= 0",
                    value: tail,
                });
            }
            // The tail always holds at least the last window sample.
            let start = tw
                .partition_point(|&x| x < to - tail - WINDOW_TOLERANCE)
                .min(n - 1);
            let s: f64 = (start..n).map(|i| e(i).abs()).sum();
            s / (n - start) as f64
        }
        MetricKind::Rmse => {
            let s: f64 = (0..n).map(|i| e(i) * e(i)).sum();
            (s / n as f64).sqrt()
        }
        MetricKind::MaxAbs => yw.iter().fold(0.0, |m: f64, v| m.max(v.abs())),
        MetricKind::Final => yw[n - 1],
        // The oracle is the whole-history implementation of the kinds that predate the
        // accumulator; the later kinds are tested against their own definitions.
        MetricKind::FirstCrossing { .. } | MetricKind::Recovered { .. } => {
            unreachable!("no oracle for {:?}", metric.kind)
        }
    };
    Ok(value)
}

/// Time from `from` until |e| enters the band `[-b, b]` for good, crossing interpolated linearly.
fn settling_time(t: &[f64], y: &[f64], reference: f64, b: f64, from: f64) -> f64 {
    let n = y.len();
    let Some(j) = (0..n).rev().find(|&i| (y[i] - reference).abs() > b) else {
        return 0.0;
    };
    if j == n - 1 {
        return f64::INFINITY;
    }
    let (e0, e1) = (y[j] - reference, y[j + 1] - reference);
    // e0 is outside the band and e1 inside, so the chord crosses the edge on e0's side once.
    let edge = b.copysign(e0);
    let s = (e0 - edge) / (e0 - e1);
    let crossing = t[j] + s * (t[j + 1] - t[j]);
    (crossing - from).max(0.0)
}
