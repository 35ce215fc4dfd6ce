//! Summary statistics of a series of trial values, failures counted.

use serde::{Deserialize, Serialize};

/// Summary of a series: the successful values and the failures among them.
///
/// A failed trial (`None`, or a non-finite value) is counted in `failures` and left out
/// of the statistics; when every trial failed the statistics are `null`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Statistics {
    /// Number of successful trials.
    pub n: usize,
    /// Number of failed trials.
    pub failures: usize,
    pub mean: Option<f64>,
    /// The middle value; the mean of the two middle values for an even `n`.
    pub median: Option<f64>,
    /// Sample standard deviation (divisor `n - 1`); `null` when `n < 2`.
    pub std: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl Statistics {
    /// The statistics of `values`, where `None` or a non-finite value is a failure.
    pub fn of(values: &[Option<f64>]) -> Self {
        let mut ok: Vec<f64> = values
            .iter()
            .filter_map(|v| v.filter(|x| x.is_finite()))
            .collect();
        let n = ok.len();
        let failures = values.len() - n;
        if n == 0 {
            return Self {
                n,
                failures,
                mean: None,
                median: None,
                std: None,
                min: None,
                max: None,
            };
        }
        ok.sort_by(f64::total_cmp);
        let mean = ok.iter().sum::<f64>() / n as f64;
        let median = if n % 2 == 1 {
            ok[n / 2]
        } else {
            (ok[n / 2 - 1] + ok[n / 2]) / 2.0
        };
        let std = (n >= 2).then(|| {
            let squares: f64 = ok.iter().map(|x| (x - mean) * (x - mean)).sum();
            (squares / (n - 1) as f64).sqrt()
        });
        Self {
            n,
            failures,
            mean: Some(mean),
            median: Some(median),
            std,
            min: ok.first().copied(),
            max: ok.last().copied(),
        }
    }

    /// Mean and sample standard deviation of plain values (no failures).
    pub fn of_values(values: &[f64]) -> Self {
        let wrapped: Vec<Option<f64>> = values.iter().copied().map(Some).collect();
        Self::of(&wrapped)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_match_hand_computed_values() {
        // Values 1, 2, 4, 9 and two failures: mean 4, median 3, squared deviations
        // 9 + 4 + 0 + 25 = 38, std sqrt(38 / 3).
        let s = Statistics::of(&[
            Some(4.0),
            None,
            Some(1.0),
            Some(9.0),
            Some(f64::NAN),
            Some(2.0),
        ]);
        assert_eq!((s.n, s.failures), (4, 2));
        assert_eq!(s.mean, Some(4.0));
        assert_eq!(s.median, Some(3.0));
        assert!((s.std.unwrap() - (38.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!((s.min, s.max), (Some(1.0), Some(9.0)));
        let odd = Statistics::of_values(&[5.0, -1.0, 3.0]);
        assert_eq!((odd.median, odd.mean), (Some(3.0), Some(7.0 / 3.0)));
    }

    #[test]
    fn degenerate_series_have_null_statistics_not_nan() {
        let none = Statistics::of(&[None, None]);
        assert_eq!(
            (none.n, none.failures, none.mean, none.std),
            (0, 2, None, None)
        );
        let one = Statistics::of_values(&[2.5]);
        assert_eq!(
            (one.mean, one.median, one.std),
            (Some(2.5), Some(2.5), None)
        );
        assert_eq!(Statistics::of(&[]).failures, 0);
    }
}
