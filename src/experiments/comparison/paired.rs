//! The comparison of two methods over paired trials and its verdict.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::bootstrap::{BOOTSTRAP_RESAMPLES, Interval, Statistic, mean_median_intervals};
use super::holm::holm;
use super::wilcoxon::wilcoxon_signed_rank;

/// The equivalence margin on the relative difference: +-2 %. Relative differences pool
/// across noise levels without the high levels dominating.
pub const EQUIVALENCE_MARGIN: f64 = 0.02;
/// The family-wise significance level of the Holm-corrected Wilcoxon test.
pub const SIGNIFICANCE: f64 = 0.05;

/// One level's trial values of A and of B, trial `t` of one paired with trial `t` of the
/// other.
pub type Level<'a> = (&'a [Option<f64>], &'a [Option<f64>]);

/// The relative difference of a failed method against a successful one: the bound of `r`.
const FAILURE_LOSS: f64 = 2.0;

/// What a comparison concludes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    FirstBetter,
    SecondBetter,
    Equivalent,
    Inconclusive,
}

/// Failure accounting of one pairing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Pairing {
    /// Trials where both methods succeeded.
    pub shared: usize,
    pub only_first_failed: usize,
    pub only_second_failed: usize,
    pub both_failed: usize,
}

/// The statistics of one set of relative differences, and the verdict they support.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evidence {
    /// Number of relative differences.
    pub n: usize,
    pub mean: f64,
    pub mean_interval: Interval,
    pub median: f64,
    pub median_interval: Interval,
    pub p_value: f64,
    pub p_holm: f64,
}

impl Evidence {
    /// The statistics of `differences`, bootstrapped from `rng`.
    ///
    /// No differences: mean, median and intervals 0, p-values 1.
    fn of(differences: &[f64], rng: &mut ChaCha8Rng) -> Self {
        let (mean_interval, median_interval) =
            mean_median_intervals(differences, BOOTSTRAP_RESAMPLES, rng);
        let p_value = wilcoxon_signed_rank(differences);
        Self {
            n: differences.len(),
            mean: Statistic::Mean.of(differences),
            mean_interval,
            median: Statistic::Median.of(differences),
            median_interval,
            p_value,
            p_holm: p_value,
        }
    }

    /// The verdict: [`Verdict::FirstBetter`] when both intervals lie above 0 and
    /// `p_holm < SIGNIFICANCE`, [`Verdict::SecondBetter`] when both lie below 0 and
    /// `p_holm < SIGNIFICANCE`, else [`Verdict::Equivalent`] when both lie inside
    /// `[-EQUIVALENCE_MARGIN, EQUIVALENCE_MARGIN]`, else [`Verdict::Inconclusive`]; always
    /// inconclusive with fewer than 2 differences.
    pub fn verdict(&self) -> Verdict {
        let intervals = [self.mean_interval, self.median_interval];
        let significant = self.p_holm < SIGNIFICANCE;
        if self.n < 2 {
            Verdict::Inconclusive
        } else if significant && intervals.iter().all(|i| i.low > 0.0) {
            Verdict::FirstBetter
        } else if significant && intervals.iter().all(|i| i.high < 0.0) {
            Verdict::SecondBetter
        } else if intervals
            .iter()
            .all(|i| -EQUIVALENCE_MARGIN <= i.low && i.high <= EQUIVALENCE_MARGIN)
        {
            Verdict::Equivalent
        } else {
            Verdict::Inconclusive
        }
    }
}

/// One comparison of A (first) against B (second).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub first: String,
    pub second: String,
    pub pairing: Pairing,
    /// Mean and median of `r_t = (e_B - e_A) / ((e_A + e_B) / 2)` over the shared trials
    /// (positive: A has the lower error), with 95 % paired bootstrap percentile intervals.
    /// No shared trial: 0 and `[0, 0]`.
    pub mean: f64,
    pub mean_interval: Interval,
    pub median: f64,
    pub median_interval: Interval,
    /// Two-sided Wilcoxon signed-rank p-value of the `r_t`, and after Holm's correction
    /// over the family (equal to `p_value` until [`holm_adjust`] runs). No shared trial: 1.
    pub p_value: f64,
    pub p_holm: f64,
    pub verdict: Verdict,
    /// The verdict when a trial where exactly one method failed counts as a loss for that
    /// method (`r_t = +2` or `-2`, the bound of `r`): says which verdicts hinge on
    /// failures.
    pub verdict_failures_as_losses: Verdict,
    /// The statistics behind `verdict_failures_as_losses`: the shared `r_t` and one `+-2`
    /// per one-sided failure (equal to the shared statistics when there is none).
    pub failures_as_losses: Evidence,
}

impl Comparison {
    /// The statistics of the shared trials, behind `verdict`.
    pub fn shared(&self) -> Evidence {
        Evidence {
            n: self.pairing.shared,
            mean: self.mean,
            mean_interval: self.mean_interval,
            median: self.median,
            median_interval: self.median_interval,
            p_value: self.p_value,
            p_holm: self.p_holm,
        }
    }
}

/// The relative difference `r = (b - a) / ((|a| + |b|) / 2)` of errors `a` (first) and
/// `b` (second): in `[-2, 2]`, positive when `a` is the lower, 0 when both are 0.
pub fn relative_difference(a: f64, b: f64) -> f64 {
    let r = (b - a) / ((a.abs() + b.abs()) / 2.0);
    if r.is_finite() {
        r
    } else if a == b {
        0.0
    } else {
        // Overflow of the sums: the same ratio on values scaled to at most 1.
        let scale = a.abs().max(b.abs());
        let (a, b) = (a / scale, b / scale);
        (b - a) / ((a.abs() + b.abs()) / 2.0)
    }
}

/// Compares A and B over one or several levels: `levels[k] = (a_values, b_values)`, trial
/// `t` of A paired with trial `t` of B; the relative differences of every level pool.
///
/// # Method
/// A trial value that is `None` or not finite is a failure. Over the trials where both
/// succeeded, `r_t` ([`relative_difference`]) gives the mean and median, their 95 %
/// percentile bootstrap intervals ([`BOOTSTRAP_RESAMPLES`] resamples of the pooled trial
/// indices, ChaCha8 seeded by `seed` on stream 0) and the two-sided Wilcoxon signed-rank
/// p-value; [`Evidence::verdict`] decides. The failures-as-losses statistics add `-2` per
/// trial only A failed and `+2` per trial only B failed, bootstrapped on stream 1.
///
/// # Reference
/// Wilcoxon 1945; Efron & Tibshirani 1993 (percentile bootstrap); the verdict's
/// significance is corrected over a family by [`holm_adjust`] (Holm 1979).
///
/// # Degenerate cases
/// Fewer than 2 shared trials: `verdict` is inconclusive; the statistics of one trial are
/// its `r_t` with point intervals, of none 0 with p-value 1. No value is ever NaN.
///
/// # Panics
/// When the two methods have a different number of trials at a level.
pub fn compare(first: &str, second: &str, levels: &[Level<'_>], seed: u64) -> Comparison {
    let mut pairing = Pairing::default();
    let mut shared = Vec::new();
    let mut losses = Vec::new();
    for (level, (a_values, b_values)) in levels.iter().enumerate() {
        assert_eq!(
            a_values.len(),
            b_values.len(),
            "level {level}: {first} has {} trials, {second} has {}",
            a_values.len(),
            b_values.len()
        );
        for (a, b) in a_values.iter().zip(b_values.iter()) {
            match (success(*a), success(*b)) {
                (Some(a), Some(b)) => {
                    pairing.shared += 1;
                    shared.push(relative_difference(a, b));
                }
                (None, Some(_)) => {
                    pairing.only_first_failed += 1;
                    losses.push(-FAILURE_LOSS);
                }
                (Some(_), None) => {
                    pairing.only_second_failed += 1;
                    losses.push(FAILURE_LOSS);
                }
                (None, None) => pairing.both_failed += 1,
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let evidence = Evidence::of(&shared, &mut rng);
    let failures_as_losses = if losses.is_empty() {
        evidence.clone()
    } else {
        rng.set_stream(1);
        shared.extend_from_slice(&losses);
        Evidence::of(&shared, &mut rng)
    };
    Comparison {
        first: first.to_owned(),
        second: second.to_owned(),
        pairing,
        mean: evidence.mean,
        mean_interval: evidence.mean_interval,
        median: evidence.median,
        median_interval: evidence.median_interval,
        p_value: evidence.p_value,
        p_holm: evidence.p_holm,
        verdict: evidence.verdict(),
        verdict_failures_as_losses: failures_as_losses.verdict(),
        failures_as_losses,
    }
}

/// Replaces every comparison's `p_holm` (and that of its failures-as-losses statistics) by
/// Holm's correction over the family, and recomputes both verdicts.
pub fn holm_adjust(family: &mut [Comparison]) {
    let shared = holm(&family.iter().map(|c| c.p_value).collect::<Vec<_>>());
    let with_losses = holm(
        &family
            .iter()
            .map(|c| c.failures_as_losses.p_value)
            .collect::<Vec<_>>(),
    );
    for ((comparison, p), p_losses) in family.iter_mut().zip(shared).zip(with_losses) {
        comparison.p_holm = p;
        comparison.verdict = comparison.shared().verdict();
        comparison.failures_as_losses.p_holm = p_losses;
        comparison.verdict_failures_as_losses = comparison.failures_as_losses.verdict();
    }
}

fn success(value: Option<f64>) -> Option<f64> {
    value.filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Errors of B as `ratio` times those of A, on `n` trials with A's errors 1, 2, 4, ...:
    /// powers of two scale exactly, so every trial has the same `r` to the bit.
    fn scaled(n: usize, ratio: f64) -> (Vec<Option<f64>>, Vec<Option<f64>>) {
        let a: Vec<Option<f64>> = (0..n).map(|i| Some((i as f64).exp2())).collect();
        let b = a.iter().map(|v| v.map(|x| x * ratio)).collect();
        (a, b)
    }

    /// Errors of B as `ratio` times those of A times a factor in `[0.85, 1.15]` varying
    /// with the trial.
    fn noisy(n: usize, ratio: f64) -> (Vec<Option<f64>>, Vec<Option<f64>>) {
        let a: Vec<Option<f64>> = (1..=n).map(|i| Some(i as f64)).collect();
        let factor = |i: usize| 0.85 + ((i * 7919) % 13) as f64 / 40.0;
        let b = a
            .iter()
            .enumerate()
            .map(|(i, v)| v.map(|x| x * ratio * factor(i)))
            .collect();
        (a, b)
    }

    fn one_level(a: &[Option<f64>], b: &[Option<f64>]) -> Comparison {
        compare("a", "b", &[(a, b)], 7)
    }

    fn evidence(n: usize, mean: Interval, median: Interval, p_holm: f64) -> Evidence {
        Evidence {
            n,
            mean: (mean.low + mean.high) / 2.0,
            mean_interval: mean,
            median: (median.low + median.high) / 2.0,
            median_interval: median,
            p_value: p_holm,
            p_holm,
        }
    }

    fn interval(low: f64, high: f64) -> Interval {
        Interval { low, high }
    }

    #[test]
    fn relative_difference_is_bounded_and_zero_for_two_zeros() {
        assert_eq!(relative_difference(1.0, 3.0), 1.0);
        assert_eq!(relative_difference(3.0, 1.0), -1.0);
        assert_eq!(relative_difference(0.0, 5.0), 2.0);
        assert_eq!(relative_difference(5.0, 0.0), -2.0);
        assert_eq!(relative_difference(0.0, 0.0), 0.0);
        assert_eq!(relative_difference(f64::MAX, f64::MAX), 0.0);
        assert_eq!(relative_difference(-f64::MAX, f64::MAX), 2.0);
    }

    #[test]
    fn verdict_needs_both_intervals_on_one_side_and_significance() {
        let above = interval(0.01, 0.2);
        let below = interval(-0.2, -0.01);
        let straddling = interval(-0.1, 0.2);
        let narrow = interval(-0.015, 0.019);
        let v = |m, d, p| evidence(40, m, d, p).verdict();
        assert_eq!(v(above, above, 0.01), Verdict::FirstBetter);
        assert_eq!(v(below, below, 0.01), Verdict::SecondBetter);
        assert_eq!(v(above, above, 0.05), Verdict::Inconclusive);
        assert_eq!(v(above, straddling, 0.01), Verdict::Inconclusive);
        assert_eq!(v(above, below, 0.01), Verdict::Inconclusive);
        assert_eq!(v(narrow, narrow, 0.5), Verdict::Equivalent);
        assert_eq!(
            v(narrow, interval(-0.01, 0.021), 0.5),
            Verdict::Inconclusive
        );
        // A significant difference inside the margin is still a difference.
        let small = interval(0.001, 0.01);
        assert_eq!(v(small, small, 0.001), Verdict::FirstBetter);
        assert_eq!(v(small, small, 0.2), Verdict::Equivalent);
        assert_eq!(
            evidence(1, above, above, 0.0).verdict(),
            Verdict::Inconclusive
        );
    }

    #[test]
    fn a_consistently_lower_error_wins() {
        // B's error is 30 % above A's on every trial: r = 0.3 / 1.15 each time.
        let (a, b) = scaled(30, 1.3);
        let c = one_level(&a, &b);
        let r = 0.3 / 1.15;
        assert!((c.mean - r).abs() < 1e-12 && (c.median - r).abs() < 1e-12);
        assert!(c.p_value < 1e-6);
        assert_eq!(c.verdict, Verdict::FirstBetter);
        let swapped = compare("b", "a", &[(&b, &a)], 7);
        assert_eq!(swapped.verdict, Verdict::SecondBetter);
        assert!((swapped.mean + r).abs() < 1e-12);
    }

    #[test]
    fn identical_methods_are_equivalent() {
        let (a, b) = scaled(25, 1.0);
        let c = one_level(&a, &b);
        assert_eq!((c.mean, c.median, c.p_value), (0.0, 0.0, 1.0));
        assert_eq!(c.mean_interval, Interval::point(0.0));
        assert_eq!(c.verdict, Verdict::Equivalent);
    }

    #[test]
    fn pairing_counts_every_kind_of_failure() {
        let a = [Some(1.0), None, Some(f64::NAN), None, Some(2.0), Some(3.0)];
        let b = [
            Some(1.0),
            Some(1.0),
            None,
            Some(f64::INFINITY),
            None,
            Some(3.0),
        ];
        let c = one_level(&a, &b);
        assert_eq!(
            c.pairing,
            Pairing {
                shared: 2,
                only_first_failed: 1,
                only_second_failed: 1,
                both_failed: 2,
            }
        );
        assert_eq!(c.failures_as_losses.n, 4);
    }

    #[test]
    fn levels_pool_and_keep_their_own_pairing() {
        let (a, b) = noisy(25, 1.2);
        let pooled = compare("a", "b", &[(&a[..10], &b[..10]), (&a[10..], &b[10..])], 7);
        assert_eq!(pooled.pairing.shared, 25);
        assert_eq!(pooled, one_level(&a, &b));
    }

    #[test]
    fn failures_as_losses_can_turn_a_verdict() {
        // A is 10 % better wherever both succeed, but fails on two trials in three.
        let (mut a, b) = scaled(60, 1.1);
        for t in (0..60).filter(|t| t % 3 != 0) {
            a[t] = None;
        }
        let c = one_level(&a, &b);
        assert_eq!(c.pairing.only_first_failed, 40);
        assert_eq!(c.verdict, Verdict::FirstBetter);
        assert_eq!(c.verdict_failures_as_losses, Verdict::SecondBetter);
        assert_eq!(c.failures_as_losses.n, 60);
        assert!(c.failures_as_losses.mean < 0.0);
    }

    #[test]
    fn without_one_sided_failures_both_verdicts_share_their_statistics() {
        let (mut a, mut b) = scaled(20, 1.5);
        a[3] = None;
        b[3] = None;
        let c = one_level(&a, &b);
        assert_eq!(c.pairing.both_failed, 1);
        assert_eq!(c.failures_as_losses, c.shared());
        assert_eq!(c.verdict, c.verdict_failures_as_losses);
    }

    #[test]
    fn no_shared_trial_is_inconclusive_and_finite() {
        let c = one_level(&[None, Some(1.0)], &[Some(1.0), None]);
        assert_eq!(c.pairing.shared, 0);
        assert_eq!(
            (c.mean, c.median, c.p_value, c.p_holm),
            (0.0, 0.0, 1.0, 1.0)
        );
        assert_eq!(c.mean_interval, Interval::point(0.0));
        assert_eq!(c.median_interval, Interval::point(0.0));
        assert_eq!(c.verdict, Verdict::Inconclusive);
        assert_eq!(c.failures_as_losses.n, 2);
        assert!(serde_json::to_string(&c).is_ok());

        let empty = compare("a", "b", &[], 1);
        assert_eq!(empty.pairing, Pairing::default());
        assert_eq!(empty.verdict, Verdict::Inconclusive);
        assert_eq!(empty.verdict_failures_as_losses, Verdict::Inconclusive);
    }

    #[test]
    fn one_shared_trial_is_inconclusive_with_a_point_interval() {
        let c = one_level(&[Some(1.0)], &[Some(3.0)]);
        assert_eq!((c.mean, c.median), (1.0, 1.0));
        assert_eq!(c.mean_interval, Interval::point(1.0));
        assert_eq!(c.p_value, 1.0);
        assert_eq!(c.verdict, Verdict::Inconclusive);
        let zero = one_level(&[Some(0.0)], &[Some(0.0)]);
        assert_eq!(zero.verdict, Verdict::Inconclusive);
    }

    #[test]
    fn no_value_is_ever_nan() {
        let cases: [Level<'_>; 5] = [
            (&[], &[]),
            (&[None], &[None]),
            (&[Some(0.0), Some(0.0)], &[Some(0.0), Some(0.0)]),
            (
                &[Some(f64::NAN), Some(1.0)],
                &[Some(1.0), Some(f64::NEG_INFINITY)],
            ),
            (&[Some(0.0), Some(1e-300)], &[Some(f64::MAX), Some(0.0)]),
        ];
        for (a, b) in cases {
            let c = one_level(a, b);
            let json = serde_json::to_string(&c).expect("every value is finite");
            assert!(!json.contains("null"), "{json}");
        }
    }

    #[test]
    fn holm_adjust_corrects_the_family_and_recomputes_verdicts() {
        // Three comparisons: the corrected p-values are Holm's of the raw ones, and the
        // clear wins stay wins.
        let (a, b) = scaled(30, 1.3);
        let (c, d) = scaled(12, 1.05);
        let mut family = vec![
            one_level(&a, &b),
            one_level(&c, &d),
            compare("b", "a", &[(&b, &a)], 3),
        ];
        let raw: Vec<f64> = family.iter().map(|c| c.p_value).collect();
        holm_adjust(&mut family);
        let expected = holm(&raw);
        for (c, p) in family.iter().zip(&expected) {
            assert_eq!(c.p_holm, *p);
            assert_eq!(c.failures_as_losses.p_holm, *p);
            assert!(c.p_holm >= c.p_value);
        }
        assert_eq!(family[0].verdict, Verdict::FirstBetter);
        assert_eq!(family[2].verdict, Verdict::SecondBetter);
    }

    #[test]
    fn holm_adjust_can_remove_significance() {
        // p = 0.03 alone is significant; in a family of three it is not.
        let significant = evidence(30, interval(0.1, 0.2), interval(0.1, 0.2), 0.03);
        assert_eq!(significant.verdict(), Verdict::FirstBetter);
        let (a, b) = scaled(30, 1.3);
        let template = one_level(&a, &b);
        let mut family: Vec<Comparison> = (0..3)
            .map(|_| {
                let mut c = template.clone();
                c.mean_interval = significant.mean_interval;
                c.median_interval = significant.median_interval;
                c.p_value = 0.03;
                c.p_holm = 0.03;
                c.failures_as_losses = Evidence {
                    n: 30,
                    ..significant.clone()
                };
                c
            })
            .collect();
        holm_adjust(&mut family);
        for c in &family {
            assert!((c.p_holm - 0.09).abs() < 1e-15);
            assert_eq!(c.verdict, Verdict::Inconclusive);
            assert_eq!(c.verdict_failures_as_losses, Verdict::Inconclusive);
        }
    }

    #[test]
    fn same_seed_same_comparison() {
        let (a, b) = noisy(50, 1.1);
        let json = |seed| serde_json::to_string(&compare("a", "b", &[(&a, &b)], seed)).unwrap();
        let (first, again, other) = (json(11), json(11), json(12));
        assert_eq!(first, again);
        assert_ne!(first, other);
    }
}
