//! The paper's question asked again after bundle adjustment: on the bundle adjustment
//! variants, mid-point against L2 after the adjustment started from each, each against its
//! own starting points, and whether one start converges in fewer iterations or to a lower
//! cost.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::claims::{Claim, Finding, Results, STABLE_SEEDS};
use super::comparison::{Comparison, compare, holm_adjust};
use super::paper_claims::{contrast, reconstruction_configuration};
use super::{ALL_SUBSETS, ExperimentResult, Preset, adjusted_id, is_adjusted};
use crate::triangulation::Method;

/// Claim id: mid-point against L2 after bundle adjustment.
pub const AFTER_ADJUSTMENT_CLAIM: &str = "after-bundle-adjustment-midpoint-beats-l2";
/// Claim id: each method's points after bundle adjustment against before.
pub const ADJUSTMENT_IMPROVES_CLAIM: &str = "bundle-adjustment-lowers-the-error";

/// The bundle adjustment variants with their configuration.
fn adjusted_summaries(presets: &[Preset]) -> Vec<(String, String)> {
    presets
        .iter()
        .filter(|p| is_adjusted(p))
        .filter_map(|p| Some((p.id.clone(), reconstruction_configuration(p)?)))
        .collect()
}

/// The error contrasts of the bundle adjustment variants, a family of their own (their
/// Holm correction leaves the paper's claims as they are): mid-point against L2 after the
/// adjustment, and mid-point and L2 after it against their own starting points.
pub fn adjustment_claims(presets: &[Preset]) -> Vec<Claim> {
    let summaries = adjusted_summaries(presets);
    if summaries.is_empty() {
        return Vec::new();
    }
    let (midpoint, l2) = (Method::Midpoint.id(), Method::L2.id());
    vec![
        Claim {
            id: AFTER_ADJUSTMENT_CLAIM.into(),
            statement: "Mid-point still has lower errors than L2 once the cameras and the \
                        points are bundle-adjusted from each (the paper's figs 8, 11, 13, 14 \
                        and the other real scenes, asked again after the adjustment; \
                        equivalent: the choice of the starting method stops mattering)."
                .into(),
            expected: vec![Finding::FirstBetter],
            rows: summaries
                .iter()
                .map(|(p, c)| contrast(p, c, &adjusted_id(midpoint), &adjusted_id(l2)))
                .collect(),
        },
        Claim {
            id: ADJUSTMENT_IMPROVES_CLAIM.into(),
            statement: "Bundle adjustment lowers the point errors of mid-point's and L2's \
                        reconstructions (after against before, the same runs)."
                .into(),
            expected: vec![Finding::FirstBetter],
            rows: summaries
                .iter()
                .flat_map(|(p, c)| {
                    [midpoint, l2]
                        .map(|m| contrast(p, c, &adjusted_id(m), m))
                        .into_iter()
                })
                .collect(),
        },
    ]
}

/// What a convergence row compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AdjustmentMeasure {
    /// The cost the adjustment ended at (sum of squared reprojection errors, px^2).
    FinalCost,
    /// The linear solves it took.
    Iterations,
}

impl AdjustmentMeasure {
    pub fn id(self) -> &'static str {
        match self {
            Self::FinalCost => "final cost",
            Self::Iterations => "iterations",
        }
    }
}

/// The adjustment started from mid-point's points against the one started from L2's, on
/// one measure of one variant, over the seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdjustmentRow {
    pub preset: String,
    pub configuration: String,
    pub measure: AdjustmentMeasure,
    /// Series ids: `midpoint+ba` and `l2+ba`.
    pub first: String,
    pub second: String,
    /// One per seed.
    pub findings: Vec<Finding>,
    /// The finding of most seeds (a tie goes to the first seed's).
    pub finding: Finding,
    pub agreeing: usize,
    pub stable: bool,
    /// The first seed's comparison (lower is better), Holm-adjusted over the seed's rows.
    pub comparison: Comparison,
    /// The first seed's medians over the runs of each start.
    pub first_median: Option<f64>,
    pub second_median: Option<f64>,
}

/// Every run's value of `measure` in the `method` series of a configuration of `result`
/// (every subset's runs, in order, for [`ALL_SUBSETS`]); `None` where the adjustment failed.
pub fn adjustment_values(
    result: &ExperimentResult,
    configuration: &str,
    method: &str,
    measure: AdjustmentMeasure,
) -> Vec<Option<f64>> {
    result
        .series
        .iter()
        .filter(|s| s.method == method)
        .filter(|s| {
            if configuration == ALL_SUBSETS {
                s.configuration != ALL_SUBSETS
            } else {
                s.configuration == configuration
            }
        })
        .flat_map(|s| &s.runs)
        .map(|run| {
            run.adjustment.map(|r| match measure {
                AdjustmentMeasure::FinalCost => r.final_cost,
                AdjustmentMeasure::Iterations => r.iterations as f64,
            })
        })
        .collect()
}

fn median(values: &[Option<f64>]) -> Option<f64> {
    let mut known: Vec<f64> = values.iter().flatten().copied().collect();
    if known.is_empty() {
        return None;
    }
    known.sort_by(f64::total_cmp);
    let n = known.len();
    Some(if n % 2 == 1 {
        known[n / 2]
    } else {
        (known[n / 2 - 1] + known[n / 2]) / 2.0
    })
}

/// A stable bootstrap seed for a row and a seed: FNV-1a of its description.
fn bootstrap_seed(preset: &str, measure: AdjustmentMeasure, seed: u64) -> u64 {
    format!("{preset}/{}/{seed}", measure.id())
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        })
}

/// Mid-point's start against L2's on the final cost and on the iterations, per variant of
/// `presets`, each seed's rows one family for Holm's correction; a row's finding is that of
/// most seeds, stable when at least [`STABLE_SEEDS`] agree.
///
/// # Errors
/// A variant without a result for a seed.
pub fn adjustment_convergence(
    presets: &[Preset],
    results: &Results,
    seeds: &[u64],
) -> Result<Vec<AdjustmentRow>, String> {
    let (first, second) = (
        adjusted_id(Method::Midpoint.id()),
        adjusted_id(Method::L2.id()),
    );
    let rows: Vec<(String, String, AdjustmentMeasure)> = adjusted_summaries(presets)
        .into_iter()
        .flat_map(|(p, c)| {
            [AdjustmentMeasure::FinalCost, AdjustmentMeasure::Iterations]
                .map(|m| (p.clone(), c.clone(), m))
        })
        .collect();
    let mut per_seed: Vec<Vec<Comparison>> = Vec::with_capacity(seeds.len());
    let mut medians = Vec::new();
    for (s, &seed) in seeds.iter().enumerate() {
        let mut family = Vec::with_capacity(rows.len());
        for (preset, configuration, measure) in &rows {
            let result = results
                .get(&(preset.clone(), seed))
                .ok_or_else(|| format!("no result of preset {preset} with seed {seed}"))?;
            let a = adjustment_values(result, configuration, &first, *measure);
            let b = adjustment_values(result, configuration, &second, *measure);
            if s == 0 {
                medians.push((median(&a), median(&b)));
            }
            family.push(compare(
                &first,
                &second,
                &[(a.as_slice(), b.as_slice())],
                bootstrap_seed(preset, *measure, seed),
            ));
        }
        holm_adjust(&mut family);
        per_seed.push(family);
    }
    Ok(rows
        .iter()
        .enumerate()
        .map(|(r, (preset, configuration, measure))| {
            let findings: Vec<Finding> = per_seed
                .iter()
                .map(|family| Finding::from(family[r].verdict))
                .collect();
            let mut counts: BTreeMap<Finding, usize> = BTreeMap::new();
            for f in &findings {
                *counts.entry(*f).or_default() += 1;
            }
            let most = counts.values().copied().max().unwrap_or_default();
            let finding = if counts.get(&findings[0]) == Some(&most) {
                findings[0]
            } else {
                counts
                    .iter()
                    .find(|(_, c)| **c == most)
                    .map_or(Finding::Inconclusive, |(f, _)| *f)
            };
            AdjustmentRow {
                preset: preset.clone(),
                configuration: configuration.clone(),
                measure: *measure,
                first: first.clone(),
                second: second.clone(),
                findings,
                finding,
                agreeing: most,
                stable: most >= STABLE_SEEDS.min(seeds.len()),
                comparison: per_seed[0][r].clone(),
                first_median: medians[r].0,
                second_median: medians[r].1,
            }
        })
        .collect())
}
