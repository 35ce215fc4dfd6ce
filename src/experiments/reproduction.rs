//! The measured reproduction: every preset run with every report seed, the paper's claims
//! measured on those runs, the three-view L2 multi-start measurement and mid-point against
//! certified L2.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::claims::{ClaimOutcome, Results, measure};
use super::{
    AdjustmentRow, ExperimentError, ExperimentSpec, L2Optimality, NoProgress, Preset,
    SpecOverrides, adjustment_claims, adjustment_convergence, certified_l2_claims, is_adjusted,
    l2_optimality, paper_claims, run,
};

/// What the reproduction report states, as data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reproduction {
    /// The seeds every preset ran with; the figures are the first seed's.
    pub seeds: Vec<u64>,
    pub claims: Vec<ClaimOutcome>,
    /// Per preset of three or more views and seed: L2's local minimum against the
    /// multi-start one.
    pub l2_optimality: Vec<L2OptimalityRow>,
    /// Mid-point against L2 on the three-view runs whose every L2 point is certified
    /// ([`certified_l2_claims`]), a family of its own.
    #[serde(default)]
    pub certified_l2: Vec<ClaimOutcome>,
    /// The error contrasts of the bundle adjustment variants ([`adjustment_claims`]), a
    /// family of their own.
    #[serde(default)]
    pub after_bundle_adjustment: Vec<ClaimOutcome>,
    /// The bundle adjustment started from mid-point's points against L2's, on the final
    /// cost and the iterations ([`adjustment_convergence`]).
    #[serde(default)]
    pub adjustment_convergence: Vec<AdjustmentRow>,
}

/// The multi-start measurement of one preset, every seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct L2OptimalityRow {
    pub preset: String,
    pub seeds: Vec<L2Optimality>,
}

/// Runs every preset with every seed (presets of one spec share its runs).
///
/// # Errors
/// The first failing run.
pub fn run_presets(presets: &[Preset], seeds: &[u64]) -> Result<Results, ExperimentError> {
    let mut by_spec: BTreeMap<(String, u64), super::ExperimentResult> = BTreeMap::new();
    let mut results = Results::new();
    for preset in presets {
        for &seed in seeds {
            let spec = seeded(&preset.spec, seed)?;
            let key = (serde_json::to_string(&spec).unwrap_or_default(), seed);
            if !by_spec.contains_key(&key) {
                by_spec.insert(key.clone(), run(&spec, &NoProgress)?);
            }
            results.insert((preset.id.clone(), seed), by_spec[&key].clone());
        }
    }
    Ok(results)
}

fn seeded(spec: &ExperimentSpec, seed: u64) -> Result<ExperimentSpec, ExperimentError> {
    Ok(spec.with_overrides(&SpecOverrides {
        seed: Some(seed),
        ..SpecOverrides::default()
    })?)
}

/// Measures the paper's claims on `results` (of [`run_presets`] with the same presets and
/// seeds), the L2 multi-start on every reconstruction summary of three or more views, and
/// mid-point against L2 on those summaries' runs where L2 is certified.
///
/// # Errors
/// A claim naming a preset or method `results` lacks; a failing multi-start run.
pub fn reproduce(
    presets: &[Preset],
    seeds: &[u64],
    results: &Results,
) -> Result<Reproduction, ExperimentError> {
    let claims =
        measure(&paper_claims(presets), results, seeds).map_err(ExperimentError::Assembly)?;
    let certified_l2 = measure(&certified_l2_claims(presets), results, seeds)
        .map_err(ExperimentError::Assembly)?;
    let after_bundle_adjustment =
        measure(&adjustment_claims(presets), results, seeds).map_err(ExperimentError::Assembly)?;
    let convergence =
        adjustment_convergence(presets, results, seeds).map_err(ExperimentError::Assembly)?;
    let mut l2 = Vec::new();
    for preset in presets {
        let views = match &preset.spec {
            ExperimentSpec::SyntheticReconstruction(s) => s.rig.cameras()?.len(),
            ExperimentSpec::RealReconstruction(s) => s.views_per_subset,
            ExperimentSpec::Sensitivity(_) => 0,
        };
        let summary = preset.figure_name == "summary" || preset.figure_name == "real_summary";
        if views < 3 || !summary || preset.id.contains("uncertainty") || is_adjusted(preset) {
            continue;
        }
        let per_seed = seeds
            .iter()
            .map(|&seed| l2_optimality(&seeded(&preset.spec, seed)?))
            .collect::<Result<_, _>>()?;
        l2.push(L2OptimalityRow {
            preset: preset.id.clone(),
            seeds: per_seed,
        });
    }
    Ok(Reproduction {
        seeds: seeds.to_vec(),
        claims,
        l2_optimality: l2,
        certified_l2,
        after_bundle_adjustment,
        adjustment_convergence: convergence,
    })
}
