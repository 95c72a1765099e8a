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
/// metric reads (the metric's own, and for `recovered` those of its further bounds) on `t`. A
/// recovery metric's value is the minimum of its own verdict and its bounds'
/// ([`Metric::recovery_bounds`]), as the master combines them.
pub fn evaluate<'a>(
    metric: &Metric,
    t: &[f64],
    signal: impl Fn(&VarRef) -> &'a [f64],
) -> Result<f64, MetricError> {
    let mut value = compute(metric, t, signal(&metric.signal))?;
    for (var, bound) in metric.recovery_bounds() {
        value = value.min(compute(&bound, t, signal(&var))?);
    }
    Ok(value)
}

/// A parameter that must be finite and > 0.
fn positive(name: &str, field: &'static str, value: f64) -> Result<(), MetricError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(MetricError::InvalidParameter {
            metric: name.to_string(),
            field,
            rule: "finite and > 0",
            value,
        })
    }
}

/// Evaluates `metric` on the samples `y[i]` taken at times `t[i]` (strictly increasing, seconds).
///
/// Samples with `from ≤ t ≤ to` (tolerance [`WINDOW_TOLERANCE`]) make up the window; without a
/// window it is `[t[0], t[last]]`. Only the window's `y` values need be finite. The same
/// [`Accumulator`] the master feeds during a run, over whole slices.
pub fn compute(metric: &Metric, t: &[f64], y: &[f64]) -> Result<f64, MetricError> {
    if t.len() != y.len() {
        return Err(MetricError::LengthMismatch {
            metric: metric.name.clone(),
            t: t.len(),
            y: y.len(),
        });
    }
    let mut acc = Accumulator::new(metric, t.len(), None);
    acc.push_block(t, y);
    acc.finish()
}

/// Candidates the settling-time stack holds before it grows (see [`Accumulator`]).
pub const SETTLING_CANDIDATES: usize = 8192;

/// One metric evaluated sample by sample, in memory that does not grow with the run: the master
/// pushes `(t_k, y_k)` of every communication point, a block of points at a time
/// ([`Accumulator::push_block`], no allocation), and asks for the value at the end
/// ([`Accumulator::finish`]). The result is bit for bit that of
/// evaluating the definitions of `docs/metrics.md` on the whole history (sums in sample order,
/// the same operations), errors included and in the same precedence (`oracle`, in the tests).
///
/// What each kind keeps: a running max or sum (overshoot, max abs, RMSE, windowed steady-state
/// error), the last sample (final), the trailing `tail` seconds when the window ends at the last
/// sample (steady-state error without a window: its end is only known when the run ends), and for
/// the settling time the samples that can still be the last one outside the band: those above
/// the band of the peak so far that no later sample equals or exceeds (a stack of decreasing
/// |e|). That is the transient, not the run: for a decay it holds the samples between the peak
/// and the band; after the signal settles nothing is added. It starts with room for
/// [`SETTLING_CANDIDATES`] and doubles beyond (the only allocation a metric can make in the loop,
/// for a transient longer than that many samples outside the band).
#[derive(Debug, Clone)]
pub struct Accumulator {
    name: String,
    reference: f64,
    window: Option<(f64, f64)>,
    /// Samples pushed, the first and last time, the previous time (for the order check).
    len: usize,
    first_t: f64,
    last_t: f64,
    /// First non-finite time (index, value); first non-increasing time (index, previous, next).
    bad_time: Option<(usize, f64)>,
    unordered: Option<(usize, f64, f64)>,
    /// Window samples so far; the first non-finite window value (index, value).
    n: usize,
    bad_value: Option<(usize, f64)>,
    /// max |e| over the window so far (folded from 0 in sample order).
    peak: f64,
    last_y: f64,
    kind: KindState,
}

/// The per-kind state of an [`Accumulator`]: one variant per [`MetricKind`].
#[derive(Debug, Clone)]
enum KindState {
    Settling {
        band: Band,
        /// (t, e) of the candidates, |e| strictly decreasing, each with its next window sample.
        stack: Vec<Candidate>,
        /// Whether the newest window sample is the stack's top (it gets the next sample).
        top_is_newest: bool,
    },
    Overshoot,
    SteadyStateError {
        tail: f64,
        /// Window given: Σ|e| and count over window samples with t ≥ to − tail − tolerance.
        sum: f64,
        count: usize,
        /// No window: (t, |e|) of the trailing samples, a ring of `tail` seconds (or all).
        ring: Vec<(f64, f64)>,
        ring_cap: usize,
        ring_next: usize,
    },
    Rmse {
        sum: f64,
    },
    MaxAbs {
        max: f64,
    },
    Final,
    FirstCrossing {
        level: f64,
        crossing: CrossingAccumulator,
    },
    /// The window's samples, non-finite ones included (a NaN is a fall, not an error).
    Recovered {
        limit: Option<f64>,
        band: f64,
        tail: f64,
        verdict: RecoveryAccumulator,
    },
}

#[derive(Debug, Clone, Copy)]
struct Candidate {
    t: f64,
    e: f64,
    next: Option<(f64, f64)>,
}

impl Accumulator {
    /// An accumulator for at most `points` samples; `step`, when the samples are on a uniform
    /// grid of that step, bounds what the steady-state error without a window keeps to its tail
    /// (else it keeps up to `points` samples).
    pub fn new(metric: &Metric, points: usize, step: Option<f64>) -> Accumulator {
        let kind = match metric.kind {
            MetricKind::SettlingTime { ref band } => KindState::Settling {
                band: band.clone(),
                stack: Vec::with_capacity(points.min(SETTLING_CANDIDATES)),
                top_is_newest: false,
            },
            MetricKind::Overshoot => KindState::Overshoot,
            MetricKind::SteadyStateError { tail } => {
                let ring_cap = if metric.window.is_some() {
                    0
                } else {
                    match step {
                        // Samples within tail + tolerance of the last one, and two more for
                        // rounding: older ones are below the threshold whatever the last is.
                        Some(h) if h > 0.0 && tail.is_finite() && tail >= 0.0 => {
                            let span = ((tail + 2.0 * WINDOW_TOLERANCE) / h).floor();
                            if span < points as f64 {
                                (span as usize + 3).min(points)
                            } else {
                                points
                            }
                        }
                        _ => points,
                    }
                    .max(1)
                };
                KindState::SteadyStateError {
                    tail,
                    sum: 0.0,
                    count: 0,
                    ring: Vec::with_capacity(ring_cap),
                    ring_cap,
                    ring_next: 0,
                }
            }
            MetricKind::Rmse => KindState::Rmse { sum: 0.0 },
            MetricKind::MaxAbs => KindState::MaxAbs { max: 0.0 },
            MetricKind::Final => KindState::Final,
            MetricKind::FirstCrossing { level, direction } => KindState::FirstCrossing {
                level,
                crossing: CrossingAccumulator::new(level, metric.reference, direction),
            },
            MetricKind::Recovered {
                limit, band, tail, ..
            } => KindState::Recovered {
                limit,
                band,
                tail,
                verdict: RecoveryAccumulator::new(limit, band),
            },
        };
        Accumulator {
            name: metric.name.clone(),
            reference: metric.reference,
            window: metric.window.as_ref().map(|w| (w.from, w.to)),
            len: 0,
            first_t: f64::NAN,
            last_t: f64::NAN,
            bad_time: None,
            unordered: None,
            n: 0,
            bad_value: None,
            peak: 0.0,
            last_y: f64::NAN,
            kind,
        }
    }

    /// The metric's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The next sample `y` at time `t` (times strictly increasing).
    #[inline]
    pub fn push(&mut self, t: f64, y: f64) {
        self.push_block(&[t], &[y]);
    }

    /// The samples `ys` at the times `ts`, in order: exactly as [`Accumulator::push`] of each
    /// in turn. Why blocks: the master hands each metric the samples of a few hundred points
    /// at once, so the kind is matched once per block and the checks that every sample passes
    /// (times finite and increasing, inside the window, values finite) are made over the whole
    /// block at once; pushed point by point, six metrics cost ~90 instructions each per point
    /// (callgrind), about as much as the controller's Kalman filter.
    ///
    /// # Panics
    /// If `ts` and `ys` differ in length.
    pub fn push_block(&mut self, ts: &[f64], ys: &[f64]) {
        assert_eq!(ts.len(), ys.len(), "one value per time");
        let window = self.window;
        // Taken out for the block (a move, no allocation) so that `feed` can update the shared
        // state beside it.
        let mut kind = std::mem::replace(&mut self.kind, KindState::Final);
        match &mut kind {
            KindState::Settling {
                band,
                stack,
                top_is_newest,
            } => self.feed(ts, ys, false, |t, _, e, peak| {
                settling_push(band, stack, top_is_newest, peak, t, e)
            }),
            KindState::Overshoot | KindState::Final => self.feed(ts, ys, false, |_, _, _, _| {}),
            KindState::SteadyStateError {
                tail,
                sum,
                count,
                ring,
                ring_cap,
                ring_next,
            } => self.feed(ts, ys, false, |t, _, e, _| match window {
                Some((_, to)) => {
                    if t >= to - *tail - WINDOW_TOLERANCE {
                        *sum += e.abs();
                        *count += 1;
                    }
                }
                None => {
                    if ring.len() < *ring_cap {
                        ring.push((t, e.abs()));
                    } else {
                        ring[*ring_next] = (t, e.abs());
                        *ring_next = (*ring_next + 1) % *ring_cap;
                    }
                }
            }),
            KindState::Rmse { sum } => self.feed(ts, ys, false, |_, _, e, _| *sum += e * e),
            KindState::MaxAbs { max } => {
                self.feed(ts, ys, false, |_, y, _, _| *max = max.max(y.abs()))
            }
            KindState::FirstCrossing { crossing, .. } => {
                self.feed(ts, ys, false, |t, y, _, _| crossing.push(t, y))
            }
            // A recovery verdict reads a non-finite value as a fall; every other kind refuses it.
            KindState::Recovered { verdict, .. } => {
                self.feed(ts, ys, true, |t, y, _, _| verdict.push(t, y))
            }
        }
        self.kind = kind;
    }

    /// The shared part of [`Accumulator::push_block`]: `take(t, y, e, peak)` for each sample
    /// that reaches the kind (see `admit`), with `e = y − reference` and `peak` the largest |e|
    /// so far, this sample's included.
    ///
    /// The usual block — times finite and after the last one, no value refused before, the
    /// window's values finite (or `nonfinite_ok`) — has its time bookkeeping done once for the
    /// block and its window samples found by bisection (times increase); any other block goes
    /// sample by sample through `admit`, which finds and records what is wrong.
    #[inline(always)]
    fn feed(
        &mut self,
        ts: &[f64],
        ys: &[f64],
        nonfinite_ok: bool,
        mut take: impl FnMut(f64, f64, f64, f64),
    ) {
        let (Some(&first), Some(&last)) = (ts.first(), ts.last()) else {
            return;
        };
        // Branch-free folds (they vectorize): every block passes them but the odd one.
        let finite = ts.iter().fold(true, |ok, t| ok & t.is_finite());
        let increasing = ts
            .iter()
            .zip(&ts[1..])
            .fold(true, |ok, (a, b)| ok & (a < b));
        let after_last = self.len == 0 || first > self.last_t;
        let usual_times = finite & increasing & after_last;
        let (lo, hi) = match (usual_times, self.window) {
            (false, _) => (0, 0),
            (true, None) => (0, ts.len()),
            (true, Some((from, to))) => {
                // `!(t >= …)`, the negation of `admit`'s test, not `t < …`: with a NaN edge no
                // sample is in the window there, nor here.
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                let lo = ts.partition_point(|&t| !(t >= from - WINDOW_TOLERANCE));
                let hi = lo + ts[lo..].partition_point(|&t| t <= to + WINDOW_TOLERANCE);
                (lo, hi)
            }
        };
        let values_ok = nonfinite_ok
            || self.bad_value.is_some()
            || ys[lo..hi].iter().fold(true, |ok, y| ok & y.is_finite());
        if !(usual_times && values_ok) {
            for (&t, &y) in ts.iter().zip(ys) {
                if let Some(e) = self.admit(t, y, nonfinite_ok) {
                    take(t, y, e, self.peak);
                }
            }
            return;
        }
        if self.len == 0 {
            self.first_t = first;
        }
        self.len += ts.len();
        self.last_t = last;
        self.n += hi - lo;
        if self.bad_value.is_some() || lo == hi {
            return; // the result is that error, or nothing of the block is in the window
        }
        let mut peak = self.peak;
        for (&t, &y) in ts[lo..hi].iter().zip(&ys[lo..hi]) {
            let e = y - self.reference;
            // As `f64::max`, NaN (a fall of a recovery verdict) included: it never wins.
            let a = e.abs();
            if a > peak {
                peak = a;
            }
            take(t, y, e, peak);
        }
        self.peak = peak;
        self.last_y = ys[hi - 1];
    }

    /// What every kind does with a sample: count it, check its time (finite, increasing) and its
    /// value (finite, unless `nonfinite_ok`), and, when it is in the window and no value was
    /// refused so far, update the peak and the last value and return its error `y − reference`.
    #[inline(always)]
    fn admit(&mut self, t: f64, y: f64, nonfinite_ok: bool) -> Option<f64> {
        let index = self.len;
        self.len += 1;
        if !t.is_finite() && self.bad_time.is_none() {
            self.bad_time = Some((index, t));
        }
        if index == 0 {
            self.first_t = t;
        } else if t <= self.last_t && self.unordered.is_none() {
            self.unordered = Some((index, self.last_t, t));
        }
        self.last_t = t;
        if let Some((from, to)) = self.window {
            if !(t >= from - WINDOW_TOLERANCE && t <= to + WINDOW_TOLERANCE) {
                return None;
            }
        }
        self.n += 1;
        if !y.is_finite() && !nonfinite_ok {
            self.bad_value.get_or_insert((index, y));
        }
        if self.bad_value.is_some() {
            return None; // the result is that error
        }
        let e = y - self.reference;
        self.peak = self.peak.max(e.abs());
        self.last_y = y;
        Some(e)
    }

    /// The metric over everything pushed (checks first, in the order of `docs/metrics.md`).
    pub fn finish(&self) -> Result<f64, MetricError> {
        let name = || self.name.clone();
        if let Some((index, value)) = self.bad_time {
            return Err(MetricError::NotFinite {
                metric: name(),
                what: "time",
                index,
                value,
            });
        }
        if let Some((index, previous, next)) = self.unordered {
            return Err(MetricError::NonMonotonicTime {
                metric: name(),
                index,
                previous,
                next,
            });
        }
        if !self.reference.is_finite() {
            return Err(MetricError::InvalidParameter {
                metric: name(),
                field: "reference",
                rule: "finite",
                value: self.reference,
            });
        }
        let (from, to) = match self.window {
            Some((from, to)) => {
                if !(from.is_finite() && to.is_finite() && from <= to) {
                    return Err(MetricError::InvalidWindow {
                        metric: name(),
                        from,
                        to,
                    });
                }
                (from, to)
            }
            None => (self.first_t, self.last_t),
        };
        if self.len > 0
            && (from < self.first_t - WINDOW_TOLERANCE || to > self.last_t + WINDOW_TOLERANCE)
        {
            return Err(MetricError::WindowOutsideSignal {
                metric: name(),
                from,
                to,
                first: self.first_t,
                last: self.last_t,
            });
        }
        if self.n == 0 {
            let span = if self.len > 0 {
                format!(" over [{}, {}] s", self.first_t, self.last_t)
            } else {
                String::new()
            };
            return Err(MetricError::EmptyWindow {
                metric: name(),
                from,
                to,
                len: self.len,
                span,
            });
        }
        if let Some((index, value)) = self.bad_value {
            return Err(MetricError::NotFinite {
                metric: name(),
                what: "signal value",
                index,
                value,
            });
        }
        let n = self.n;
        Ok(match &self.kind {
            KindState::Settling { band, stack, .. } => {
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
                let b = match *band {
                    Band::Absolute(a) => a,
                    Band::PercentOfPeak(p) => p / 100.0 * self.peak,
                };
                // The last sample outside the band: the newest candidate outside it.
                match stack.iter().rev().find(|c| c.e.abs() > b) {
                    None => 0.0,
                    Some(Candidate { next: None, .. }) => f64::INFINITY,
                    Some(&Candidate {
                        t: tj,
                        e: e0,
                        next: Some((tn, e1)),
                    }) => {
                        // e0 is outside the band and e1 inside: the chord crosses the edge on
                        // e0's side once.
                        let edge = b.copysign(e0);
                        let s = (e0 - edge) / (e0 - e1);
                        let crossing = tj + s * (tn - tj);
                        (crossing - from).max(0.0)
                    }
                }
            }
            KindState::Overshoot => self.peak,
            KindState::SteadyStateError {
                tail,
                sum,
                count,
                ring,
                ring_next,
                ..
            } => {
                if !(tail.is_finite() && *tail >= 0.0) {
                    return Err(MetricError::InvalidParameter {
                        metric: name(),
                        field: "tail",
                        rule: "finite and >= 0",
                        value: *tail,
                    });
                }
                let last = (self.last_y - self.reference).abs();
                if self.window.is_some() {
                    // The tail always holds at least the last window sample.
                    if *count == 0 {
                        last
                    } else {
                        sum / *count as f64
                    }
                } else {
                    let threshold = to - tail - WINDOW_TOLERANCE;
                    // In sample order: from the oldest slot (`ring_next` once full) round.
                    let (wrapped, oldest_first) = ring.split_at(*ring_next);
                    let kept = oldest_first
                        .iter()
                        .chain(wrapped)
                        .filter(|(t, _)| *t >= threshold);
                    let count = kept.clone().count();
                    if count == 0 {
                        last
                    } else {
                        let s: f64 = kept.map(|(_, a)| a).sum();
                        s / count as f64
                    }
                }
            }
            KindState::Rmse { sum } => (sum / n as f64).sqrt(),
            KindState::MaxAbs { max } => *max,
            KindState::Final => self.last_y,
            KindState::FirstCrossing { level, crossing } => {
                positive(&self.name, "level", *level)?;
                crossing.time_from(from)
            }
            KindState::Recovered {
                limit,
                band,
                tail,
                verdict,
            } => {
                positive(&self.name, "band", *band)?;
                if let Some(l) = limit {
                    positive(&self.name, "limit", *l)?;
                }
                if !(tail.is_finite() && *tail >= 0.0) {
                    return Err(MetricError::InvalidParameter {
                        metric: name(),
                        field: "tail",
                        rule: "finite and >= 0",
                        value: *tail,
                    });
                }
                if verdict.recovered(to, *tail) {
                    1.0
                } else {
                    0.0
                }
            }
        })
    }
}

/// The settling-time candidates after the window sample `(t, e)`, with `peak` the largest |e|
/// so far (this sample's included): see [`Accumulator`].
#[inline(always)]
fn settling_push(
    band: &Band,
    stack: &mut Vec<Candidate>,
    top_is_newest: &mut bool,
    peak: f64,
    t: f64,
    e: f64,
) {
    if *top_is_newest {
        if let Some(top) = stack.last_mut() {
            top.next = Some((t, e));
        }
    }
    // The band of the peak so far: the final band is at least this wide, so a sample inside it
    // can never be the last one outside.
    let b = match *band {
        Band::Absolute(a) => a,
        Band::PercentOfPeak(p) => p / 100.0 * peak,
    };
    let a = e.abs();
    // A fixed band needs only the newest sample outside it.
    let replaces_all = matches!(band, Band::Absolute(_)) && a > b;
    while stack
        .last()
        .is_some_and(|c| replaces_all || c.e.abs() <= a || c.e.abs() <= b)
    {
        stack.pop();
    }
    *top_is_newest = a > b;
    if a > b {
        stack.push(Candidate { t, e, next: None });
    }
}

#[cfg(test)]
mod oracle;

#[cfg(test)]
mod tests {
    use super::*;
    use dipc_plan::{CrossingDirection, VarRef, Window};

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

    /// Accumulators of `m` over (t, y) fed one point at a time ([`Accumulator::push`]), and in
    /// blocks of random lengths (1–300 points, drawn from `unit`) as the master feeds them.
    fn point_by_point_and_in_blocks(
        m: &Metric,
        t: &[f64],
        y: &[f64],
        dt: f64,
        unit: &mut impl FnMut() -> f64,
    ) -> (Accumulator, Accumulator) {
        let n = t.len();
        let mut stream = Accumulator::new(m, n, Some(dt));
        for (&t, &y) in t.iter().zip(y) {
            stream.push(t, y);
        }
        let mut blocks = Accumulator::new(m, n, Some(dt));
        let mut at = 0;
        while at < n {
            let len = (1 + (unit() * 300.0) as usize).min(n - at);
            blocks.push_block(&t[at..at + len], &y[at..at + len]);
            at += len;
        }
        (stream, blocks)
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

    /// Every kind, window, band and reference on random signals (decays, noise, sign changes,
    /// NaNs past the window and inside it, a repeated, decreasing or non-finite time now and
    /// then, windows outside or between samples): the streaming accumulator — over slices,
    /// point by point, and in blocks of random lengths as the master feeds it, with the grid
    /// step bounding what it keeps — gives the very bits and errors of the whole-history
    /// implementation it replaced.
    #[test]
    fn the_accumulator_equals_the_whole_history_implementation_bit_for_bit() {
        use rand_chacha::rand_core::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let mut unit = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let mut values = 0;
        for case in 0..3000 {
            let n = 1 + (unit() * 600.0) as usize;
            let dt = [0.001, 0.01, 0.1][case % 3];
            let t0 = [0.0, 1.5, -2.0][case % 5 % 3];
            let t = grid(t0, dt, n - 1);
            let decay = unit();
            let noise = unit() * 0.2;
            let mut v = 4.0 * unit() - 2.0;
            let mut y: Vec<f64> = (0..n)
                .map(|_| {
                    v = decay * v + noise * (2.0 * unit() - 1.0);
                    v
                })
                .collect();
            let mut t = t;
            if case % 13 == 0 {
                y[n - 1] = f64::NAN;
            }
            // Faults in the middle of the run: a non-finite value, a time that does not
            // increase or is not finite (blocks around them take the sample-by-sample path).
            let mid = (unit() * n as f64) as usize;
            if n > 2 && mid > 0 {
                match case % 23 {
                    0 => y[mid] = [f64::NAN, f64::INFINITY][case % 2],
                    1 => t[mid] = t[mid - 1],
                    2 => t[mid] = t[mid - 1] - dt,
                    3 => t[mid] = f64::NAN,
                    _ => {}
                }
            }
            let (t_first, t_last) = (t[0], t[n - 1]);
            let window = match case % 6 {
                0 => None,
                1 => Some((t_first, t_last)),
                2 => Some((t_first - 0.5, t_last)),
                3 => {
                    let a = t_first + unit() * (t_last - t_first);
                    Some((a, a + unit() * (t_last - a)))
                }
                4 => Some((t_first + dt * 0.3, t_first + dt * 0.6)),
                _ => Some((t_first + 0.5 * (t_last - t_first), t_last)),
            };
            let kind = match case % 8 {
                0 => MetricKind::SettlingTime {
                    band: Band::Absolute(0.3 * unit()),
                },
                1 => MetricKind::SettlingTime {
                    band: Band::PercentOfPeak(60.0 * unit()),
                },
                2 => MetricKind::Overshoot,
                3 => MetricKind::SteadyStateError {
                    tail: [0.0, unit() * (t_last - t_first), 1e3][case % 3],
                },
                4 => MetricKind::Rmse,
                5 => MetricKind::MaxAbs,
                6 => MetricKind::Final,
                _ => MetricKind::SettlingTime {
                    band: Band::PercentOfPeak(2.0),
                },
            };
            let reference = if case % 4 == 0 { 0.0 } else { unit() - 0.5 };
            let m = metric(kind, reference, window);
            let want = oracle::compute_slices(&m, &t, &y);
            let (stream, blocks) = point_by_point_and_in_blocks(&m, &t, &y, dt, &mut unit);
            for (how, got) in [
                ("slices", compute(&m, &t, &y)),
                ("stream", stream.finish()),
                ("blocks", blocks.finish()),
            ] {
                match (&want, &got) {
                    (Ok(a), Ok(b)) => {
                        values += 1;
                        assert_eq!(
                            a.to_bits(),
                            b.to_bits(),
                            "case {case} {how} {m:?}: {a} vs {b}"
                        )
                    }
                    // Debug, not ==: an error may carry a NaN value.
                    (a, b) => assert_eq!(format!("{a:?}"), format!("{b:?}"), "case {case} {how}"),
                }
            }
        }
        assert!(values > 3000, "mostly values, not errors: {values}");
    }

    /// The first crossing has no whole-history oracle (it came after the accumulator), so the
    /// reference here is its definition on the whole history: the window's samples (with the
    /// tolerance) handed straight to a [`CrossingAccumulator`], none of the block handling
    /// between. Random decays and growths through the level, both directions, windows, a NaN or
    /// a bad time mid-run; fed one point at a time and in blocks of random lengths — the same
    /// bits, or an error (the same one both ways) where a time or a window value is bad.
    #[test]
    fn the_first_crossing_in_blocks_equals_its_definition() {
        use rand_chacha::rand_core::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
        let mut unit = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let (mut crossed, mut never, mut errors) = (0, 0, 0);
        for case in 0..2000 {
            let n = 1 + (unit() * 700.0) as usize;
            let dt = [0.001, 0.01][case % 2];
            let mut t = grid(0.5, dt, n - 1);
            let rate = (2.0 * unit() - 1.0) * 5.0 / (n as f64 * dt);
            let start = 2.0 * unit() - 1.0;
            let mut y: Vec<f64> = t.iter().map(|&x| start * (rate * x).exp()).collect();
            let mid = (unit() * n as f64) as usize;
            if n > 2 && mid > 0 {
                match case % 17 {
                    0 => y[mid] = f64::NAN,
                    1 => t[mid] = t[mid - 1],
                    2 => t[mid] = f64::INFINITY,
                    _ => {}
                }
            }
            let (t_first, t_last) = (t[0], t[n - 1]);
            let window = match case % 3 {
                0 => None,
                1 => {
                    let a = t_first + unit() * (t_last - t_first);
                    Some((a, a + unit() * (t_last - a)))
                }
                _ => Some((t_first + 0.5 * (t_last - t_first), t_last)),
            };
            let direction = [CrossingDirection::Exceeds, CrossingDirection::Enters][case / 2 % 2];
            let level = 0.05 + unit();
            let reference = 0.1 * (unit() - 0.5);
            let kind = MetricKind::FirstCrossing { level, direction };
            let m = metric(kind, reference, window);
            let (stream, blocks) = point_by_point_and_in_blocks(&m, &t, &y, dt, &mut unit);
            // The definition: a value when the times are finite and increasing and the window
            // holds samples, all finite.
            let times_ok = t.iter().all(|x| x.is_finite()) && t.windows(2).all(|w| w[0] < w[1]);
            let (from, to) = window.unwrap_or((t_first, t_last));
            let inside: Vec<usize> = (0..n)
                .filter(|&k| t[k] >= from - WINDOW_TOLERANCE && t[k] <= to + WINDOW_TOLERANCE)
                .collect();
            let want = (times_ok && !inside.is_empty() && inside.iter().all(|&k| y[k].is_finite()))
                .then(|| {
                    let mut c = CrossingAccumulator::new(level, reference, direction);
                    for &k in &inside {
                        c.push(t[k], y[k]);
                    }
                    c.time_from(from)
                });
            let (one, many) = (stream.finish(), blocks.finish());
            match want {
                Some(v) => {
                    for (how, got) in [("one at a time", &one), ("in blocks", &many)] {
                        let got = got.clone().map(f64::to_bits);
                        assert_eq!(got, Ok(v.to_bits()), "case {case} {how} {m:?}: want {v}");
                    }
                    if v.is_finite() {
                        crossed += 1
                    } else {
                        never += 1
                    }
                }
                None => {
                    assert!(one.is_err(), "case {case}: {one:?}");
                    assert_eq!(format!("{one:?}"), format!("{many:?}"), "case {case}");
                    errors += 1;
                }
            }
        }
        // The signals cross, miss and fail often enough that each outcome is compared.
        assert!(
            crossed > 300 && never > 300 && errors > 50,
            "{crossed} crossed, {never} never, {errors} errors"
        );
    }

    #[test]
    fn the_accumulator_reports_errors_as_the_whole_history_one_does() {
        let m = metric(MetricKind::Rmse, 0.0, None);
        for (t, y) in [
            (vec![0.0, f64::NAN, 0.5], vec![1.0; 3]),
            (vec![0.0, 1.0, 1.0], vec![1.0; 3]),
            (vec![0.0, 2.0, 1.0, f64::INFINITY], vec![1.0; 4]),
            (vec![], vec![]),
            (vec![0.0, 1.0], vec![1.0, f64::NAN]),
        ] {
            assert_eq!(
                format!("{:?}", compute(&m, &t, &y)),
                format!("{:?}", oracle::compute_slices(&m, &t, &y))
            );
            assert!(compute(&m, &t, &y).is_err());
        }
        let bad = metric(MetricKind::SteadyStateError { tail: -1.0 }, 0.0, None);
        assert_eq!(
            compute(&bad, &[0.0, 1.0], &[1.0, 2.0]),
            oracle::compute_slices(&bad, &[0.0, 1.0], &[1.0, 2.0])
        );
    }

    #[test]
    fn the_settling_stack_keeps_the_transient_not_the_run() {
        // A decay from 1 with tau = 1 s, then 1000 s of noise inside a 2 % band at 1 ms:
        // the candidates are the ~3.9 s of decay above the band, never the 10^6 samples after.
        let m = metric(settling(Band::PercentOfPeak(2.0)), 0.0, None);
        let mut acc = Accumulator::new(&m, 1_000_001, Some(0.001));
        let mut most = 0;
        for k in 0..=1_000_000u32 {
            let t = k as f64 * 0.001;
            let y = (-t).exp() + 0.001 * (k as f64 * 0.7).sin();
            acc.push(t, y);
            if let KindState::Settling { stack, .. } = &acc.kind {
                most = most.max(stack.len());
            }
        }
        assert!(most < 4000, "{most} candidates");
        let ts = acc.finish().unwrap();
        // τ ln 50 = 3.91 s, delayed a little by the ripple of 0.001 against a band of 0.02.
        assert!(ts > 50f64.ln() && ts < 4.0, "{ts}");
    }
}
