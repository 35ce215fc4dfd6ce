//! The paired-comparison statistics against scipy 1.17 (tests/fixtures/comparison, written
//! by scripts/comparison_fixtures.py).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use trilab::experiments::comparison::{
    BOOTSTRAP_RESAMPLES, Comparison, Level, Pairing, Statistic, bootstrap_interval, compare, holm,
    relative_difference, wilcoxon_signed_rank,
};

/// The normal approximation's p-value: trilab and scipy share the statistic bit for bit
/// (half-integer rank sums, the same order of operations for z) and differ only in
/// their erfc, each within a few ulps; 1e-12 leaves room for the error growth of erfc's
/// exponential in the far tail (|z| up to 10 here).
const P_VALUE_RELATIVE: f64 = 1e-12;
/// Means and medians of the same values, summed in a different order.
const ESTIMATE_ABSOLUTE: f64 = 1e-15;

#[derive(Deserialize)]
struct Fixture<T> {
    cases: T,
}

fn fixture<T: for<'de> Deserialize<'de>>(name: &str) -> T {
    let path = format!(
        "{}/tests/fixtures/comparison/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let fixture: Fixture<T> = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    fixture.cases
}

#[derive(Deserialize)]
struct WilcoxonCase {
    name: String,
    path: String,
    differences: Vec<f64>,
    p_value: f64,
}

fn assert_relative(got: f64, expected: f64, tolerance: f64, what: &str) {
    let error = ((got - expected) / expected).abs();
    assert!(
        error <= tolerance,
        "{what}: {got} against scipy's {expected} (relative error {error:.1e})"
    );
}

#[test]
fn wilcoxon_p_values_match_scipy_on_every_path() {
    let cases: Vec<WilcoxonCase> = fixture("wilcoxon");
    let mut paths = std::collections::BTreeSet::new();
    for case in &cases {
        let p = wilcoxon_signed_rank(&case.differences);
        match case.path.as_str() {
            // Exact and enumerated p-values are counts over 2^m: exact in floating point
            // on both sides.
            "exact" | "permutation" => assert_eq!(p, case.p_value, "{}", case.name),
            "asymptotic" => assert_relative(p, case.p_value, P_VALUE_RELATIVE, &case.name),
            other => panic!("unknown path {other}"),
        }
        paths.insert(case.path.as_str());
    }
    assert_eq!(paths.len(), 3, "every path is covered: {paths:?}");
}

#[derive(Deserialize)]
struct HolmCase {
    p_values: Vec<f64>,
    adjusted: Vec<f64>,
}

#[test]
fn holm_matches_an_independent_numpy_implementation_exactly() {
    let cases: Vec<HolmCase> = fixture("holm");
    for case in &cases {
        assert_eq!(holm(&case.p_values), case.adjusted, "{:?}", case.p_values);
    }
}

#[derive(Deserialize)]
struct BootstrapCase {
    name: String,
    differences: Vec<f64>,
    mean: BootstrapStatistic,
    median: BootstrapStatistic,
}

#[derive(Deserialize)]
struct BootstrapStatistic {
    estimate: f64,
    low_bands: Vec<Band>,
    high_bands: Vec<Band>,
}

/// Where a percentile-interval bound from `resamples` resamples must lie: the range of
/// scipy's 20000-resample bootstrap distribution between the probabilities `p -+ 4 s`,
/// `s = sqrt(p (1 - p) (1 / resamples + 1 / 20000))` the Monte Carlo standard error of
/// the empirical CDF at a p-quantile estimate (ours and scipy's combined); ends taken
/// outward to the order statistics so that a discrete (median) distribution keeps its
/// atoms. At 4 standard errors the 32 bounds checked here fail by chance with
/// probability below 0.2 %.
#[derive(Deserialize)]
struct Band {
    resamples: usize,
    values: [f64; 2],
}

#[test]
fn bootstrap_intervals_agree_with_scipy_within_the_monte_carlo_error() {
    let cases: Vec<BootstrapCase> = fixture("bootstrap");
    for (k, case) in cases.iter().enumerate() {
        for (statistic, reference) in [
            (Statistic::Mean, &case.mean),
            (Statistic::Median, &case.median),
        ] {
            let estimate = statistic.of(&case.differences);
            assert!(
                (estimate - reference.estimate).abs() <= ESTIMATE_ABSOLUTE,
                "{} {statistic:?}: {estimate} against numpy's {}",
                case.name,
                reference.estimate
            );
            assert!(
                reference
                    .low_bands
                    .iter()
                    .any(|b| b.resamples == BOOTSTRAP_RESAMPLES),
                "the fixture checks the resample count compare() uses"
            );
            for (low_band, high_band) in reference.low_bands.iter().zip(&reference.high_bands) {
                let resamples = low_band.resamples;
                assert_eq!(high_band.resamples, resamples);
                let mut rng = ChaCha8Rng::seed_from_u64(100 + k as u64);
                let interval =
                    bootstrap_interval(&case.differences, statistic, resamples, &mut rng);
                for (bound, band, side) in [
                    (interval.low, low_band, "low"),
                    (interval.high, high_band, "high"),
                ] {
                    assert!(
                        band.values[0] <= bound && bound <= band.values[1],
                        "{} {statistic:?} {side} bound from {resamples} resamples: {bound} \
                         outside scipy's Monte Carlo band {:?}",
                        case.name,
                        band.values
                    );
                }
            }
        }
    }
}

#[derive(Deserialize)]
struct CompareCase {
    levels: Vec<LevelValues>,
    pairing: Pairing,
    shared_differences: Vec<f64>,
    mean: f64,
    median: f64,
    p_value: f64,
    failures_as_losses_p_value: f64,
}

#[derive(Deserialize)]
struct LevelValues {
    a: Vec<Option<f64>>,
    b: Vec<Option<f64>>,
}

fn compare_case(case: &CompareCase, seed: u64) -> Comparison {
    let levels: Vec<Level<'_>> = case
        .levels
        .iter()
        .map(|l| (l.a.as_slice(), l.b.as_slice()))
        .collect();
    compare("a", "b", &levels, seed)
}

#[test]
fn compare_pools_levels_counts_failures_and_matches_scipy() {
    let case: CompareCase = fixture("compare");
    let c = compare_case(&case, 5);
    assert_eq!(c.pairing, case.pairing);
    assert_eq!(c.failures_as_losses.n, {
        let p = &case.pairing;
        p.shared + p.only_first_failed + p.only_second_failed
    });
    // The relative differences are computed with the same operations on both sides.
    let ours: Vec<f64> = case
        .levels
        .iter()
        .flat_map(|l| l.a.iter().zip(&l.b))
        .filter_map(|(a, b)| Some(relative_difference((*a)?, (*b)?)))
        .collect();
    assert_eq!(ours, case.shared_differences);
    assert!((c.mean - case.mean).abs() <= ESTIMATE_ABSOLUTE);
    assert!((c.median - case.median).abs() <= ESTIMATE_ABSOLUTE);
    assert_relative(c.p_value, case.p_value, P_VALUE_RELATIVE, "shared p-value");
    assert_relative(
        c.failures_as_losses.p_value,
        case.failures_as_losses_p_value,
        P_VALUE_RELATIVE,
        "failures-as-losses p-value",
    );
    assert!(c.mean_interval.low <= c.mean && c.mean <= c.mean_interval.high);
    assert!(c.median_interval.low <= c.median && c.median <= c.median_interval.high);
}

#[test]
fn compare_is_deterministic_in_its_seed() {
    let case: CompareCase = fixture("compare");
    let bytes = |seed| serde_json::to_vec(&compare_case(&case, seed)).unwrap();
    assert_eq!(bytes(5), bytes(5));
    assert_ne!(bytes(5), bytes(6));
}
