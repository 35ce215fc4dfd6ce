//! The paper's claims as contrasts between two methods, measured over several seeds.
//!
//! A contrast compares method A ("first") with method B, or with every other method of the
//! preset (`*`), on one configuration of a preset's result: the paired relative
//! differences of every non-degenerate level pooled ([`compare`]), optionally on the runs
//! of one pose-error tertile only. Every seed's contrasts form one family for Holm's
//! correction. A contrast's finding is that of the majority of seeds; it is stable when
//! at least [`STABLE_SEEDS`] of the [`REPORT_SEEDS`] agree.

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::comparison::{Comparison, Level, Verdict, compare, holm_adjust};
use super::{ExperimentResult, ExperimentSpec, Metric, Region, Series};

/// The seeds of the reproduction report; the first one is the presets' own.
pub const REPORT_SEEDS: [u64; 10] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10];

/// Seeds (of [`REPORT_SEEDS`]) that must agree for a finding to be stable.
pub const STABLE_SEEDS: usize = 9;

/// The median angle error of guessing an angle uniformly in [0, 180] degrees,
/// `180 (1 - 1/sqrt 2)`: an angle panel whose estimates do no better is degenerate.
pub const CHANCE_ANGLE_ERROR_DEG: f64 = 180.0 * (1.0 - std::f64::consts::FRAC_1_SQRT_2);

/// Every other method of the preset, as the second side of a contrast.
pub const EVERY_OTHER: &str = "*";

/// What a contrast found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Finding {
    /// A has the lower error ([`Verdict::FirstBetter`]; against `*`: against every method).
    FirstBetter,
    /// B has the lower error (against `*`: some method beats A).
    SecondBetter,
    /// Within the equivalence margin (against `*`: A better than or equivalent to each).
    Equivalent,
    Inconclusive,
    /// Every level's estimates are no better than chance (see [`degenerate_scale`]).
    Degenerate,
}

impl From<Verdict> for Finding {
    fn from(verdict: Verdict) -> Self {
        match verdict {
            Verdict::FirstBetter => Finding::FirstBetter,
            Verdict::SecondBetter => Finding::SecondBetter,
            Verdict::Equivalent => Finding::Equivalent,
            Verdict::Inconclusive => Finding::Inconclusive,
        }
    }
}

/// Which pose error the runs are binned by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseMeasure {
    /// The largest rotation error of the run's cameras.
    Rotation,
    /// The largest translation-direction error of the run's cameras.
    TranslationDirection,
}

/// The runs of one tertile (0: the third with the smallest pose error) of a pose measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct PoseTertile {
    pub by: PoseMeasure,
    pub index: usize,
}

/// Method `first` against `second` (a method id or [`EVERY_OTHER`]) on one
/// configuration of a preset.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Contrast {
    pub preset: String,
    pub configuration: String,
    pub first: String,
    pub second: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose_tertile: Option<PoseTertile>,
    /// Only the runs whose every `l2` point carries a proof of global optimality
    /// (`certified` or `exact`): a reconstruction's runs where L2 is the proven optimum.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub certified_l2_runs: bool,
}

/// One claim: what the paper says, the finding that would confirm it on every row, and
/// the contrasts that test it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Claim {
    pub id: String,
    /// The paper's words (or their gist) and where they are.
    pub statement: String,
    /// The findings that agree with the paper; empty for a question the paper does not
    /// answer (the pose-quality bins).
    pub expected: Vec<Finding>,
    pub rows: Vec<Contrast>,
}

/// A contrast measured over the seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RowOutcome {
    pub contrast: Contrast,
    /// One per seed, in [`REPORT_SEEDS`] order.
    pub findings: Vec<Finding>,
    /// The finding of most seeds (a tie goes to the first seed's).
    pub finding: Finding,
    /// Seeds whose finding is `finding`.
    pub agreeing: usize,
    /// `agreeing >= STABLE_SEEDS`.
    pub stable: bool,
    /// The first seed's comparisons (one per other method against `*`).
    pub comparisons: Vec<Comparison>,
    /// The first seed's finding when a trial where only one method failed counts as that
    /// method's loss.
    pub finding_failures_as_losses: Finding,
    /// The first seed's levels left out as degenerate.
    pub degenerate_levels: Vec<f64>,
}

/// A claim with every row measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClaimOutcome {
    pub claim: Claim,
    pub rows: Vec<RowOutcome>,
}

/// How a claim's rows came out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tally {
    /// Stable rows with an expected finding.
    pub agree: usize,
    /// Stable rows with the opposite finding (B better, or A beaten).
    pub contradict: usize,
    /// Stable rows otherwise (equivalent where A should be better, inconclusive,
    /// degenerate).
    pub neither: usize,
    pub unstable: usize,
}

impl ClaimOutcome {
    /// The rows by how their stable finding relates to the expected ones.
    pub fn tally(&self) -> Tally {
        let mut tally = Tally::default();
        for row in &self.rows {
            if !row.stable {
                tally.unstable += 1;
            } else if self.claim.expected.contains(&row.finding) {
                tally.agree += 1;
            } else if row.finding == Finding::SecondBetter {
                tally.contradict += 1;
            } else {
                tally.neither += 1;
            }
        }
        tally
    }
}

/// Results by (preset id, seed).
pub type Results = BTreeMap<(String, u64), ExperimentResult>;

/// The scale above which an error means the estimate carries no information: the radius
/// of the region the points are drawn in (a box: half its smallest side) for position and
/// distance errors, [`CHANCE_ANGLE_ERROR_DEG`] for angle errors; `None` for real scenes.
pub fn degenerate_scale(result: &ExperimentResult) -> Option<f64> {
    let radius = |region: &Region| match region {
        Region::Ball { radius, .. } => *radius,
        Region::Box { size, .. } => size.iter().copied().fold(f64::INFINITY, f64::min) / 2.0,
    };
    match &result.spec {
        ExperimentSpec::Sensitivity(s) => Some(match s.metric {
            Metric::Angle => CHANCE_ANGLE_ERROR_DEG,
            Metric::Position | Metric::Distance => radius(&s.points),
        }),
        ExperimentSpec::SyntheticReconstruction(s) => Some(radius(&s.points)),
        ExperimentSpec::RealReconstruction(_) => None,
    }
}

/// Measures every claim on `results`, which must hold every contrasted preset for every
/// seed of `seeds` (the first seed's comparisons are the ones reported).
///
/// # Errors
/// A contrast naming a missing result, configuration or method.
pub fn measure(
    claims: &[Claim],
    results: &Results,
    seeds: &[u64],
) -> Result<Vec<ClaimOutcome>, String> {
    let pairs: Vec<Contrast> = {
        let mut pairs = Vec::new();
        for claim in claims {
            for row in &claim.rows {
                pairs.extend(expand(row, results, seeds[0])?);
            }
        }
        pairs.sort();
        pairs.dedup();
        pairs
    };
    let per_seed: Vec<BTreeMap<Contrast, Measured>> = seeds
        .par_iter()
        .map(|&seed| measure_seed(&pairs, results, seed))
        .collect::<Result<_, _>>()?;
    claims
        .iter()
        .map(|claim| {
            let rows = claim
                .rows
                .iter()
                .map(|row| row_outcome(row, results, seeds, &per_seed))
                .collect::<Result<_, _>>()?;
            Ok(ClaimOutcome {
                claim: claim.clone(),
                rows,
            })
        })
        .collect()
}

/// One pairwise contrast of one seed: its comparison (Holm-adjusted over the seed's
/// family), or the levels that made it degenerate.
#[derive(Debug, Clone)]
struct Measured {
    comparison: Option<Comparison>,
    degenerate_levels: Vec<f64>,
}

/// The pairwise contrasts of a row: itself, or one per other method against `*`.
fn expand(row: &Contrast, results: &Results, seed: u64) -> Result<Vec<Contrast>, String> {
    if row.second != EVERY_OTHER {
        return Ok(vec![row.clone()]);
    }
    let result = lookup(results, &row.preset, seed)?;
    Ok(result
        .methods
        .iter()
        .filter(|m| **m != row.first)
        .map(|m| Contrast {
            second: m.clone(),
            ..row.clone()
        })
        .collect())
}

fn lookup<'a>(
    results: &'a Results,
    preset: &str,
    seed: u64,
) -> Result<&'a ExperimentResult, String> {
    results
        .get(&(preset.to_owned(), seed))
        .ok_or_else(|| format!("no result of preset {preset} with seed {seed}"))
}

fn measure_seed(
    pairs: &[Contrast],
    results: &Results,
    seed: u64,
) -> Result<BTreeMap<Contrast, Measured>, String> {
    let measured: Vec<Measured> = pairs
        .par_iter()
        .map(|pair| measure_pair(pair, lookup(results, &pair.preset, seed)?, seed))
        .collect::<Result<_, _>>()?;
    let mut family: Vec<Comparison> = measured
        .iter()
        .filter_map(|m| m.comparison.clone())
        .collect();
    holm_adjust(&mut family);
    let mut adjusted = family.into_iter();
    Ok(pairs
        .iter()
        .cloned()
        .zip(measured)
        .map(|(pair, mut m)| {
            if m.comparison.is_some() {
                m.comparison = adjusted.next();
            }
            (pair, m)
        })
        .collect())
}

/// The comparison of one pairwise contrast on one result.
fn measure_pair(pair: &Contrast, result: &ExperimentResult, seed: u64) -> Result<Measured, String> {
    let tertile = pair
        .pose_tertile
        .map(|t| tertile_mask(result, &pair.configuration, t));
    let certified = pair
        .certified_l2_runs
        .then(|| certified_l2_mask(result, &pair.configuration));
    let keep = match (tertile, certified) {
        (Some(t), Some(c)) => Some(t.iter().zip(&c).map(|(a, b)| *a && *b).collect()),
        (t, c) => t.or(c),
    };
    let paired = paired_levels(
        result,
        &pair.preset,
        &pair.configuration,
        (&pair.first, &pair.second),
        keep.as_deref(),
    )?;
    let comparison = (!paired.levels.is_empty()).then(|| {
        compare(
            &pair.first,
            &pair.second,
            &paired.borrowed(),
            bootstrap_seed(pair, seed),
        )
    });
    Ok(Measured {
        comparison,
        degenerate_levels: paired.degenerate_levels,
    })
}

/// The trial values of two methods level by level, as a contrast compares them.
#[derive(Debug, Clone, PartialEq)]
pub struct PairedLevels {
    /// Per kept level: the first method's values and the second's, trial by trial.
    pub levels: Vec<[Vec<Option<f64>>; 2]>,
    /// The levels left out because both methods' errors are past [`degenerate_scale`].
    pub degenerate_levels: Vec<f64>,
}

impl PairedLevels {
    /// The levels as [`compare`] takes them.
    pub fn borrowed(&self) -> Vec<Level<'_>> {
        self.levels
            .iter()
            .map(|[a, b]| (a.as_slice(), b.as_slice()))
            .collect()
    }
}

/// The levels of `first` and `second` in one configuration of `result`, a level left out
/// when the smaller of the two medians is past [`degenerate_scale`]; with `keep`, only the
/// trials it marks. `preset` names the result in errors.
///
/// # Errors
/// A method without series in the configuration, or lacking a level of the other.
pub fn paired_levels(
    result: &ExperimentResult,
    preset: &str,
    configuration: &str,
    (first, second): (&str, &str),
    keep: Option<&[bool]>,
) -> Result<PairedLevels, String> {
    let series = |method: &str| -> Result<Vec<&Series>, String> {
        let found: Vec<&Series> = result
            .series
            .iter()
            .filter(|s| s.configuration == configuration && s.method == method)
            .collect();
        if found.is_empty() {
            return Err(format!(
                "preset {preset} has no series of method {method} in configuration {configuration}"
            ));
        }
        Ok(found)
    };
    let (first_series, second_series) = (series(first)?, series(second)?);
    let scale = degenerate_scale(result);
    let mut degenerate_levels = Vec::new();
    let mut levels: Vec<[Vec<Option<f64>>; 2]> = Vec::new();
    for a in &first_series {
        let b = second_series
            .iter()
            .find(|b| b.level == a.level)
            .ok_or_else(|| format!("method {second} lacks level {}", a.level))?;
        let smaller_median = match (a.statistics.median, b.statistics.median) {
            (Some(x), Some(y)) => Some(x.min(y)),
            _ => None,
        };
        if let (Some(scale), Some(median)) = (scale, smaller_median)
            && median > scale
        {
            degenerate_levels.push(a.level);
            continue;
        }
        let masked = |values: &[Option<f64>]| -> Vec<Option<f64>> {
            match keep {
                None => values.to_vec(),
                Some(mask) => values
                    .iter()
                    .zip(mask)
                    .filter(|(_, k)| **k)
                    .map(|(v, _)| *v)
                    .collect(),
            }
        };
        levels.push([masked(&a.values), masked(&b.values)]);
    }
    Ok(PairedLevels {
        levels,
        degenerate_levels,
    })
}

/// Which runs of a reconstruction configuration fall in the tertile (runs without a pose
/// estimate fall in none).
fn tertile_mask(result: &ExperimentResult, configuration: &str, tertile: PoseTertile) -> Vec<bool> {
    let poses = pose_values(result, configuration, tertile.by);
    // Rank-based tertiles: the run of rank r (0-based, ties by run order) falls in
    // tertile floor(3 r / n).
    let mut order: Vec<usize> = (0..poses.len()).filter(|&i| poses[i].is_some()).collect();
    order.sort_by(|&i, &j| {
        poses[i]
            .unwrap_or_default()
            .total_cmp(&poses[j].unwrap_or_default())
    });
    let n = order.len();
    let mut mask = vec![false; poses.len()];
    for (rank, &i) in order.iter().enumerate() {
        mask[i] = 3 * rank / n.max(1) == tertile.index;
    }
    mask
}

/// The runs of a configuration (every subset's, in order, for [`super::ALL_SUBSETS`])
/// whose `l2` points are all `certified` or `exact`; a run without `l2` points (a failed
/// pipeline) is not kept.
fn certified_l2_mask(result: &ExperimentResult, configuration: &str) -> Vec<bool> {
    result
        .series
        .iter()
        .filter(|s| s.method == crate::triangulation::Method::L2.id())
        .filter(|s| {
            if configuration == super::ALL_SUBSETS {
                s.configuration != super::ALL_SUBSETS
            } else {
                s.configuration == configuration
            }
        })
        .flat_map(|s| &s.runs)
        .map(|run| {
            run.certified
                .is_some_and(|c| c.points > 0 && c.certified == c.points)
        })
        .collect()
}

/// Every run's pose error of one measure in a configuration (`None` without a pose).
fn pose_values(
    result: &ExperimentResult,
    configuration: &str,
    by: PoseMeasure,
) -> Vec<Option<f64>> {
    result
        .poses
        .iter()
        .filter(|p| configuration == super::ALL_SUBSETS || p.configuration == configuration)
        .map(|p| {
            p.pose_error.map(|e| match by {
                PoseMeasure::Rotation => e.rotation_error_deg,
                PoseMeasure::TranslationDirection => e.translation_direction_error_deg,
            })
        })
        .collect()
}

/// The smallest and largest pose error (degrees) of the runs in a tertile; `None` when
/// it holds no run.
pub fn tertile_range(
    result: &ExperimentResult,
    configuration: &str,
    tertile: PoseTertile,
) -> Option<(f64, f64)> {
    let values = pose_values(result, configuration, tertile.by);
    let inside = tertile_mask(result, configuration, tertile);
    values
        .iter()
        .zip(inside)
        .filter_map(|(v, keep)| v.filter(|_| keep))
        .fold(None, |range, v| match range {
            None => Some((v, v)),
            Some((low, high)) => Some((f64::min(low, v), f64::max(high, v))),
        })
}

/// A stable seed for a contrast's bootstrap: FNV-1a of its description and the seed.
/// A seed from the contrast's fields and the run's seed; the certified-runs filter adds
/// to the key only when set, so that a contrast without it keeps the key of its other
/// fields.
fn bootstrap_seed(pair: &Contrast, seed: u64) -> u64 {
    let Contrast {
        preset,
        configuration,
        first,
        second,
        pose_tertile,
        certified_l2_runs,
    } = pair;
    let filter = if *certified_l2_runs {
        " certified_l2_runs"
    } else {
        ""
    };
    let key = format!(
        "Contrast {{ preset: {preset:?}, configuration: {configuration:?}, first: {first:?}, \
         second: {second:?}, pose_tertile: {pose_tertile:?} }}{filter}/{seed}"
    );
    key.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn row_outcome(
    row: &Contrast,
    results: &Results,
    seeds: &[u64],
    per_seed: &[BTreeMap<Contrast, Measured>],
) -> Result<RowOutcome, String> {
    let pairs = expand(row, results, seeds[0])?;
    let finding_of = |measured: &BTreeMap<Contrast, Measured>, losses: bool| -> Finding {
        let verdicts: Vec<Option<Verdict>> = pairs
            .iter()
            .map(|p| {
                measured[p].comparison.as_ref().map(|c| {
                    if losses {
                        c.verdict_failures_as_losses
                    } else {
                        c.verdict
                    }
                })
            })
            .collect();
        combine(&verdicts)
    };
    let findings: Vec<Finding> = per_seed.iter().map(|m| finding_of(m, false)).collect();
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
            .map(|(f, _)| *f)
            .unwrap_or(Finding::Inconclusive)
    };
    let first = &per_seed[0];
    Ok(RowOutcome {
        contrast: row.clone(),
        agreeing: most,
        stable: most >= STABLE_SEEDS.min(seeds.len()),
        finding,
        finding_failures_as_losses: finding_of(first, true),
        comparisons: pairs
            .iter()
            .filter_map(|p| first[p].comparison.clone())
            .collect(),
        degenerate_levels: pairs
            .first()
            .map(|p| first[p].degenerate_levels.clone())
            .unwrap_or_default(),
        findings,
    })
}

/// The finding of a row from the verdicts of its pairwise contrasts (`None`: degenerate).
fn combine(verdicts: &[Option<Verdict>]) -> Finding {
    if verdicts.iter().all(Option::is_none) {
        return Finding::Degenerate;
    }
    let all = |ok: &[Verdict]| verdicts.iter().all(|v| v.is_some_and(|v| ok.contains(&v)));
    if all(&[Verdict::FirstBetter]) {
        Finding::FirstBetter
    } else if verdicts.contains(&Some(Verdict::SecondBetter)) {
        Finding::SecondBetter
    } else if verdicts.len() == 1 && verdicts[0] == Some(Verdict::Equivalent)
        || verdicts.len() > 1 && all(&[Verdict::FirstBetter, Verdict::Equivalent])
    {
        Finding::Equivalent
    } else {
        Finding::Inconclusive
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::{Certified, PoseError, RunPose, SensitivitySpec, Statistics};

    fn series(configuration: &str, level: f64, method: &str, values: Vec<Option<f64>>) -> Series {
        Series {
            configuration: configuration.into(),
            level,
            method: method.into(),
            statistics: Statistics::of(&values),
            values,
            runs: Vec::new(),
            told: None,
            certified: None,
        }
    }

    /// A sensitivity result of methods `a` and `b` (`b`'s errors 20 % above `a`'s) at two
    /// levels, the second of which has every error above the ball's radius.
    fn result() -> ExperimentResult {
        let a: Vec<Option<f64>> = (1..=30).map(|t| Some(0.01 * f64::from(t))).collect();
        let b: Vec<Option<f64>> = a.iter().map(|v| v.map(|x| 1.2 * x)).collect();
        let huge = |v: &[Option<f64>]| v.iter().map(|x| x.map(|x| x + 10.0)).collect();
        ExperimentResult {
            schema_version: 1,
            trilab_version: String::new(),
            kind: "sensitivity".into(),
            seed: 1,
            spec: ExperimentSpec::Sensitivity(SensitivitySpec::default()),
            metric: "position".into(),
            unit: "world units".into(),
            level_label: String::new(),
            configurations: vec!["conf1".into()],
            methods: vec!["a".into(), "b".into()],
            series: vec![
                series("conf1", 1.0, "a", a.clone()),
                series("conf1", 1.0, "b", b.clone()),
                series("conf1", 2.0, "a", huge(&a)),
                series("conf1", 2.0, "b", huge(&b)),
            ],
            poses: Vec::new(),
        }
    }

    fn contrast(second: &str) -> Contrast {
        Contrast {
            preset: "p".into(),
            configuration: "conf1".into(),
            first: "a".into(),
            second: second.into(),
            pose_tertile: None,
            certified_l2_runs: false,
        }
    }

    #[test]
    fn a_uniform_lead_is_a_stable_finding_and_degenerate_levels_are_left_out() {
        let seeds = [1, 2, 3];
        let results: Results = seeds
            .iter()
            .map(|&s| (("p".to_owned(), s), result()))
            .collect();
        let claim = Claim {
            id: "c".into(),
            statement: String::new(),
            expected: vec![Finding::FirstBetter],
            rows: vec![contrast("b"), contrast(EVERY_OTHER)],
        };
        let outcome = measure(&[claim], &results, &seeds).unwrap();
        let rows = &outcome[0].rows;
        for row in rows {
            assert_eq!(row.finding, Finding::FirstBetter);
            assert_eq!((row.agreeing, row.stable), (3, true));
            assert_eq!(row.degenerate_levels, vec![2.0]);
            // r = (1.2 - 1) / 1.1 on every trial of the kept level.
            let c = &row.comparisons[0];
            assert_eq!(c.pairing.shared, 30);
            assert!((c.median - 0.2 / 1.1).abs() < 1e-12);
        }
        assert_eq!(outcome[0].tally().agree, 2);
    }

    #[test]
    fn every_level_degenerate_gives_no_verdict() {
        let mut r = result();
        r.series.retain(|s| s.level == 2.0);
        let results: Results = [(("p".to_owned(), 1), r)].into_iter().collect();
        let claim = Claim {
            id: "c".into(),
            statement: String::new(),
            expected: vec![Finding::FirstBetter],
            rows: vec![contrast("b")],
        };
        let outcome = measure(&[claim], &results, &[1]).unwrap();
        assert_eq!(outcome[0].rows[0].finding, Finding::Degenerate);
        assert!(outcome[0].rows[0].comparisons.is_empty());
    }

    #[test]
    fn rows_combine_pairwise_verdicts_against_every_other_method() {
        use Verdict::*;
        assert_eq!(
            combine(&[Some(FirstBetter), Some(FirstBetter)]),
            Finding::FirstBetter
        );
        assert_eq!(
            combine(&[Some(FirstBetter), Some(Equivalent)]),
            Finding::Equivalent
        );
        assert_eq!(
            combine(&[Some(Equivalent), Some(SecondBetter)]),
            Finding::SecondBetter
        );
        assert_eq!(
            combine(&[Some(FirstBetter), Some(Inconclusive)]),
            Finding::Inconclusive
        );
        assert_eq!(combine(&[Some(Equivalent)]), Finding::Equivalent);
        assert_eq!(combine(&[None, None]), Finding::Degenerate);
    }

    #[test]
    fn tertiles_split_runs_by_rank_and_skip_runs_without_poses() {
        let mut r = result();
        let errors = [5.0, 1.0, 3.0, 2.0, 6.0, 4.0];
        r.poses = errors
            .iter()
            .map(|&e| Some(e))
            .chain([None])
            .enumerate()
            .map(|(run, e)| RunPose {
                configuration: "conf1".into(),
                run,
                pose_error: e.map(|e| PoseError {
                    rotation_error_deg: e,
                    translation_direction_error_deg: -e,
                }),
            })
            .collect();
        let mask = |by, index| tertile_mask(&r, "conf1", PoseTertile { by, index });
        let f = false;
        let t = true;
        assert_eq!(mask(PoseMeasure::Rotation, 0), vec![f, t, f, t, f, f, f]);
        assert_eq!(mask(PoseMeasure::Rotation, 2), vec![t, f, f, f, t, f, f]);
        assert_eq!(
            mask(PoseMeasure::TranslationDirection, 0),
            vec![t, f, f, f, t, f, f]
        );
    }

    /// The `l2` series of a synthetic reconstruction with one run per entry of `certified`
    /// (points, certified), `None` a failed run.
    fn with_l2_runs(certified: &[Option<(usize, usize)>]) -> ExperimentResult {
        let mut r = result();
        let values: Vec<Option<f64>> = certified.iter().map(|_| Some(1.0)).collect();
        let mut l2 = series("conf1", 1.0, "l2", values);
        l2.runs = certified
            .iter()
            .map(|c| crate::experiments::RunSummary {
                statistics: Statistics::of(&[Some(1.0)]),
                error: None,
                certified: c.map(|(points, certified)| Certified {
                    points,
                    certified,
                    fraction: None,
                }),
                adjustment: None,
            })
            .collect();
        r.series.push(l2);
        r
    }

    #[test]
    fn the_certified_mask_keeps_the_runs_whose_every_l2_point_is_certified() {
        let r = with_l2_runs(&[
            Some((20, 20)),
            Some((20, 19)),
            None,
            Some((0, 0)),
            Some((5, 5)),
        ]);
        assert_eq!(
            certified_l2_mask(&r, "conf1"),
            vec![true, false, false, false, true]
        );
        assert!(certified_l2_mask(&r, "conf2").is_empty());
        // Combined with a paired contrast: only the kept trials are compared.
        let mut r = with_l2_runs(&[Some((3, 3)); 30]);
        for (run, c) in r.series[4].runs.iter_mut().enumerate() {
            if run % 3 == 0 {
                c.certified = Some(Certified {
                    points: 3,
                    certified: 2,
                    fraction: None,
                });
            }
        }
        let results: Results = [(("p".to_owned(), 1), r)].into_iter().collect();
        let row = Contrast {
            certified_l2_runs: true,
            ..contrast("b")
        };
        let claim = Claim {
            id: "c".into(),
            statement: String::new(),
            expected: vec![Finding::FirstBetter],
            rows: vec![row],
        };
        let outcome = measure(&[claim], &results, &[1]).unwrap();
        assert_eq!(outcome[0].rows[0].comparisons[0].pairing.shared, 20);
    }

    #[test]
    fn the_bootstrap_key_of_a_contrast_lists_its_fields_and_the_filter_only_when_set() {
        let fnv = |key: &str| {
            key.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
                (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
            })
        };
        let plain = Contrast {
            pose_tertile: Some(PoseTertile {
                by: PoseMeasure::Rotation,
                index: 2,
            }),
            ..contrast("b")
        };
        assert_eq!(
            bootstrap_seed(&plain, 7),
            fnv(
                "Contrast { preset: \"p\", configuration: \"conf1\", first: \"a\", second: \
                 \"b\", pose_tertile: Some(PoseTertile { by: Rotation, index: 2 }) }/7"
            )
        );
        let certified = Contrast {
            certified_l2_runs: true,
            ..plain.clone()
        };
        assert_ne!(bootstrap_seed(&certified, 7), bootstrap_seed(&plain, 7));
    }
}
