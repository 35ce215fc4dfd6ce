//! One preset per paper figure (and extra noise-source variants), with stable ids.

use crate::datasets::{CASTLE_P19_ID, HERZ_JESUS_P8_ID, HERZ_JESUS_P8_VIEWS, all_subsets};

use super::adjusted_presets::adjusted_presets;
use super::preset::Preset;
use super::robust_presets::msac_presets;
use super::{
    ExperimentSpec, Metric, NoiseSpec, RealReconstructionSpec, ReconstructionSpec, Rig,
    SensitivitySpec, UncertaintyPose,
};

/// Pixel noise per level of the pixel-only variants: 0.5 px, the image-plane size of the
/// paper's 0.1 degree rotation step at f = 300 px (0.1 deg x pi / 180 x 300 = 0.52 px).
pub const PIXEL_ONLY_SIGMA_PX: f64 = 0.5;

/// Every preset, in figure order.
pub fn presets() -> Vec<Preset> {
    let mut all = Vec::new();
    for (figure, metric, equation) in [
        (3, Metric::Position, "err_t"),
        (4, Metric::Distance, "err_d"),
        (5, Metric::Angle, "err_a"),
    ] {
        let base = format!("fig{figure}-{}", metric.id());
        let sensitivity = |noise: NoiseSpec| {
            ExperimentSpec::Sensitivity(SensitivitySpec {
                metric,
                noise,
                ..SensitivitySpec::default()
            })
            .with_defaults()
        };
        let configurations = if figure == 3 {
            "configurations"
        } else {
            "Configurations"
        };
        all.push(Preset {
            id: base.clone(),
            figure,
            paper: true,
            caption: format!(
                "The {} error ({equation}) sensitivity of different methods in - from top to \
                 bottom - {configurations} 1, 2, 3.",
                metric.id()
            ),
            figure_name: "sensitivity".into(),
            spec: sensitivity(NoiseSpec::PAPER),
        });
        let variants = [
            (
                "centre-only",
                "camera-centre noise only (sigma_c = 0.01 L, no rotation or pixel noise)",
                NoiseSpec {
                    rotation_sigma_deg: 0.0,
                    ..NoiseSpec::PAPER
                },
            ),
            (
                "rotation-only",
                "camera-rotation noise only (sigma_r = 0.1 L degrees, no centre or pixel noise)",
                NoiseSpec {
                    position_sigma: 0.0,
                    ..NoiseSpec::PAPER
                },
            ),
            (
                "pixel-only",
                "pixel noise only, exact cameras (sigma_px = 0.5 L pixels)",
                NoiseSpec {
                    position_sigma: 0.0,
                    rotation_sigma_deg: 0.0,
                    pixel_sigma_px: PIXEL_ONLY_SIGMA_PX,
                },
            ),
        ];
        for (suffix, what, noise) in variants {
            all.push(Preset {
                id: format!("{base}-{suffix}"),
                figure,
                paper: false,
                caption: format!(
                    "Variant of fig. {figure}: the {} error sensitivity of different methods \
                     under {what}, configurations 1, 2, 3 from top to bottom.",
                    metric.id()
                ),
                figure_name: "sensitivity".into(),
                spec: sensitivity(noise),
            });
        }
    }
    all.extend(uncertainty_presets());
    all.extend(reconstruction_presets());
    all.extend(calibrated_reconstruction_presets());
    all.extend(real_presets());
    all.extend(other_scene_presets());
    all.extend(msac_presets());
    let adjusted = adjusted_presets(&all);
    all.extend(adjusted);
    all
}

/// Figures 12 to 14: Fountain-P11, every pair (36 x 10 runs) and every triple (84 x 10).
/// trilab uses SIFT where the paper used SURF (patented; none of trilab's libraries has it).
fn real_presets() -> Vec<Preset> {
    let spec = |views_per_subset| {
        ExperimentSpec::RealReconstruction(RealReconstructionSpec {
            views_per_subset,
            ..RealReconstructionSpec::default()
        })
        .with_defaults()
    };
    vec![
        Preset {
            id: "fig12-fountain-pairs".into(),
            figure: 12,
            paper: true,
            caption: "The mean triangulation error of different methods for each selected pairs \
                of cameras in all 2-combination of cameras in Fountain-P11 dataset. The results \
                are for 10 runs of the triangulation procedure, and in each run 20 random \
                corresponding points using SURF features are used (trilab: SIFT)."
                .into(),
            figure_name: "real_subsets".into(),
            spec: spec(2),
        },
        Preset {
            id: "fig13-fountain-two-view-summary".into(),
            figure: 13,
            paper: true,
            caption: "The mean, standard deviation, median, minimum, and maximum of mean 3D \
                triangulation error of all 2-view experiments on Fountain-P11 dataset."
                .into(),
            figure_name: "real_summary".into(),
            spec: spec(2),
        },
        Preset {
            id: "fig14-fountain-three-view-summary".into(),
            figure: 14,
            paper: true,
            caption: "The mean, standard deviation, median, minimum, and maximum of mean 3D \
                triangulation error of all 3-view experiments on Fountain-P11 dataset."
                .into(),
            figure_name: "real_summary".into(),
            spec: spec(3),
        },
    ]
}

/// The views of castle-P19 its presets use, as indices into the bundled dataset (views 0000
/// to 0018): 0001 to 0010, the longest run of consecutive views in which every pair and
/// every triple shares at least 20 tracks (the correspondences a run draws); the first such
/// run on a tie. The cameras stand around a courtyard looking across it, so views far apart
/// on the loop see opposite walls and share no track (tests/datasets.rs checks the rule).
const CASTLE_P19_PRESET_VIEWS: [usize; 10] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10];

/// Extra figs 13 and 14 on the other bundled scenes of Strecha et al.'s benchmark, with the
/// protocol of the Fountain-P11 presets: every pair (fig 13) or triple (fig 14) of the
/// chosen views, 10 runs of 20 correspondences each.
fn other_scene_presets() -> Vec<Preset> {
    let herz_jesus: Vec<usize> = (0..HERZ_JESUS_P8_VIEWS.len()).collect();
    let scenes = [
        (
            HERZ_JESUS_P8_ID,
            "herz-jesus",
            "Herz-Jesus-P8",
            herz_jesus,
            "all 8 views (0000 to 0007)".to_owned(),
        ),
        (
            CASTLE_P19_ID,
            "castle",
            "castle-P19",
            CASTLE_P19_PRESET_VIEWS.to_vec(),
            "views 0001 to 0010 (the longest run of consecutive views whose every pair and \
             triple shares at least 20 tracks)"
                .to_owned(),
        ),
    ];
    let mut all = Vec::new();
    for (dataset, short, name, views, chosen) in scenes {
        for (figure, views_per_subset, kind, subsets) in [
            (13, 2, "two-view", "pairs"),
            (14, 3, "three-view", "triples"),
        ] {
            let subsets_of_views: Vec<Vec<usize>> = all_subsets(views.len(), views_per_subset)
                .into_iter()
                .map(|subset| subset.into_iter().map(|i| views[i]).collect())
                .collect();
            all.push(Preset {
                id: format!("fig{figure}-{short}-{kind}-summary"),
                figure,
                paper: false,
                caption: format!(
                    "Variant of fig. {figure} on {name} (Strecha et al. 2008): the mean, standard \
                     deviation, median, minimum, and maximum of mean 3D triangulation error of \
                     all {views_per_subset}-view experiments, every one of the {} {subsets} of \
                     {chosen}, 10 runs of 20 random corresponding points each (SIFT).",
                    subsets_of_views.len()
                ),
                figure_name: "real_summary".into(),
                spec: ExperimentSpec::RealReconstruction(RealReconstructionSpec {
                    dataset: dataset.into(),
                    views_per_subset,
                    subsets: subsets_of_views,
                    ..RealReconstructionSpec::default()
                })
                .with_defaults(),
            });
        }
    }
    all
}

/// Figs 6 to 11: the two- and three-camera reconstructions (one spec per rig, drawn as
/// the scene, the first runs and the summary).
fn reconstruction_presets() -> Vec<Preset> {
    let runs_caption = |scene: u32| {
        format!(
            "The mean and standard deviation of 3D triangulation errors for different methods \
             in the first ten random runs on the synthetic dataset. The errors are computed for \
             random 20 points selected in a region. The cameras and the region containing the \
             points are shown in Fig. {scene}."
        )
    };
    let summary_caption = |scene: u32| {
        format!(
            "The mean, standard deviation, median, minimum, and maximum of 100 mean 3D \
             triangulation error for different methods. The errors are computed for random 20 \
             points selected in a region. The cameras and the region containing the points are \
             shown in Fig. {scene}."
        )
    };
    let rigs = [
        (
            6,
            "two-camera",
            Rig::TwoCamera,
            "The configuration of the cameras and the box, and the images of the box on the \
             cameras. The cameras are placed at c1 = [-7, 3, 0]^T, c2 = [-10, -3, 1]^T. Both \
             cameras looking at the origin. The dimensions of the box are 3 x 8 x 6 and, it is \
             centered at the origin.",
        ),
        (
            9,
            "three-camera",
            Rig::ThreeCamera,
            "The configuration of the box and cameras c1 and c2 are the same as Fig. 6, and the \
             third camera is placed at c3 = [-8, 0, -2]^T.",
        ),
    ];
    let mut all = Vec::new();
    for (scene, name, rig, scene_caption) in rigs {
        let spec = ExperimentSpec::SyntheticReconstruction(ReconstructionSpec {
            rig,
            ..ReconstructionSpec::default()
        })
        .with_defaults();
        for (figure, kind, caption) in [
            (scene, "scene", scene_caption.to_owned()),
            (scene + 1, "runs", runs_caption(scene)),
            (scene + 2, "summary", summary_caption(scene)),
        ] {
            all.push(Preset {
                id: format!("fig{figure}-{name}-{kind}"),
                figure,
                paper: true,
                caption,
                figure_name: kind.to_owned(),
                spec: spec.clone(),
            });
        }
    }
    all
}

/// Extra figs 8 and 11 variants for the `uncertainty` method: the same runs,
/// the method told the pixel noise and the pipeline's pose noise calibrated on a pilot
/// ([`UncertaintyPose::Calibrated`]), against mid-point and L2. (The paper's presets run it
/// too, told exact poses, since the pipeline gives no pose covariance.)
fn calibrated_reconstruction_presets() -> Vec<Preset> {
    [
        (8, "two-camera", Rig::TwoCamera),
        (11, "three-camera", Rig::ThreeCamera),
    ]
    .into_iter()
    .map(|(figure, name, rig)| Preset {
        id: format!("fig{figure}-{name}-summary-uncertainty-calibrated"),
        figure,
        paper: false,
        caption: format!(
            "Variant of fig. {figure} for the uncertainty method: the mean, standard \
                 deviation, median, minimum and maximum of 100 mean 3D triangulation errors of \
                 mid-point, L2 and the uncertainty method, the latter told the 1 px pixel noise \
                 and, per camera, isotropic pose sigmas equal to the pipeline's root mean square \
                 pose error per axis (in the estimate's gauge, camera 0 exact) measured on a \
                 pilot of 100 reconstructions drawn on a separate random stream."
        ),
        figure_name: "summary".into(),
        spec: ExperimentSpec::SyntheticReconstruction(ReconstructionSpec {
            rig,
            methods: vec!["midpoint".into(), "l2".into(), "uncertainty".into()],
            uncertainty_pose: UncertaintyPose::Calibrated,
            ..ReconstructionSpec::default()
        })
        .with_defaults(),
    })
    .collect()
}

/// Extra fig. 3 variants for the `uncertainty` method: the ratio of position to
/// rotation noise varied, and the method told a wrong model (one sigma off by 2 or 5; a
/// common factor on both would only rescale its cost and leave the estimate unchanged).
/// Every method runs as usual; only the `uncertainty` series depends on `uncertainty_noise`.
fn uncertainty_presets() -> Vec<Preset> {
    let paper = NoiseSpec::PAPER;
    let scaled = |position: f64, rotation: f64| NoiseSpec {
        position_sigma: paper.position_sigma * position,
        rotation_sigma_deg: paper.rotation_sigma_deg * rotation,
        ..paper
    };
    let mut cases = vec![
        (
            "ratio-4".to_owned(),
            "position noise 4 times the paper's ratio to rotation noise (sigma_c = 0.02 L, \
             sigma_r = 0.05 L degrees), the uncertainty method told the true model"
                .to_owned(),
            scaled(2.0, 0.5),
            scaled(2.0, 0.5),
        ),
        (
            "ratio-0.25".to_owned(),
            "position noise a quarter of the paper's ratio to rotation noise (sigma_c = \
             0.005 L, sigma_r = 0.2 L degrees), the uncertainty method told the true model"
                .to_owned(),
            scaled(0.5, 2.0),
            scaled(0.5, 2.0),
        ),
    ];
    for k in [2.0, 5.0] {
        cases.push((
            format!("told-position-x{k}"),
            format!(
                "the paper's noise, the uncertainty method told a position sigma {k} times too \
                 large (rotation sigma right)"
            ),
            paper,
            scaled(k, 1.0),
        ));
        cases.push((
            format!("told-rotation-x{k}"),
            format!(
                "the paper's noise, the uncertainty method told a rotation sigma {k} times too \
                 large (position sigma right)"
            ),
            paper,
            scaled(1.0, k),
        ));
    }
    cases
        .into_iter()
        .map(|(suffix, what, noise, told)| Preset {
            id: format!("fig3-position-uncertainty-{suffix}"),
            figure: 3,
            paper: false,
            caption: format!(
                "Variant of fig. 3 for the uncertainty method: the position error sensitivity \
                 of different methods with {what}, configurations 1, 2, 3 from top to bottom."
            ),
            figure_name: "sensitivity".into(),
            spec: ExperimentSpec::Sensitivity(SensitivitySpec {
                metric: Metric::Position,
                noise,
                uncertainty_noise: Some(told),
                ..SensitivitySpec::default()
            })
            .with_defaults(),
        })
        .collect()
}

/// The preset with this id.
pub fn preset(id: &str) -> Option<Preset> {
    presets().into_iter().find(|p| p.id == id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preset_ids_are_unique_and_specs_valid() {
        let all = presets();
        for (i, p) in all.iter().enumerate() {
            assert!(all[i + 1..].iter().all(|q| q.id != p.id), "{}", p.id);
            assert_eq!(p.spec.validate(), Ok(()), "{}", p.id);
            assert_eq!(
                p.spec,
                p.spec.with_defaults(),
                "{} has its defaults filled",
                p.id
            );
        }
        for id in [
            "fig3-position",
            "fig4-distance",
            "fig5-angle",
            "fig3-position-pixel-only",
            "fig3-position-uncertainty-told-rotation-x5",
            "fig11-three-camera-summary-uncertainty-calibrated",
            "fig12-fountain-pairs",
            "fig13-fountain-two-view-summary",
            "fig14-fountain-three-view-summary",
            "fig8-two-camera-summary-ba",
            "fig14-castle-three-view-summary-ba",
        ] {
            assert!(preset(id).is_some(), "{id}");
        }
        assert!(preset("fig99").is_none());
    }
}
