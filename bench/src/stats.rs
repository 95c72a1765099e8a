//! Summaries of repeated trials: the median is what we report, min/max are the spread.

/// Median and range of a set of repeated measurements (same unit as the samples).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub median: f64,
    pub min: f64,
    pub max: f64,
    pub n: usize,
}

impl Summary {
    /// Summarize `samples`; `None` when there are none or one is not finite.
    pub fn of(samples: &[f64]) -> Option<Summary> {
        if samples.is_empty() || samples.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let mut s = samples.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        Some(Summary {
            median,
            min: s[0],
            max: s[n - 1],
            n,
        })
    }

    /// Half the range relative to the median, in percent: "± x %" next to a median.
    pub fn spread_percent(&self) -> f64 {
        if self.median == 0.0 {
            return 0.0;
        }
        50.0 * (self.max - self.min) / self.median.abs()
    }
}

/// Run `trial` `warmup + trials` times and summarize the last `trials` results.
pub fn repeat<E>(
    warmup: usize,
    trials: usize,
    mut trial: impl FnMut() -> Result<f64, E>,
) -> Result<Summary, E> {
    for _ in 0..warmup {
        trial()?;
    }
    let mut v = Vec::with_capacity(trials);
    for _ in 0..trials {
        v.push(trial()?);
    }
    Ok(Summary::of(&v).expect("at least one finite trial"))
}

/// `trials` rounds in which every contender runs once, after `warmup` such rounds; one summary
/// per contender. Each round starts one contender later than the one before (a b c, b c a,
/// c a b, …), so that no contender always runs right after the same other one (what a run
/// leaves behind — cold caches, an idle second CPU — shifts the next one's time). A ratio of two
/// contenders' medians then compares trials taken in the same rounds: a slow phase of a shared,
/// noisy host falls on all of them alike instead of on whichever was measured during it.
pub fn interleave<E, const N: usize>(
    warmup: usize,
    trials: usize,
    contenders: [&mut dyn FnMut() -> Result<f64, E>; N],
) -> Result<[Summary; N], E> {
    let mut samples: [Vec<f64>; N] = std::array::from_fn(|_| Vec::with_capacity(trials));
    for round in 0..warmup + trials {
        for j in 0..N {
            let i = (round + j) % N;
            let x = contenders[i]()?;
            if round >= warmup {
                samples[i].push(x);
            }
        }
    }
    Ok(samples.map(|v| Summary::of(&v).expect("at least one finite trial")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_an_odd_count_is_the_middle_sample() {
        let s = Summary::of(&[5.0, 1.0, 3.0]).unwrap();
        assert_eq!((s.median, s.min, s.max, s.n), (3.0, 1.0, 5.0, 3));
    }

    #[test]
    fn median_of_an_even_count_is_the_mean_of_the_two_middle_samples() {
        let s = Summary::of(&[4.0, 1.0, 2.0, 10.0]).unwrap();
        assert_eq!(s.median, 3.0);
    }

    #[test]
    fn spread_is_half_the_range_over_the_median() {
        let s = Summary::of(&[9.0, 10.0, 11.0]).unwrap();
        assert!((s.spread_percent() - 10.0).abs() < 1e-12);
    }

    #[test]
    fn an_empty_or_non_finite_sample_set_has_no_summary() {
        assert!(Summary::of(&[]).is_none());
        assert!(Summary::of(&[1.0, f64::NAN]).is_none());
    }

    #[test]
    fn repeat_discards_the_warmup_trials() {
        let mut k = 0.0;
        let s = repeat::<()>(2, 3, || {
            k += 1.0;
            Ok(k)
        })
        .unwrap();
        assert_eq!((s.min, s.max), (3.0, 5.0));
    }

    #[test]
    fn interleave_rotates_the_contenders_and_summarizes_each() {
        let order = std::cell::RefCell::new(Vec::new());
        let (mut a, mut b) = (0.0, 100.0);
        let mut fa = || -> Result<f64, ()> {
            order.borrow_mut().push('a');
            a += 1.0;
            Ok(a)
        };
        let mut fb = || -> Result<f64, ()> {
            order.borrow_mut().push('b');
            b += 1.0;
            Ok(b)
        };
        let [sa, sb] = interleave(1, 3, [&mut fa, &mut fb]).unwrap();
        // One warm-up round, then three; each round starts one contender later.
        assert_eq!(
            order.into_inner(),
            vec!['a', 'b', 'b', 'a', 'a', 'b', 'b', 'a']
        );
        assert_eq!((sa.min, sa.median, sa.max, sa.n), (2.0, 3.0, 4.0, 3));
        assert_eq!((sb.min, sb.max), (102.0, 104.0));
    }

    #[test]
    fn interleave_stops_at_the_first_error() {
        let mut calls = 0;
        let mut ok = || -> Result<f64, &str> { Ok(1.0) };
        let mut failing = || -> Result<f64, &str> {
            calls += 1;
            if calls == 2 {
                Err("second")
            } else {
                Ok(2.0)
            }
        };
        assert_eq!(
            interleave(0, 5, [&mut ok, &mut failing]).unwrap_err(),
            "second"
        );
        assert_eq!(calls, 2);
    }
}
