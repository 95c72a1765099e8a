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
}
