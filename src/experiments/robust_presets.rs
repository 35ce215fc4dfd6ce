//! Variants of figs 8, 11, 13 and 14 whose poses come from MSAC with local optimisation
//! instead of the paper's fit to all correspondences: the same runs with better poses,
//! to tell a triangulation method's advantage from a pose failure.

use super::preset::Preset;
use super::{ExperimentSpec, RealReconstructionSpec, ReconstructionSpec, Rig};
use crate::sfm::{EstimationOptions, RansacOptions, ReconstructionOptions};

/// Suffix of the variants' ids.
pub const MSAC_SUFFIX: &str = "msac";

/// The pipeline settings of the variants: MSAC (Sampson error, 2 px threshold, 0.999
/// confidence, local optimisation), everything else the paper's.
pub fn msac_options() -> ReconstructionOptions {
    ReconstructionOptions {
        estimation: EstimationOptions {
            ransac: Some(RansacOptions::default()),
            ..EstimationOptions::default()
        },
        ..ReconstructionOptions::default()
    }
}

/// The MSAC variants of the summary presets, in figure order.
pub(super) fn msac_presets() -> Vec<Preset> {
    let synthetic = |figure: u32, name: &str, rig: Rig| Preset {
        id: format!("fig{figure}-{name}-summary-{MSAC_SUFFIX}"),
        figure,
        paper: false,
        caption: format!(
            "Variant of fig. {figure}: the same 100 runs of 20 points, the poses estimated by \
             MSAC with local optimisation (Sampson error, 2 px threshold) instead of the \
             five-point fit to all correspondences."
        ),
        figure_name: "summary".into(),
        spec: ExperimentSpec::SyntheticReconstruction(ReconstructionSpec {
            rig,
            options: msac_options(),
            ..ReconstructionSpec::default()
        })
        .with_defaults(),
    };
    let real = |figure: u32, views: usize, name: &str| Preset {
        id: format!("fig{figure}-fountain-{name}-view-summary-{MSAC_SUFFIX}"),
        figure,
        paper: false,
        caption: format!(
            "Variant of fig. {figure}: the same runs of 20 correspondences of every {views}-view \
             subset of Fountain-P11, the poses estimated by MSAC with local optimisation \
             (Sampson error, 2 px threshold) instead of the five-point fit to all \
             correspondences."
        ),
        figure_name: "real_summary".into(),
        spec: ExperimentSpec::RealReconstruction(RealReconstructionSpec {
            views_per_subset: views,
            options: msac_options(),
            ..RealReconstructionSpec::default()
        })
        .with_defaults(),
    };
    vec![
        synthetic(8, "two-camera", Rig::TwoCamera),
        synthetic(11, "three-camera", Rig::ThreeCamera),
        real(13, 2, "two"),
        real(14, 3, "three"),
    ]
}
