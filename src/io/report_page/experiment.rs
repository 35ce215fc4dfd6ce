//! The tables of an experiment result on its report page: the statistics of every series,
//! and each method's verdict against a reference method.

use crate::experiments::comparison::{Comparison, Level, Verdict, compare, holm_adjust};
use crate::experiments::{ExperimentResult, figures};

use super::page::{ReportPage, Table};

/// The reference method of a result's verdicts: `midpoint` when it ran, else the first
/// method.
pub fn reference_method(result: &ExperimentResult) -> Option<&str> {
    result
        .methods
        .iter()
        .find(|m| *m == "midpoint")
        .or(result.methods.first())
        .map(String::as_str)
}

/// The page of an experiment result: its figures, statistics and verdict tables and its
/// specification; the caller adds the title, facts and links.
pub fn experiment_page(result: &ExperimentResult) -> ReportPage {
    let mut tables = Vec::new();
    if let Some(verdicts) = reference_method(result).and_then(|r| verdict_table(result, r)) {
        tables.push(verdicts);
    }
    tables.extend(statistics_tables(result));
    ReportPage {
        subtitle: format!(
            "{} experiment, seed {}: {} ({}) by {}; trilab {}",
            result.kind,
            result.seed,
            result.metric,
            result.unit,
            result.level_label,
            result.trilab_version
        ),
        figures: figures(result),
        tables,
        spec: serde_json::to_string_pretty(&result.spec).ok(),
        ..ReportPage::default()
    }
}

/// A number for a table cell: four significant digits, `-` when absent.
pub fn number(value: Option<f64>) -> String {
    match value {
        None => "-".to_owned(),
        Some(0.0) => "0".to_owned(),
        Some(v) if (1e-3..1e5).contains(&v.abs()) => {
            let decimals = (3 - v.abs().log10().floor() as i32).max(0) as usize;
            format!("{v:.decimals$}")
        }
        Some(v) => format!("{v:.3e}"),
    }
}

/// A fraction as a signed percentage with one decimal (`+3.1 %`).
fn percent(value: f64) -> String {
    format!("{:+.1} %", 100.0 * value)
}

/// The quantile `q` of sorted `values` by linear interpolation between order statistics
/// (numpy's default): position `q (n - 1)`.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    let last = sorted.len().checked_sub(1)?;
    let position = q * last as f64;
    let below = position.floor() as usize;
    let above = position.ceil() as usize;
    let weight = position - below as f64;
    Some(sorted[below] + weight * (sorted[above] - sorted[below]))
}

/// One table per configuration: for every level and method, the trials, failures, mean,
/// median, quartiles, standard deviation, minimum and maximum of the metric.
pub fn statistics_tables(result: &ExperimentResult) -> Vec<Table> {
    result
        .configurations
        .iter()
        .map(|configuration| {
            let rows = result
                .series
                .iter()
                .filter(|s| &s.configuration == configuration)
                .map(|s| {
                    let mut values: Vec<f64> = s.values.iter().flatten().copied().collect();
                    values.sort_by(f64::total_cmp);
                    let st = &s.statistics;
                    vec![
                        number(Some(s.level)),
                        s.method.clone(),
                        st.n.to_string(),
                        st.failures.to_string(),
                        number(st.mean),
                        number(st.median),
                        number(quantile(&values, 0.25)),
                        number(quantile(&values, 0.75)),
                        number(st.std),
                        number(st.min),
                        number(st.max),
                    ]
                })
                .collect();
            Table {
                caption: format!(
                    "{configuration}: {} ({}) per {}",
                    result.metric, result.unit, result.level_label
                ),
                header: [
                    &result.level_label,
                    "method",
                    "n",
                    "failed",
                    "mean",
                    "median",
                    "q25",
                    "q75",
                    "std",
                    "min",
                    "max",
                ]
                .map(str::to_owned)
                .to_vec(),
                rows,
            }
        })
        .collect()
}

/// Every other method of each configuration against `reference`, pooled over the levels
/// (the paired relative difference of the statistics module, Holm-corrected over the
/// page's comparisons); `None` when the result has no series of `reference`.
pub fn verdict_table(result: &ExperimentResult, reference: &str) -> Option<Table> {
    let mut family: Vec<(String, Comparison)> = Vec::new();
    for configuration in &result.configurations {
        let of = |method: &str| {
            result
                .series
                .iter()
                .filter(|s| &s.configuration == configuration && s.method == method)
                .collect::<Vec<_>>()
        };
        let reference_series = of(reference);
        if reference_series.is_empty() {
            continue;
        }
        for method in result.methods.iter().filter(|m| *m != reference) {
            let levels: Vec<Level<'_>> = reference_series
                .iter()
                .filter_map(|r| {
                    of(method)
                        .into_iter()
                        .find(|s| s.level == r.level)
                        .map(|s| (r.values.as_slice(), s.values.as_slice()))
                })
                .collect();
            if !levels.is_empty() {
                let comparison = compare(reference, method, &levels, result.seed);
                family.push((configuration.clone(), comparison));
            }
        }
    }
    if family.is_empty() {
        return None;
    }
    let mut comparisons: Vec<Comparison> = family.iter().map(|(_, c)| c.clone()).collect();
    holm_adjust(&mut comparisons);
    let rows = family
        .iter()
        .zip(&comparisons)
        .map(|((configuration, _), c)| {
            let p = &c.pairing;
            vec![
                configuration.clone(),
                c.second.clone(),
                verdict(c.verdict, &c.first, &c.second),
                format!(
                    "{} [{}, {}]",
                    percent(c.mean),
                    percent(c.mean_interval.low),
                    percent(c.mean_interval.high)
                ),
                format!(
                    "{} [{}, {}]",
                    percent(c.median),
                    percent(c.median_interval.low),
                    percent(c.median_interval.high)
                ),
                format!("{:.2e}", c.p_holm),
                p.shared.to_string(),
                format!(
                    "{} / {} / {}",
                    p.only_first_failed, p.only_second_failed, p.both_failed
                ),
            ]
        })
        .collect();
    Some(Table {
        caption: format!(
            "Against {reference}: r = (e_method - e_{reference}) / mean of the two, pooled over \
             the levels; positive: {reference} has the lower error (95 % bootstrap intervals, \
             Wilcoxon p Holm-corrected over this table)"
        ),
        header: [
            "configuration",
            "method",
            "verdict",
            "mean r [95 %]",
            "median r [95 %]",
            "p (Holm)",
            "shared trials",
            "failed: reference / method / both",
        ]
        .map(str::to_owned)
        .to_vec(),
        rows,
    })
}

fn verdict(verdict: Verdict, first: &str, second: &str) -> String {
    match verdict {
        Verdict::FirstBetter => format!("{first} better"),
        Verdict::SecondBetter => format!("{second} better"),
        Verdict::Equivalent => "equivalent (within 2 %)".to_owned(),
        Verdict::Inconclusive => "inconclusive".to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        // numpy.quantile([1, 2, 4, 8], [0.25, 0.5, 0.75]) = [1.75, 3.0, 5.0]
        let sorted = [1.0, 2.0, 4.0, 8.0];
        assert_eq!(quantile(&sorted, 0.25), Some(1.75));
        assert_eq!(quantile(&sorted, 0.5), Some(3.0));
        assert_eq!(quantile(&sorted, 0.75), Some(5.0));
        assert_eq!(quantile(&[], 0.5), None);
        assert_eq!(quantile(&[7.0], 0.9), Some(7.0));
    }

    #[test]
    fn numbers_keep_four_significant_digits() {
        assert_eq!(number(Some(0.012345)), "0.01235");
        assert_eq!(number(Some(123.456)), "123.5");
        assert_eq!(number(Some(2.0e-7)), "2.000e-7");
        assert_eq!(number(None), "-");
    }
}
