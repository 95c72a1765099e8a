//! Metrics: scalar performance figures (settling time, overshoot, steady-state error, RMSE, ...)
//! computed from one sampled signal after a run.
//!
//! [`compute`] takes a [`Metric`] from the plan and the full-rate trajectory `(t, y)` of its signal.
//! It validates the samples, selects the window, forms the error `e = y − reference` and evaluates
//! the kind. The definitions, with formulas and the mapping onto the paper's Tables 2 and 3, are in
//! `docs/metrics.md`; this file is their executable form.

use dipc_plan::{Band, Metric, MetricKind, VarRef};

mod crossing;
mod recovery;

pub use crossing::CrossingAccumulator;
pub use recovery::RecoveryAccumulator;

/// Window edges are inclusive with this tolerance (s), so grid times that round a few ulps off a
/// stated edge are still inside. The plan's value: `Plan::check` applies the same rule before a run.
pub use dipc_plan::WINDOW_TOLERANCE;

/// Why a metric could not be computed. Each message names the metric.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricError {
    #[error("metric `{metric}`: t has {t} samples but y has {y}; pass one value per time")]
    LengthMismatch { metric: String, t: usize, y: usize },
    #[error(
        "metric `{metric}`: time is not strictly increasing at sample {index} \
         (t = {previous} then {next})"
    )]
    NonMonotonicTime {
        metric: String,
        index: usize,
        previous: f64,
        next: f64,
    },
    #[error("metric `{metric}`: {what} is not finite ({value}) at sample {index}")]
    NotFinite {
        metric: String,
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error("metric `{metric}`: window [{from}, {to}] s must have finite edges with from <= to")]
    InvalidWindow { metric: String, from: f64, to: f64 },
    #[error(
        "metric `{metric}`: window [{from}, {to}] s contains no samples (the signal has {len} \
         samples{span}); widen the window or check the run length"
    )]
    EmptyWindow {
        metric: String,
        from: f64,
        to: f64,
        len: usize,
        span: String,
    },
    #[error(
        "metric `{metric}`: window [{from}, {to}] s reaches outside the signal, which covers \
         [{first}, {last}] s (did the run stop early?); shrink the window to the run"
    )]
    WindowOutsideSignal {
        metric: String,
        from: f64,
        to: f64,
        first: f64,
        last: f64,
    },
    #[error("metric `{metric}`: `{field}` must be {rule}, got {value}")]
    InvalidParameter {
        metric: String,
        field: &'static str,
        rule: &'static str,
        value: f64,
    },
}

/// Evaluates `metric` on the full-rate trace: `signal(v)` gives the samples of each signal the
/// metric reads (the metric's own, and for `recovered` those of its further bounds) on `t`.
pub fn evaluate<'a>(
    metric: &Metric,
    t: &[f64],
    signal: impl Fn(&VarRef) -> &'a [f64],
) -> Result<f64, MetricError> {
    match &metric.kind {
        MetricKind::Recovered { tail, also, .. } if !also.is_empty() => {
            let mut all = compute(metric, t, signal(&metric.signal))?;
            for b in also {
                let Selected { tw, yw, to, .. } = select(metric, t, signal(&b.signal))?;
                all = all.min(recovery::recovered(
                    metric, tw, yw, b.limit, b.band, *tail, to,
                )?);
            }
            Ok(all)
        }
        _ => compute(metric, t, signal(&metric.signal)),
    }
}

/// A parameter that must be finite and > 0.
fn positive(metric: &Metric, field: &'static str, value: f64) -> Result<(), MetricError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(MetricError::InvalidParameter {
            metric: metric.name.clone(),
            field,
            rule: "finite and > 0",
            value,
        })
    }
}

/// Evaluates `metric` on the samples `y[i]` taken at times `t[i]` (strictly increasing, seconds).
///
/// Samples with `from ≤ t ≤ to` (tolerance [`WINDOW_TOLERANCE`]) make up the window; without a
/// window it is `[t[0], t[last]]`. Only the window's `y` values need be finite.
pub fn compute(metric: &Metric, t: &[f64], y: &[f64]) -> Result<f64, MetricError> {
    let name = || metric.name.clone();
    let Selected {
        from,
        to,
        lo,
        tw,
        yw,
    } = select(metric, t, y)?;
    // A recovery metric reads a non-finite value as "fell"; every other kind refuses it.
    let recovery = matches!(metric.kind, MetricKind::Recovered { .. });
    if let Some(i) = yw.iter().position(|v| !v.is_finite()).filter(|_| !recovery) {
        return Err(MetricError::NotFinite {
            metric: name(),
            what: "signal value",
            index: lo + i,
            value: yw[i],
        });
    }
    let reference = metric.reference;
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
        MetricKind::FirstCrossing { level, direction } => {
            positive(metric, "level", level)?;
            crossing::first_crossing(tw, yw, reference, level, direction, from)
        }
        // Reads several signals: `evaluate`. On its own signal alone it is that signal's verdict.
        MetricKind::Recovered {
            limit, band, tail, ..
        } => recovery::recovered(metric, tw, yw, limit, band, tail, to)?,
    };
    Ok(value)
}

/// A metric's window of one signal: its edges, the index of its first sample, and its samples.
struct Selected<'a> {
    from: f64,
    to: f64,
    lo: usize,
    tw: &'a [f64],
    yw: &'a [f64],
}

/// The checks every metric shares (lengths, time, reference, window) and the window's samples.
/// The window's values themselves are not checked here (a recovery metric reads NaN as fallen).
fn select<'a>(metric: &Metric, t: &'a [f64], y: &'a [f64]) -> Result<Selected<'a>, MetricError> {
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
    Ok(Selected {
        from,
        to,
        lo,
        tw: &t[lo..hi],
        yw: &y[lo..hi],
    })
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

#[cfg(test)]
mod tests {
    use super::*;
    use dipc_plan::{VarRef, Window};

    fn metric(kind: MetricKind, reference: f64, window: Option<(f64, f64)>) -> Metric {
        Metric {
            name: "m".into(),
            signal: VarRef {
                instance: "plant".into(),
                variable: "theta1".into(),
            },
            kind,
            reference,
            window: window.map(|(from, to)| Window { from, to }),
        }
    }

    /// `t_k = t0 + k·dt`, k in 0..=n, like the master's grid.
    fn grid(t0: f64, dt: f64, n: usize) -> Vec<f64> {
        (0..=n).map(|k| t0 + k as f64 * dt).collect()
    }

    fn eval(kind: MetricKind, t: &[f64], y: &[f64]) -> f64 {
        compute(&metric(kind, 0.0, None), t, y).unwrap()
    }

    fn settling(band: Band) -> MetricKind {
        MetricKind::SettlingTime { band }
    }

    #[test]
    fn first_order_decay_settles_at_tau_ln_50_in_a_2_percent_band() {
        let tau = 0.8;
        let want = tau * 50f64.ln();
        for dt in [0.001, 0.01, 0.1] {
            let t = grid(0.0, dt, (10.0 / dt) as usize);
            let y: Vec<f64> = t.iter().map(|&t| (-t / tau).exp()).collect();
            // Chord of a convex function lies above it: error at most dt²/(8τ) (plus round-off).
            let bound = dt * dt / (8.0 * tau) + 1e-12;
            for band in [Band::Absolute(0.02), Band::PercentOfPeak(2.0)] {
                let ts = eval(settling(band.clone()), &t, &y);
                assert!(
                    ts >= want - 1e-12 && ts - want <= bound,
                    "dt {dt} {band:?}: Ts {ts}, want {want}"
                );
            }
        }
    }

    #[test]
    fn settling_interpolates_beyond_the_sample_grid() {
        // Without interpolation the coarse grid would give the next sample, 3.2 s (error ~0.07).
        let tau = 0.8;
        let t = grid(0.0, 0.4, 25);
        let y: Vec<f64> = t.iter().map(|&t| (-t / tau).exp()).collect();
        let ts = eval(settling(Band::Absolute(0.02)), &t, &y);
        assert!((ts - tau * 50f64.ln()).abs() < 0.03, "{ts}");
        assert!(ts < 3.2 - 0.03);
    }

    #[test]
    fn settling_crossing_uses_the_edge_on_the_side_it_leaves() {
        // e jumps from -3 (outside, below) to +0.5 (inside): the chord leaves through -1 at 2/3.5.
        let t = [0.0, 1.0, 2.0, 3.0];
        let y = [-3.0, -3.0, 0.5, 0.0];
        let ts = eval(settling(Band::Absolute(1.0)), &t, &y);
        assert!((ts - (1.0 + 2.0 / 3.5)).abs() < 1e-12, "{ts}");
    }

    #[test]
    fn settling_is_zero_when_always_inside_and_infinite_when_it_ends_outside() {
        let t = grid(0.0, 0.1, 100);
        let inside: Vec<f64> = t.iter().map(|&t| 0.01 * t.sin()).collect();
        assert_eq!(eval(settling(Band::Absolute(0.02)), &t, &inside), 0.0);
        let growing: Vec<f64> = t.iter().map(|&t| 0.01 * t).collect();
        assert_eq!(
            eval(settling(Band::Absolute(0.02)), &t, &growing),
            f64::INFINITY
        );
        let zero = vec![0.0; t.len()];
        assert_eq!(eval(settling(Band::PercentOfPeak(2.0)), &t, &zero), 0.0);
    }

    #[test]
    fn settling_in_a_window_counts_from_the_window_start_and_uses_its_peak() {
        // Two disturbance responses: a decay from 1 at t = 0 and one from 0.5 at t = 40.
        let tau = 1.0;
        let t = grid(0.0, 0.01, 8000);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 40.0 - 1e-9 {
                    (-t / tau).exp()
                } else {
                    0.5 * (-(t - 40.0) / tau).exp()
                }
            })
            .collect();
        let m = metric(settling(Band::PercentOfPeak(2.0)), 0.0, Some((40.0, 80.0)));
        let ts = compute(&m, &t, &y).unwrap();
        let bound = 0.01 * 0.01 / (8.0 * tau) + 1e-9;
        assert!((ts - tau * 50f64.ln()).abs() <= bound, "{ts}");
        // Over the whole run the absolute 1 % band is entered last after the second response.
        let whole = eval(settling(Band::Absolute(0.01)), &t, &y);
        assert!(
            (whole - (40.0 + tau * 50f64.ln())).abs() <= bound,
            "{whole}"
        );
    }

    #[test]
    fn reference_shifts_the_error() {
        let t = grid(0.0, 0.01, 1000);
        let y: Vec<f64> = t.iter().map(|&t| 2.0 + (-t).exp()).collect();
        let m = metric(settling(Band::Absolute(0.02)), 2.0, None);
        let ts = compute(&m, &t, &y).unwrap();
        assert!((ts - 50f64.ln()).abs() < 1e-4, "{ts}");
        let m = metric(MetricKind::Overshoot, 2.0, None);
        assert!((compute(&m, &t, &y).unwrap() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn overshoot_of_a_damped_sine_is_its_first_peak() {
        // e = exp(-ζωt) sin(ωd t); peaks where tan(ωd t) = ωd / (ζω).
        let (zeta, omega) = (0.2_f64, 3.0_f64);
        let (sigma, wd) = (zeta * omega, omega * (1.0 - zeta * zeta).sqrt());
        let t = grid(0.0, 1e-4, 100_000);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| -(-sigma * t).exp() * (wd * t).sin())
            .collect();
        let tp = (wd / sigma).atan() / wd;
        let want = (-sigma * tp).exp() * (wd * tp).sin();
        let po = eval(MetricKind::Overshoot, &t, &y);
        // Sampling error of a smooth maximum is second order in dt.
        assert!(po <= want + 1e-15 && want - po < 1e-7, "{po} vs {want}");
    }

    #[test]
    fn constant_offset_has_that_steady_state_error_and_rmse() {
        let t = grid(0.0, 0.01, 500);
        let y = vec![-0.003; t.len()];
        let sse = eval(MetricKind::SteadyStateError { tail: 1.0 }, &t, &y);
        assert!((sse - 0.003).abs() < 1e-15);
        let rmse = eval(MetricKind::Rmse, &t, &y);
        assert!((rmse - 0.003).abs() < 1e-15);
    }

    #[test]
    fn steady_state_error_averages_only_the_tail() {
        // |e| = 1 for t < 4, 0.1 from t = 4; the tail [4, 5] must not see the ones.
        let t = grid(0.0, 0.01, 500);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| if t < 4.0 - 1e-9 { 1.0 } else { -0.1 })
            .collect();
        let sse = eval(MetricKind::SteadyStateError { tail: 1.0 }, &t, &y);
        assert!((sse - 0.1).abs() < 1e-12, "{sse}");
        // A ramp's mean |e| over [to - tail, to] is the value at the tail's midpoint.
        let ramp: Vec<f64> = t.to_vec();
        let sse = eval(MetricKind::SteadyStateError { tail: 2.0 }, &t, &ramp);
        assert!((sse - 4.0).abs() < 1e-9, "{sse}");
        // tail = 0 is the last sample alone; a tail longer than the window is the whole window.
        assert_eq!(
            eval(MetricKind::SteadyStateError { tail: 0.0 }, &t, &ramp),
            5.0
        );
        let all = eval(MetricKind::SteadyStateError { tail: 100.0 }, &t, &ramp);
        assert!((all - 2.5).abs() < 1e-9, "{all}");
    }

    #[test]
    fn rmse_of_a_sine_over_whole_periods_is_amplitude_over_root_two() {
        let a = 0.7;
        // 3 periods of 2 s sampled with the endpoint excluded so every phase is counted once.
        let t = grid(0.0, 0.001, 5999);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| a * (std::f64::consts::PI * t).sin())
            .collect();
        let rmse = eval(MetricKind::Rmse, &t, &y);
        assert!((rmse - a / 2f64.sqrt()).abs() < 1e-12, "{rmse}");
    }

    #[test]
    fn max_abs_ignores_the_reference_and_final_is_the_last_window_value() {
        let t = grid(0.0, 1.0, 4);
        let y = [1.0, -3.0, 2.0, 0.5, 0.25];
        let m = metric(MetricKind::MaxAbs, 10.0, None);
        assert_eq!(compute(&m, &t, &y).unwrap(), 3.0);
        let m = metric(MetricKind::Final, 10.0, None);
        assert_eq!(compute(&m, &t, &y).unwrap(), 0.25);
        let m = metric(MetricKind::Final, 0.0, Some((0.0, 2.0)));
        assert_eq!(compute(&m, &t, &y).unwrap(), 2.0);
    }

    #[test]
    fn window_edges_are_inclusive_with_tolerance() {
        // 0.1 * 3 = 0.30000000000000004 is still "at" 0.3.
        let t = grid(0.0, 0.1, 10);
        let y: Vec<f64> = (0..=10).map(f64::from).collect();
        let m = metric(MetricKind::MaxAbs, 0.0, Some((0.0, 0.3)));
        assert_eq!(compute(&m, &t, &y).unwrap(), 3.0);
        let m = metric(MetricKind::Final, 0.0, Some((0.7, 0.7)));
        assert_eq!(compute(&m, &t, &y).unwrap(), 7.0);
        let m = metric(MetricKind::Rmse, 0.0, Some((0.2, 0.4)));
        let want = ((4.0 + 9.0 + 16.0) / 3.0f64).sqrt();
        assert!((compute(&m, &t, &y).unwrap() - want).abs() < 1e-12);
    }

    #[test]
    fn values_outside_the_window_may_be_nan() {
        let t = grid(0.0, 1.0, 4);
        let y = [1.0, 2.0, 3.0, f64::NAN, f64::NAN];
        let m = metric(MetricKind::MaxAbs, 0.0, Some((0.0, 2.0)));
        assert_eq!(compute(&m, &t, &y).unwrap(), 3.0);
        let e = compute(&metric(MetricKind::MaxAbs, 0.0, None), &t, &y).unwrap_err();
        assert!(
            matches!(e, MetricError::NotFinite { index: 3, .. }),
            "{e:?}"
        );
    }

    #[test]
    fn malformed_input_is_an_error_naming_the_metric() {
        let m = metric(MetricKind::Rmse, 0.0, None);
        let errs = [
            compute(&m, &[0.0, 1.0], &[1.0]).unwrap_err(),
            compute(&m, &[0.0, 1.0, 1.0], &[1.0; 3]).unwrap_err(),
            compute(&m, &[0.0, 2.0, 1.0], &[1.0; 3]).unwrap_err(),
            compute(&m, &[0.0, f64::NAN], &[1.0; 2]).unwrap_err(),
            compute(&m, &[], &[]).unwrap_err(),
            compute(
                &metric(MetricKind::Rmse, 0.0, Some((0.2, 0.8))),
                &[0.0, 1.0],
                &[1.0; 2],
            )
            .unwrap_err(),
            compute(
                &metric(MetricKind::Rmse, 0.0, Some((3.0, 2.0))),
                &[0.0, 1.0],
                &[1.0; 2],
            )
            .unwrap_err(),
            compute(&metric(MetricKind::Rmse, f64::NAN, None), &[0.0], &[1.0]).unwrap_err(),
            compute(
                &metric(settling(Band::PercentOfPeak(-1.0)), 0.0, None),
                &[0.0],
                &[1.0],
            )
            .unwrap_err(),
            compute(
                &metric(MetricKind::SteadyStateError { tail: -1.0 }, 0.0, None),
                &[0.0],
                &[1.0],
            )
            .unwrap_err(),
        ];
        assert!(matches!(
            errs[0],
            MetricError::LengthMismatch { t: 2, y: 1, .. }
        ));
        assert!(matches!(
            errs[1],
            MetricError::NonMonotonicTime { index: 2, .. }
        ));
        assert!(matches!(
            errs[2],
            MetricError::NonMonotonicTime { index: 2, .. }
        ));
        assert!(matches!(
            errs[3],
            MetricError::NotFinite { what: "time", .. }
        ));
        assert!(matches!(errs[4], MetricError::EmptyWindow { len: 0, .. }));
        assert!(matches!(errs[5], MetricError::EmptyWindow { len: 2, .. }));
        assert!(matches!(errs[6], MetricError::InvalidWindow { .. }));
        assert!(matches!(
            errs[7],
            MetricError::InvalidParameter {
                field: "reference",
                ..
            }
        ));
        assert!(matches!(
            errs[8],
            MetricError::InvalidParameter {
                field: "band.percent_of_peak",
                ..
            }
        ));
        assert!(matches!(
            errs[9],
            MetricError::InvalidParameter { field: "tail", .. }
        ));
        for window in [(0.5, 1.5), (-0.5, 0.5), (2.0, 3.0)] {
            let e = compute(
                &metric(MetricKind::Rmse, 0.0, Some(window)),
                &[0.0, 1.0],
                &[1.0; 2],
            )
            .unwrap_err();
            assert!(
                matches!(e, MetricError::WindowOutsideSignal { .. }),
                "{window:?}: {e}"
            );
        }
        for e in &errs {
            assert!(e.to_string().starts_with("metric `m`"), "{e}");
        }
    }

    #[test]
    fn settling_time_satisfies_its_definition_on_random_signals() {
        use rand_chacha::rand_core::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut unit = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        // Cases seen per branch of the definition: always inside, ends outside, settles midway,
        // and windows that hold no sample (an error, checked as such).
        let mut branches = [0; 4];
        for case in 0..300 {
            let n = 2 + (unit() * 300.0) as usize;
            let t = grid(0.0, 0.01, n - 1);
            // A decaying random walk: settles sometimes, sometimes not.
            let decay = unit();
            let mut v = 2.0 * unit() - 1.0;
            let y: Vec<f64> = (0..n)
                .map(|_| {
                    v = decay * v + 0.1 * (2.0 * unit() - 1.0);
                    v
                })
                .collect();
            let (from, to) = if case % 10 == 9 {
                // strictly between two samples of the 10 ms grid: no sample in the window
                let from = 0.01 * (unit() * (n - 1) as f64).floor() + 0.002;
                (from, from + 0.005)
            } else {
                (unit() * t[n - 1] * 0.5, t[n - 1] * (0.5 + 0.5 * unit()))
            };
            let band = match case % 3 {
                0 => Band::Absolute(0.1 * unit()),
                1 => Band::PercentOfPeak(50.0 * unit()),
                // at least the peak: never outside, settled from the window start
                _ => Band::PercentOfPeak(100.0 + 10.0 * unit()),
            };
            let m = metric(settling(band.clone()), 0.0, Some((from, to)));
            let idx: Vec<usize> = (0..n)
                .filter(|&i| t[i] >= from - 1e-9 && t[i] <= to + 1e-9)
                .collect();
            let ts = match compute(&m, &t, &y) {
                Ok(ts) => ts,
                Err(MetricError::EmptyWindow { .. }) if idx.is_empty() => {
                    branches[3] += 1;
                    continue;
                }
                Err(e) => panic!("case {case}: window [{from}, {to}]: {e}"),
            };
            assert!(!idx.is_empty(), "case {case}: a value from an empty window");
            let peak = idx.iter().map(|&i| y[i].abs()).fold(0.0, f64::max);
            let b = match band {
                Band::Absolute(a) => a,
                Band::PercentOfPeak(p) => p / 100.0 * peak,
            };
            let outside: Vec<usize> = idx.iter().copied().filter(|&i| y[i].abs() > b).collect();
            match outside.last() {
                None => {
                    branches[0] += 1;
                    assert_eq!(ts, 0.0, "case {case}");
                }
                Some(&j) if j == *idx.last().unwrap() => {
                    branches[1] += 1;
                    assert!(ts.is_infinite(), "case {case}");
                }
                Some(&j) => {
                    branches[2] += 1;
                    // Between the last outside sample and the next (grid) sample.
                    assert!(
                        ts >= t[j] - from && ts <= t[j + 1] - from,
                        "case {case}: {ts}"
                    );
                    // From the crossing on, the chord and every sample stay inside the band.
                    let tc = from + ts;
                    let yc = y[j] + (y[j + 1] - y[j]) * (tc - t[j]) / (t[j + 1] - t[j]);
                    assert!(
                        (yc.abs() - b).abs() < 1e-9,
                        "case {case}: crossing at {yc}, b {b}"
                    );
                }
            }
        }
        // Every branch was exercised (the counts are fixed by the seed; the bound is loose).
        assert!(branches.iter().all(|&c| c >= 20), "branches {branches:?}");
    }
}
