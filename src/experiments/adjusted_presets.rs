//! Variants of figs 8, 11, 13 and 14 (and of the other real scenes' figs 13 and 14) with
//! bundle adjustment: the same runs, the estimated cameras and each method's points then
//! refined together, so that every method is also measured as a starting point.

use super::ExperimentSpec;
use super::preset::Preset;
use crate::sfm::AdjustmentSettings;

/// Suffix of the variants' ids.
pub const ADJUSTED_PRESET_SUFFIX: &str = "ba";

/// The presets the variants repeat with bundle adjustment: the paper's reconstruction
/// summaries and those of the other real scenes.
pub const ADJUSTED_BASES: [&str; 8] = [
    "fig8-two-camera-summary",
    "fig11-three-camera-summary",
    "fig13-fountain-two-view-summary",
    "fig14-fountain-three-view-summary",
    "fig13-herz-jesus-two-view-summary",
    "fig14-herz-jesus-three-view-summary",
    "fig13-castle-two-view-summary",
    "fig14-castle-three-view-summary",
];

/// The variants' adjustment: plain least squares (no robust loss), intrinsics fixed, at
/// most 100 iterations.
pub fn adjustment_settings() -> AdjustmentSettings {
    AdjustmentSettings::default()
}

/// Whether a preset bundle-adjusts (one of these variants).
pub fn is_adjusted(preset: &Preset) -> bool {
    match &preset.spec {
        ExperimentSpec::SyntheticReconstruction(s) => s.options.bundle_adjustment.is_some(),
        ExperimentSpec::RealReconstruction(s) => s.options.bundle_adjustment.is_some(),
        ExperimentSpec::Sensitivity(_) => false,
    }
}

/// The bundle adjustment variant of each preset of `bases` named in [`ADJUSTED_BASES`],
/// in their order: the same spec (so the same runs, before adjustment, as the base's) with
/// the adjustment on.
pub(super) fn adjusted_presets(bases: &[Preset]) -> Vec<Preset> {
    ADJUSTED_BASES
        .iter()
        .filter_map(|id| bases.iter().find(|p| p.id == *id))
        .filter_map(|base| {
            let mut spec = base.spec.clone();
            match &mut spec {
                ExperimentSpec::SyntheticReconstruction(s) => {
                    s.options.bundle_adjustment = Some(adjustment_settings());
                }
                ExperimentSpec::RealReconstruction(s) => {
                    s.options.bundle_adjustment = Some(adjustment_settings());
                }
                ExperimentSpec::Sensitivity(_) => return None,
            }
            Some(Preset {
                id: format!("{}-{ADJUSTED_PRESET_SUFFIX}", base.id),
                figure: base.figure,
                paper: false,
                caption: format!(
                    "Variant of fig. {} with bundle adjustment: the runs of preset {}, then the \
                     estimated cameras and each method's points refined together (least \
                     squares on the reprojection errors; camera 0's pose, the distance between \
                     the centres of cameras 0 and 1 and the intrinsics fixed; at most 100 \
                     iterations). Each method is shown before and after (`+ba`) the adjustment \
                     started from its points.",
                    base.figure, base.id
                ),
                figure_name: base.figure_name.clone(),
                spec,
            })
        })
        .collect()
}
