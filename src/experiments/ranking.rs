//! Which method wins: per (configuration, level), the method with the lowest mean error and
//! whether its lead over every other method exceeds the noise of the comparison.

use serde::Serialize;

use super::{ExperimentResult, Series};

/// How many paired standard errors a lead must exceed to count as decisive.
pub const DECISIVE_STANDARD_ERRORS: f64 = 2.0;

/// The comparison of every method at one (configuration, level).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ranking {
    pub configuration: String,
    pub level: f64,
    /// The method with the lowest mean error.
    pub best: String,
    /// Every method's mean, in the result's method order.
    pub means: Vec<(String, f64)>,
    /// For every other method: the paired mean difference (other - best) over the trials
    /// where both succeeded, and its standard error.
    pub leads: Vec<Lead>,
}

/// The lead of the best method over one other method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lead {
    pub method: String,
    pub difference: f64,
    pub standard_error: f64,
}

impl Lead {
    /// The difference exceeds [`DECISIVE_STANDARD_ERRORS`] standard errors.
    pub fn is_decisive(&self) -> bool {
        self.difference > DECISIVE_STANDARD_ERRORS * self.standard_error
    }
}

impl Ranking {
    /// The best method leads every other method decisively.
    pub fn is_decisive(&self) -> bool {
        self.leads.iter().all(Lead::is_decisive)
    }

    pub fn mean(&self, method: &str) -> Option<f64> {
        self.means
            .iter()
            .find(|(m, _)| m == method)
            .map(|(_, v)| *v)
    }
}

/// Rankings of `methods` (all of the result's methods when empty) per (configuration,
/// level), in the result's order. Methods without a mean at a level are left out there.
///
/// # Method
/// The trials of two methods pair up (trial `t` of every method sees the same scene and
/// noise), so the lead of the best method `b` over `m` is the mean of
/// `d_t = e_m,t - e_b,t` with standard error `std(d) / sqrt(n)`: far tighter than
/// comparing two independent means.
pub fn rankings(result: &ExperimentResult, methods: &[&str]) -> Vec<Ranking> {
    let mut out = Vec::new();
    let mut groups: Vec<(&str, f64)> = Vec::new();
    for s in &result.series {
        if !groups
            .iter()
            .any(|(c, l)| *c == s.configuration && *l == s.level)
        {
            groups.push((&s.configuration, s.level));
        }
    }
    for (configuration, level) in groups {
        let series: Vec<&Series> = result
            .series
            .iter()
            .filter(|s| s.configuration == configuration && s.level == level)
            .filter(|s| methods.is_empty() || methods.contains(&s.method.as_str()))
            .filter(|s| s.statistics.mean.is_some())
            .collect();
        let Some(best) = series.iter().min_by(|a, b| {
            a.statistics
                .mean
                .unwrap_or(f64::INFINITY)
                .total_cmp(&b.statistics.mean.unwrap_or(f64::INFINITY))
        }) else {
            continue;
        };
        let leads = series
            .iter()
            .filter(|s| s.method != best.method)
            .map(|s| paired_lead(best, s))
            .collect();
        out.push(Ranking {
            configuration: configuration.to_owned(),
            level,
            best: best.method.clone(),
            means: series
                .iter()
                .map(|s| (s.method.clone(), s.statistics.mean.unwrap_or(f64::NAN)))
                .collect(),
            leads,
        });
    }
    out
}

fn paired_lead(best: &Series, other: &Series) -> Lead {
    let differences: Vec<f64> = best
        .values
        .iter()
        .zip(&other.values)
        .filter_map(|(b, o)| Some((*o)? - (*b)?))
        .filter(|d| d.is_finite())
        .collect();
    let n = differences.len() as f64;
    let mean = differences.iter().sum::<f64>() / n;
    let variance = differences.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0);
    Lead {
        method: other.method.clone(),
        difference: mean,
        standard_error: if n >= 2.0 {
            (variance / n).sqrt()
        } else {
            f64::INFINITY
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::Statistics;

    fn series(method: &str, values: &[f64]) -> Series {
        let values: Vec<Option<f64>> = values.iter().map(|v| Some(*v)).collect();
        Series {
            configuration: "conf1".into(),
            level: 1.0,
            method: method.into(),
            statistics: Statistics::of(&values),
            values,
            runs: Vec::new(),
            told: None,
        }
    }

    #[test]
    fn paired_lead_uses_the_trial_by_trial_differences() {
        // b beats m by exactly 1 in every trial, although both vary a lot: the paired
        // standard error is 0, so the lead is decisive.
        let b = series("b", &[1.0, 10.0, 100.0, 5.0]);
        let m = series("m", &[2.0, 11.0, 101.0, 6.0]);
        let lead = paired_lead(&b, &m);
        assert_eq!((lead.difference, lead.standard_error), (1.0, 0.0));
        assert!(lead.is_decisive());
        // Differences 1, -1, 1, -1 + 0.4: mean 0.1, std 1.1547..., se 0.577: not decisive.
        let m = series("m", &[2.0, 9.0, 101.0, 4.4]);
        let lead = paired_lead(&b, &m);
        assert!((lead.difference - 0.1).abs() < 1e-12 && !lead.is_decisive());
    }
}
