//! The claims of Nasiri, Hosseini and Moradi, "Optimal Triangulation Method is Not Really
//! Optimal", as the contrasts of [`super::claims`] that test them, over trilab's presets.

use super::claims::{Claim, Contrast, EVERY_OTHER, Finding, PoseMeasure, PoseTertile};
use super::{ALL_SUBSETS, ExperimentSpec, Preset, is_adjusted};

/// The sensitivity presets of figs 3 to 5 and their configurations.
const SENSITIVITY: [&str; 3] = ["fig3-position", "fig4-distance", "fig5-angle"];
const CONFIGURATIONS: [&str; 3] = ["conf1", "conf2", "conf3"];

pub(super) fn contrast(preset: &str, configuration: &str, first: &str, second: &str) -> Contrast {
    Contrast {
        preset: preset.to_owned(),
        configuration: configuration.to_owned(),
        first: first.to_owned(),
        second: second.to_owned(),
        pose_tertile: None,
        certified_l2_runs: false,
    }
}

/// The configuration a reconstruction preset's claims are measured on: the rig, or every
/// run of every subset of a real scene.
pub(super) fn reconstruction_configuration(preset: &Preset) -> Option<String> {
    match &preset.spec {
        ExperimentSpec::SyntheticReconstruction(s) => Some(s.rig.name()),
        ExperimentSpec::RealReconstruction(_) => Some(ALL_SUBSETS.to_owned()),
        ExperimentSpec::Sensitivity(_) => None,
    }
}

/// The summary presets of full reconstructions (figs 8, 11, 13, 14, other real scenes, the
/// MSAC variants; not the bundle adjustment variants, whose runs before adjustment are
/// those of their bases), with their configuration.
fn summaries(presets: &[Preset]) -> Vec<(String, String)> {
    presets
        .iter()
        .filter(|p| p.figure_name == "summary" || p.figure_name == "real_summary")
        .filter(|p| !p.id.contains("uncertainty") && !is_adjusted(p))
        .filter_map(|p| Some((p.id.clone(), reconstruction_configuration(p)?)))
        .collect()
}

/// The paper's claims, each with the contrasts that test it on `presets`.
pub fn paper_claims(presets: &[Preset]) -> Vec<Claim> {
    let panels = || {
        SENSITIVITY
            .iter()
            .flat_map(|p| CONFIGURATIONS.iter().map(move |c| (*p, *c)))
    };
    let summaries = summaries(presets);
    let paper_summaries: Vec<&(String, String)> = summaries
        .iter()
        .filter(|(id, _)| presets.iter().any(|p| p.id == *id && p.paper))
        .collect();
    let mut claims = vec![
        Claim {
            id: "pose-noise-midpoint-beats-l2".into(),
            statement: "With noise on the camera poses, mid-point has lower errors than the \
                        L2 (\"optimal\") method (figs 3-5, section 5.1)."
                .into(),
            expected: vec![Finding::FirstBetter],
            rows: panels()
                .map(|(p, c)| contrast(p, c, "midpoint", "l2"))
                .collect(),
        },
        Claim {
            id: "pose-noise-midpoint-and-irmp-best".into(),
            statement: "\"The mid-point method and its variant are the best performing methods \
                        when there is uncertainty in the cameras parameters\" (figs 3-5): each \
                        is better than or equivalent to every other method."
                .into(),
            expected: vec![Finding::FirstBetter, Finding::Equivalent],
            rows: panels()
                .flat_map(|(p, c)| {
                    [
                        contrast(p, c, "midpoint", EVERY_OTHER),
                        contrast(p, c, "irmp", EVERY_OTHER),
                    ]
                })
                .collect(),
        },
        Claim {
            id: "sfm-midpoint-lowest-mean".into(),
            statement: "In full reconstructions \"the mid-point method outperforms the other \
                        methods and has less mean 3D reconstruction error in all the \
                        experiments\" (figs 8, 11, 13, 14)."
                .into(),
            expected: vec![Finding::FirstBetter],
            rows: paper_summaries
                .iter()
                .flat_map(|(p, c)| {
                    [
                        contrast(p, c, "midpoint", "l2"),
                        contrast(p, c, "midpoint", EVERY_OTHER),
                    ]
                })
                .collect(),
        },
        Claim {
            id: "sfm-midpoint-should-be-used".into(),
            statement: "\"The mid-point method should be used in structure-from-motion \
                        applications\" (abstract): mid-point against L2 in every \
                        reconstruction trilab runs, robust (MSAC) poses and the other real \
                        scenes included."
                .into(),
            expected: vec![Finding::FirstBetter],
            rows: summaries
                .iter()
                .filter(|s| !paper_summaries.contains(s))
                .map(|(p, c)| contrast(p, c, "midpoint", "l2"))
                .collect(),
        },
        Claim {
            id: "control-l2-optimal-exact-poses".into(),
            statement: "Control (Hartley & Sturm 1997, the paper's premise): with exact \
                        cameras and pixel noise only, L2 is at least as good as mid-point."
                .into(),
            expected: vec![Finding::FirstBetter, Finding::Equivalent],
            rows: CONFIGURATIONS
                .iter()
                .map(|c| contrast("fig3-position-pixel-only", c, "l2", "midpoint"))
                .collect(),
        },
    ];
    let mut bins = Vec::new();
    for (p, c) in &summaries {
        for by in [PoseMeasure::TranslationDirection, PoseMeasure::Rotation] {
            for index in 0..3 {
                bins.push(Contrast {
                    pose_tertile: Some(PoseTertile { by, index }),
                    ..contrast(p, c, "midpoint", "l2")
                });
            }
        }
    }
    claims.push(Claim {
        id: "pose-quality-bins".into(),
        statement: "Does mid-point's advantage over L2 exist only where the estimated pose \
                    failed? The runs of each reconstruction binned in tertiles of their \
                    largest rotation and translation-direction errors (the paper does not \
                    ask)."
            .into(),
        expected: Vec::new(),
        rows: bins,
    });
    claims.push(Claim {
        id: "noise-source".into(),
        statement: "Which noise makes mid-point win: fig 3 with camera-centre noise only and \
                    with rotation noise only (beyond the paper)."
            .into(),
        expected: Vec::new(),
        rows: ["fig3-position-centre-only", "fig3-position-rotation-only"]
            .iter()
            .flat_map(|p| {
                CONFIGURATIONS
                    .iter()
                    .map(move |c| contrast(p, c, "midpoint", "l2"))
            })
            .collect(),
    });
    let uncertainty: Vec<Contrast> = presets
        .iter()
        .filter(|p| p.id.contains("uncertainty-calibrated") || p.id.contains("uncertainty-ratio"))
        .flat_map(|p| {
            let configurations = match reconstruction_configuration(p) {
                Some(c) => vec![c],
                None => CONFIGURATIONS.iter().map(|c| (*c).to_owned()).collect(),
            };
            configurations.into_iter().flat_map(move |c| {
                [
                    contrast(&p.id, &c, "uncertainty", "midpoint"),
                    contrast(&p.id, &c, "uncertainty", "l2"),
                ]
            })
        })
        .collect();
    claims.push(Claim {
        id: "uncertainty-told-the-noise".into(),
        statement: "The uncertainty method, told the noise model (the true one for the \
                    sensitivity variants, the pipeline's calibrated pose error for the \
                    reconstructions), against mid-point and L2 (beyond the paper)."
            .into(),
        expected: Vec::new(),
        rows: uncertainty,
    });
    claims.retain(|c| !c.rows.is_empty());
    claims
}

/// Claim id of [`certified_l2_claims`].
pub const CERTIFIED_L2_CLAIM: &str = "three-view-certified-l2";

/// The reconstruction summaries of three or more views (the MSAC variants and the real
/// scenes included), with their configuration.
pub fn three_view_summaries(presets: &[Preset]) -> Vec<(String, String)> {
    let views = |p: &Preset| match &p.spec {
        ExperimentSpec::SyntheticReconstruction(s) => s.rig.cameras().map_or(0, |c| c.len()),
        ExperimentSpec::RealReconstruction(s) => s.views_per_subset,
        ExperimentSpec::Sensitivity(_) => 0,
    };
    summaries(presets)
        .into_iter()
        .filter(|(id, _)| presets.iter().any(|p| p.id == *id && views(p) >= 3))
        .collect()
}

/// Mid-point against L2 on the runs of each three-view reconstruction where every `l2`
/// point is certified the global optimum: the paper's "L2 loses" where L2 is the proven L2
/// optimum. Measured as a family of its own (its Holm correction leaves the paper's claims
/// as they are).
pub fn certified_l2_claims(presets: &[Preset]) -> Vec<Claim> {
    let rows: Vec<Contrast> = three_view_summaries(presets)
        .iter()
        .map(|(p, c)| Contrast {
            certified_l2_runs: true,
            ..contrast(p, c, "midpoint", "l2")
        })
        .collect();
    if rows.is_empty() {
        return Vec::new();
    }
    vec![Claim {
        id: CERTIFIED_L2_CLAIM.into(),
        statement: "With three or more views, mid-point has lower errors than L2 on the \
                    runs where every L2 point is certified the global L2 optimum (figs 11, \
                    14, the MSAC variants and the other real scenes)."
            .into(),
        expected: vec![Finding::FirstBetter],
        rows,
    }]
}
