//! Percentile bootstrap intervals of the mean and the median.

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// Resamples per bootstrap interval: the Monte Carlo standard error of a 2.5 % quantile
/// from 2000 resamples is a few percent of the interval's half-width.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// Two-sided coverage of the intervals: 95 %, the quantiles 2.5 % and 97.5 %.
const TAIL: f64 = 0.025;

/// A closed interval `[low, high]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    pub low: f64,
    pub high: f64,
}

impl Interval {
    /// The degenerate interval `[value, value]`.
    pub fn point(value: f64) -> Self {
        Self {
            low: value,
            high: value,
        }
    }
}

/// The statistic a bootstrap interval is computed for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Statistic {
    Mean,
    /// The middle value; the mean of the two middle values for an even count.
    Median,
}

impl Statistic {
    /// The statistic of `values`; 0 for no values.
    pub fn of(self, values: &[f64]) -> f64 {
        if values.is_empty() {
            return 0.0;
        }
        match self {
            Self::Mean => values.iter().sum::<f64>() / values.len() as f64,
            Self::Median => {
                let mut sorted = values.to_vec();
                sorted.sort_unstable_by(f64::total_cmp);
                let n = sorted.len();
                middle(sorted[(n - 1) / 2], sorted[n / 2])
            }
        }
    }
}

/// The 95 % percentile bootstrap interval of `statistic` over `values`.
///
/// # Method
/// Draws `resamples` resamples of `values.len()` indices with replacement (uniform, from
/// `rng`), computes the statistic of each, and returns the 2.5 % and 97.5 % quantiles of
/// those `resamples` values, linearly interpolated between order statistics (Hyndman and
/// Fan's type 7, numpy's and `scipy.stats.quantile`'s default): the quantile `p` of
/// sorted `x_0..x_{B-1}` is `x_j + g (x_{j+1} - x_j)` with `j + g = p (B - 1)`.
///
/// # Reference
/// Efron & Tibshirani 1993, *An Introduction to the Bootstrap*, ch. 13 (the percentile
/// interval); `scipy.stats.bootstrap(method="percentile")`.
///
/// # Degenerate cases
/// No values: `[0, 0]`. No resamples: the point interval at the statistic of `values`.
pub fn bootstrap_interval(
    values: &[f64],
    statistic: Statistic,
    resamples: usize,
    rng: &mut impl Rng,
) -> Interval {
    let (mean, median) = mean_median_intervals(values, resamples, rng);
    match statistic {
        Statistic::Mean => mean,
        Statistic::Median => median,
    }
}

/// The percentile intervals of the mean and of the median, both from the same resamples
/// (each is the interval [`bootstrap_interval`] returns for the same `rng` state).
///
/// # Method
/// The values are sorted once; a resample is a count per sorted value, so its mean is
/// `sum_i count_i x_i / n` and its median is found by one scan of the counts
/// (the drawn index of rank `k` points at the value of rank `k`): O(n) per resample with
/// no copy or partition of the data.
pub(super) fn mean_median_intervals(
    values: &[f64],
    resamples: usize,
    rng: &mut impl Rng,
) -> (Interval, Interval) {
    let n = values.len();
    if n == 0 {
        return (Interval::point(0.0), Interval::point(0.0));
    }
    if resamples == 0 {
        return (
            Interval::point(Statistic::Mean.of(values)),
            Interval::point(Statistic::Median.of(values)),
        );
    }
    let mut sorted = values.to_vec();
    sorted.sort_unstable_by(f64::total_cmp);
    let indices = UniformIndices::below(n);
    let mut words = vec![0u32; n];
    let mut counts = vec![0u32; n];
    let mut means = Vec::with_capacity(resamples);
    let mut medians = Vec::with_capacity(resamples);
    let (rank_low, rank_high) = ((n - 1) / 2, n / 2);
    for _ in 0..resamples {
        counts.fill(0);
        rng.fill(&mut words[..]);
        for &word in &words {
            counts[indices.index(word, rng)] += 1;
        }
        means.push(weighted_sum(&sorted, &counts) / n as f64);
        medians.push(resample_median(&sorted, &counts, rank_low, rank_high));
    }
    (
        percentile_interval(&mut means),
        percentile_interval(&mut medians),
    )
}

/// Uniform indices in `0..n` from 32-bit words: Lemire's multiply-and-reject, the method
/// of rand's `Uniform<usize>` below 2^32, applied to words drawn in bulk.
///
/// # Reference
/// Lemire 2019, "Fast random integer generation in an interval", ACM TOMACS 29(1).
struct UniformIndices {
    n: u64,
    /// Words whose low product falls below `2^32 mod n` are redrawn: the rest map onto
    /// every index equally often.
    threshold: u32,
}

impl UniformIndices {
    fn below(n: usize) -> Self {
        let n = u32::try_from(n).expect("fewer than 2^32 values");
        Self {
            n: n.into(),
            threshold: n.wrapping_neg() % n,
        }
    }

    fn index(&self, mut word: u32, rng: &mut impl Rng) -> usize {
        loop {
            let product = u64::from(word) * self.n;
            if product as u32 >= self.threshold {
                return (product >> 32) as usize;
            }
            word = rng.next_u32();
        }
    }
}

/// `sum_i counts[i] values[i]`, on four accumulators (independent additions pipeline).
fn weighted_sum(values: &[f64], counts: &[u32]) -> f64 {
    let mut sums = [0.0; 4];
    let (value_chunks, count_chunks) = (values.chunks_exact(4), counts.chunks_exact(4));
    let tail: f64 = value_chunks
        .remainder()
        .iter()
        .zip(count_chunks.remainder())
        .map(|(v, c)| v * f64::from(*c))
        .sum();
    for (v, c) in value_chunks.zip(count_chunks) {
        for k in 0..4 {
            sums[k] += v[k] * f64::from(c[k]);
        }
    }
    (sums[0] + sums[1]) + (sums[2] + sums[3]) + tail
}

/// The median of the resample with `counts[i]` copies of `sorted[i]`: the mean of the
/// values of ranks `rank_low` and `rank_high` (0-based, equal for an odd count).
fn resample_median(sorted: &[f64], counts: &[u32], rank_low: usize, rank_high: usize) -> f64 {
    // Skip whole blocks of counts (summed without branches) up to the block of rank_low.
    const BLOCK: usize = 32;
    let mut start = 0;
    let mut seen = 0usize;
    for block in counts.chunks_exact(BLOCK) {
        let in_block: u32 = block.iter().sum();
        if seen + in_block as usize > rank_low {
            break;
        }
        seen += in_block as usize;
        start += BLOCK;
    }
    let mut low = None;
    for (value, &count) in sorted[start..].iter().zip(&counts[start..]) {
        seen += count as usize;
        if low.is_none() && seen > rank_low {
            low = Some(*value);
        }
        if seen > rank_high {
            return middle(low.unwrap_or(*value), *value);
        }
    }
    unreachable!("the counts sum to the number of values")
}

/// The mean of two order statistics, as numpy's median takes it; exact when they are
/// equal.
fn middle(low: f64, high: f64) -> f64 {
    if low == high { low } else { (low + high) / 2.0 }
}

/// The 2.5 % and 97.5 % quantiles of `statistics` (reordered in place).
fn percentile_interval(statistics: &mut [f64]) -> Interval {
    let high = quantile(statistics, 1.0 - TAIL);
    let low = quantile(statistics, TAIL);
    Interval { low, high }
}

/// The type-7 quantile `p` of non-empty `values` (reordered in place), interpolated as
/// numpy's `_lerp` does: from the lower order statistic when `g < 0.5`, from the upper
/// one otherwise.
fn quantile(values: &mut [f64], p: f64) -> f64 {
    let last = values.len() - 1;
    let h = p * last as f64;
    let j = (h.floor() as usize).min(last);
    let g = h - j as f64;
    let (_, &mut below, above) = values.select_nth_unstable_by(j, f64::total_cmp);
    let Some(next) = above.iter().copied().min_by(f64::total_cmp) else {
        return below;
    };
    let difference = next - below;
    if g >= 0.5 {
        next - difference * (1.0 - g)
    } else {
        below + difference * g
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn quantile_interpolates_between_order_statistics() {
        // p (B - 1) = 0.25 * 4 = 1: exactly the second order statistic; 0.1 * 4 = 0.4:
        // 40 % of the way from the first to the second.
        let mut values = [5.0, 1.0, 4.0, 2.0, 3.0];
        assert_eq!(quantile(&mut values, 0.25), 2.0);
        assert!((quantile(&mut values, 0.1) - 1.4).abs() < 1e-15);
        assert_eq!(quantile(&mut values, 1.0), 5.0);
        assert_eq!(quantile(&mut values, 0.0), 1.0);
    }

    #[test]
    fn resample_median_reads_the_middle_ranks_of_the_counts() {
        let sorted = [1.0, 2.0, 3.0, 4.0];
        // Resample {1, 1, 3, 4}: middle ranks 1 and 2 are 1 and 3.
        assert_eq!(resample_median(&sorted, &[2, 0, 1, 1], 1, 2), 2.0);
        // Resample {2, 2, 2, 4}.
        assert_eq!(resample_median(&sorted, &[0, 3, 0, 1], 1, 2), 2.0);
        // Odd resample {1, 3, 3}: rank 1 is 3.
        assert_eq!(resample_median(&sorted[..3], &[1, 0, 2], 1, 1), 3.0);
    }

    #[test]
    fn resample_median_and_mean_match_the_expanded_resample() {
        // Past the block skipping: 100 values, counts of a seeded resample.
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let sorted: Vec<f64> = (0..100).map(|i| i as f64 * 0.5).collect();
        for n in [99, 100] {
            let indices = UniformIndices::below(n);
            let mut counts = vec![0u32; n];
            let mut expanded = Vec::new();
            for _ in 0..n {
                let i = indices.index(rng.next_u32(), &mut rng);
                counts[i] += 1;
                expanded.push(sorted[i]);
            }
            let median = resample_median(&sorted[..n], &counts, (n - 1) / 2, n / 2);
            assert_eq!(median, Statistic::Median.of(&expanded));
            let mean = weighted_sum(&sorted[..n], &counts) / n as f64;
            assert!((mean - Statistic::Mean.of(&expanded)).abs() < 1e-12);
        }
    }

    #[test]
    fn uniform_indices_cover_the_range_evenly() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let indices = UniformIndices::below(7);
        let mut counts = [0usize; 7];
        for _ in 0..70_000 {
            counts[indices.index(rng.next_u32(), &mut rng)] += 1;
        }
        // Each count is binomial(70000, 1/7): mean 10000, standard deviation 92.6.
        assert!(
            counts.iter().all(|c| c.abs_diff(10_000) < 500),
            "{counts:?}"
        );
    }

    #[test]
    fn statistic_of_values() {
        assert_eq!(Statistic::Mean.of(&[1.0, 2.0, 6.0]), 3.0);
        assert_eq!(Statistic::Median.of(&[6.0, 1.0, 2.0]), 2.0);
        assert_eq!(Statistic::Median.of(&[6.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(Statistic::Median.of(&[]), 0.0);
    }

    #[test]
    fn constant_values_give_a_point_interval() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let values = [0.25; 17];
        for statistic in [Statistic::Mean, Statistic::Median] {
            let interval = bootstrap_interval(&values, statistic, 100, &mut rng);
            assert_eq!(interval, Interval::point(0.25));
        }
    }

    #[test]
    fn degenerate_inputs_give_finite_point_intervals() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        assert_eq!(
            bootstrap_interval(&[], Statistic::Mean, 100, &mut rng),
            Interval::point(0.0)
        );
        assert_eq!(
            bootstrap_interval(&[1.0, 3.0], Statistic::Median, 0, &mut rng),
            Interval::point(2.0)
        );
    }

    #[test]
    fn interval_brackets_the_statistic_and_stays_within_the_data() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let values: Vec<f64> = (0..200).map(|i| ((i * 37) % 101) as f64 / 100.0).collect();
        for statistic in [Statistic::Mean, Statistic::Median] {
            let estimate = statistic.of(&values);
            let interval = bootstrap_interval(&values, statistic, 500, &mut rng);
            assert!(interval.low <= estimate && estimate <= interval.high);
            assert!(0.0 <= interval.low && interval.high <= 1.0);
            assert!(interval.low < interval.high);
        }
    }
}
