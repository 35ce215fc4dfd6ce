//! The calibrated reconstruction pipeline: tracks -> relative poses -> global cameras ->
//! points per triangulation method -> evaluation against ground truth -> (on request)
//! bundle adjustment from each method's points, evaluated again.

use std::ops::ControlFlow;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::evaluation::{
    CameraError, EstimatedCamera, PointEvaluation, camera_errors, evaluate_points,
};
use super::pipeline_adjustment::{AdjustedMethod, AdjustmentSettings, adjust_reconstruction};
use super::{
    EstimationOptions, PairEdge, RotationAveraging, SfmError, SkippedPair, estimate_pairs,
    global_poses,
};
use crate::geometry::{Camera, Intrinsics, Pose};
use crate::triangulation::{
    Method, PointResult, Track, TriangulationOptions, try_triangulate_tracks,
};

/// What to reconstruct: cameras (by their intrinsics), tracks, methods, optional truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReconstructionInput {
    /// One entry per camera; track observations index into it.
    pub intrinsics: Vec<Intrinsics>,
    pub tracks: Vec<Track>,
    /// Triangulation methods to run on the estimated cameras (may be empty).
    pub methods: Vec<Method>,
    #[serde(default)]
    pub ground_truth: Option<GroundTruth>,
}

/// Ground truth to evaluate against: points (one per track) and / or camera poses.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundTruth {
    #[serde(default)]
    pub points: Option<Vec<Vector3<f64>>>,
    /// `cam_from_world` poses, one per camera.
    #[serde(default)]
    pub cameras: Option<Vec<Pose>>,
}

/// Settings of the pipeline; every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReconstructionOptions {
    /// Solver, inlier threshold and RANSAC on / off (default: all points, no RANSAC).
    pub estimation: EstimationOptions,
    /// Cost of the rotation averaging (three or more cameras). Default chordal L2.
    pub rotation_averaging: RotationAveraging,
    /// Seed of the RANSAC streams (pair `(i, j)` uses stream `i * N + j`). Default 0.
    pub seed: u64,
    pub triangulation: TriangulationOptions,
    /// Bundle adjustment of the cameras and each method's points, starting from them.
    /// Default (absent): none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bundle_adjustment: Option<AdjustmentSettings>,
}

/// The points of one triangulation method, and their evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodResult {
    pub method: Method,
    /// One per track, in input order.
    pub points: Vec<PointResult>,
    /// With ground-truth points: errors after similarity alignment.
    pub evaluation: Option<PointEvaluation>,
    /// Why the evaluation is missing although ground-truth points were given.
    pub evaluation_error: Option<String>,
    /// With `options.bundle_adjustment`: the cameras and these points refined together.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adjustment: Option<AdjustedMethod>,
    /// Why `adjustment` is missing although bundle adjustment was requested.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adjustment_error: Option<String>,
}

/// The output of [`reconstruct`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reconstruction {
    /// Gauge: camera 0 is `[I | 0]`; unit scale (two cameras: `|t_1| = 1`).
    pub cameras: Vec<EstimatedCamera>,
    pub pairs: Vec<PairEdge>,
    pub skipped_pairs: Vec<SkippedPair>,
    pub methods: Vec<MethodResult>,
    /// With ground-truth cameras: errors of cameras 1..N relative to camera 0.
    pub camera_errors: Option<Vec<CameraError>>,
}

/// Reconstructs calibrated cameras and points from tracks and evaluates them.
///
/// # Method
/// 1. Every camera pair sharing enough tracks gets an essential matrix and a relative pose
///    ([`estimate_pairs`]: RANSAC or all points, solutions chosen by cheirality and
///    residual). 2. Two cameras: `[I | 0]`, `[R | t]`, `|t| = 1`; more: rotation averaging
///    and centres from the translation directions ([`global_poses`]). 3. Every track is
///    triangulated with every requested method. 4. With ground-truth points, each method's
///    points are aligned onto them by a least-squares similarity (Umeyama) and the
///    per-point errors summarised; with ground-truth cameras, the rotation and
///    translation-direction errors relative to camera 0 are reported. 5. With
///    `options.bundle_adjustment`, the cameras and each method's points are refined
///    together ([`adjust_reconstruction`]) and evaluated again; an adjustment that cannot
///    run is reported as the method's `adjustment_error`, not as a failed reconstruction.
///
/// # Reference
/// Nasiri, Hosseini, Moradi, section 5.2; Hartley & Zisserman, 2nd ed., chapters 9 to 12.
///
/// # Errors
/// Invalid input (field and reason named), a disconnected viewing graph, undetermined
/// centres, a method that does not take the tracks' view count.
pub fn reconstruct(
    input: &ReconstructionInput,
    options: &ReconstructionOptions,
) -> Result<Reconstruction, SfmError> {
    reconstruct_observed(input, options, &mut |_| ControlFlow::Continue(()))
}

/// A finished step of [`reconstruct_observed`], for progress reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// The relative pose of cameras `first < second` estimated, or the pair skipped.
    Pair { first: usize, second: usize },
    /// The global camera poses from the viewing graph.
    ViewingGraph,
    /// Every track triangulated with the method.
    Triangulation(Method),
    /// The method's points aligned onto the ground-truth points and their errors measured.
    Evaluation(Method),
    /// The cameras and the method's points bundle-adjusted (and evaluated again).
    Adjustment(Method),
}

impl Step {
    /// How many steps a successful reconstruction of `input` with `options` reports: one
    /// per camera pair, the viewing graph, and per method its triangulation, with
    /// ground-truth points its evaluation, and with bundle adjustment its adjustment.
    pub fn count(input: &ReconstructionInput, options: &ReconstructionOptions) -> usize {
        let n = input.intrinsics.len();
        let evaluated = input
            .ground_truth
            .as_ref()
            .is_some_and(|g| g.points.is_some());
        let adjusted = options.bundle_adjustment.is_some();
        n * n.saturating_sub(1) / 2
            + 1
            + input.methods.len() * (1 + usize::from(evaluated) + usize::from(adjusted))
    }
}

/// [`reconstruct`], telling `observe` each [`Step`] as it finishes ([`Step::count`] of them
/// on success), so that a caller can report progress and stop early.
///
/// # Errors
/// Those of [`reconstruct`]; [`SfmError::Stopped`] when `observe` breaks.
pub fn reconstruct_observed(
    input: &ReconstructionInput,
    options: &ReconstructionOptions,
    observe: &mut dyn FnMut(Step) -> ControlFlow<()>,
) -> Result<Reconstruction, SfmError> {
    validate(input)?;
    options.estimation.validate()?;
    let n = input.intrinsics.len();
    let mut step = |step: Step| match observe(step) {
        ControlFlow::Continue(()) => Ok(()),
        ControlFlow::Break(()) => Err(SfmError::Stopped),
    };
    let (pairs, skipped_pairs) = estimate_pairs(
        &input.intrinsics,
        &input.tracks,
        &options.estimation,
        options.seed,
        &mut |first, second| match step(Step::Pair { first, second }) {
            Ok(()) => ControlFlow::Continue(()),
            Err(_) => ControlFlow::Break(()),
        },
    )?;
    if n == 2
        && let Some(skipped) = skipped_pairs.first()
    {
        return Err(SfmError::PairFailed {
            first: skipped.first,
            second: skipped.second,
            reason: skipped.reason.clone(),
        });
    }
    let poses = global_poses(n, &pairs, options.rotation_averaging)?;
    step(Step::ViewingGraph)?;
    let cameras: Vec<EstimatedCamera> = input
        .intrinsics
        .iter()
        .zip(&poses)
        .map(|(k, pose)| EstimatedCamera {
            intrinsics: *k,
            cam_from_world: *pose,
        })
        .collect();
    let built: Vec<Camera> = cameras
        .iter()
        .map(EstimatedCamera::camera)
        .collect::<Result<_, _>>()
        .map_err(|_| SfmError::RotationAveraging {
            reason: "an estimated rotation is not orthonormal",
        })?;
    let truth_points = input
        .ground_truth
        .as_ref()
        .and_then(|g| g.points.as_deref());
    let truth_cameras = input
        .ground_truth
        .as_ref()
        .and_then(|g| g.cameras.as_deref());
    let mut methods = Vec::with_capacity(input.methods.len());
    for &method in &input.methods {
        let points = try_triangulate_tracks(&built, &input.tracks, method, &options.triangulation)
            .map_err(|(track, source)| SfmError::Triangulation {
                method,
                track,
                source,
            })?;
        step(Step::Triangulation(method))?;
        let (evaluation, evaluation_error) = match truth_points {
            None => (None, None),
            Some(truth) => {
                let evaluated = match evaluate_points(&points, truth) {
                    Ok(evaluation) => (Some(evaluation), None),
                    Err(error) => (None, Some(error.to_string())),
                };
                step(Step::Evaluation(method))?;
                evaluated
            }
        };
        let (adjustment, adjustment_error) = match &options.bundle_adjustment {
            None => (None, None),
            Some(settings) => {
                let adjusted = match adjust_reconstruction(
                    &cameras,
                    &input.tracks,
                    &points,
                    settings,
                    truth_points,
                    truth_cameras,
                ) {
                    Ok(adjusted) => (Some(adjusted), None),
                    Err(error) => (None, Some(error)),
                };
                step(Step::Adjustment(method))?;
                adjusted
            }
        };
        methods.push(MethodResult {
            method,
            points,
            evaluation,
            evaluation_error,
            adjustment,
            adjustment_error,
        });
    }
    let camera_errors = truth_cameras.map(|truth| camera_errors(&poses, truth));
    Ok(Reconstruction {
        cameras,
        pairs,
        skipped_pairs,
        methods,
        camera_errors,
    })
}

fn validate(input: &ReconstructionInput) -> Result<(), SfmError> {
    let n = input.intrinsics.len();
    if n < 2 {
        return Err(SfmError::TooFewCameras { got: n });
    }
    for (camera, k) in input.intrinsics.iter().enumerate() {
        k.validate()
            .map_err(|source| SfmError::InvalidIntrinsics { camera, source })?;
    }
    for (track, t) in input.tracks.iter().enumerate() {
        if t.observations.len() < 2 {
            return Err(SfmError::ShortTrack {
                track,
                got: t.observations.len(),
            });
        }
        let mut seen = vec![false; n];
        for (observation, o) in t.observations.iter().enumerate() {
            if o.camera >= n {
                return Err(SfmError::UnknownCamera {
                    track,
                    observation,
                    camera: o.camera,
                    cameras: n,
                });
            }
            if std::mem::replace(&mut seen[o.camera], true) {
                return Err(SfmError::DuplicateObservation {
                    track,
                    observation,
                    camera: o.camera,
                });
            }
            if !(o.pixel.x.is_finite() && o.pixel.y.is_finite()) {
                return Err(SfmError::NonFiniteObservation { track, observation });
            }
        }
    }
    if let Some(truth) = &input.ground_truth {
        if let Some(points) = &truth.points {
            if points.len() != input.tracks.len() {
                return Err(SfmError::GroundTruthLength {
                    field: "points",
                    expected: input.tracks.len(),
                    got: points.len(),
                });
            }
            if let Some(index) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
                return Err(SfmError::NonFiniteGroundTruthPoint { index });
            }
        }
        if let Some(cameras) = &truth.cameras {
            if cameras.len() != n {
                return Err(SfmError::GroundTruthLength {
                    field: "cameras",
                    expected: n,
                    got: cameras.len(),
                });
            }
            for (camera, pose) in cameras.iter().enumerate() {
                pose.validate()
                    .map_err(|source| SfmError::InvalidGroundTruthCamera { camera, source })?;
            }
        }
    }
    Ok(())
}
