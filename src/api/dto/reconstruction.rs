//! `POST /v1/reconstructions`: the request body and its validation into
//! [`crate::sfm::reconstruct`]'s input, every error a 422 with the field's JSON pointer.

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::bundle_adjustment::BundleAdjustmentOptionsDto;
use super::camera::{IntrinsicsDto, lens};
use super::method::{MethodId, OptionsDto, default_methods};
use super::point::{PointDto, check_view_counts, convert_points};
use super::uncertainty::reject_pixel_uncertainties;
use crate::api::config::Limits;
use crate::api::error::{ApiError, InvalidKind};
use crate::api::extract::JsonBody;
use crate::api::split_json::parse_split;
use crate::geometry::{CameraModel, GeometryError, Pose};
use crate::sfm::{
    EssentialSolver, EstimationOptions, GroundTruth, RansacOptions, ReconstructionInput,
    ReconstructionOptions, RotationAveraging, unreached_from_first,
};
use crate::triangulation::Track;

/// Largest accepted `options.ransac.max_iterations` (keeps a pair's cost bounded).
pub const MAX_RANSAC_ITERATIONS: usize = 100_000;

/// A camera to reconstruct: its lens only (the pose is estimated).
///
/// - Lens: exactly one of `intrinsics` (pinhole `K`, optionally with OpenCV's
///   `distortion`) or a COLMAP `model` with its `params`, `width` and `height`.
///
/// With a lens model every observation of the camera is undistorted at submission into the
/// pinhole image of the model's `K` (round trip checked to 1e-9 px), and the whole pipeline
/// (essential matrices, relative poses, viewing graph, triangulation) runs on those pinhole
/// pixels with that `K`. An observation that cannot be undistorted is a 422 at its `pixel`:
/// the pipeline cannot run around an unusable observation, so it is rejected rather than
/// dropped. The reported reprojection errors (and `threshold_px`) are therefore those of the
/// undistorted (pinhole) image, not of the distorted one as with `/v1/triangulate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"id": "left", "intrinsics": {"fx": 500.0, "fy": 500.0, "cx": 320.0, "cy": 240.0}}))]
pub struct ReconstructionCameraDto {
    /// Optional name that observations may use instead of the camera's index; echoed in
    /// the result.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    /// Pinhole `K`; with `distortion` the pinhole part of OpenCV's model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intrinsics: Option<IntrinsicsDto>,
    /// OpenCV's distortion coefficients with `intrinsics`, in OpenCV's order and model:
    /// `[k1, k2, p1, p2[, k3[, k4, k5, k6[, s1, s2, s3, s4]]]]` (4, 5, 8 or 12). The
    /// observations are undistorted at submission; reprojection errors are those of the
    /// undistorted image.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = json!([-0.28, 0.09, 0.0012, -0.0007]))]
    pub distortion: Option<Vec<f64>>,
    /// A COLMAP camera model by name, instead of `intrinsics`: SIMPLE_PINHOLE, PINHOLE,
    /// SIMPLE_RADIAL, RADIAL, OPENCV, OPENCV_FISHEYE, FULL_OPENCV, SIMPLE_RADIAL_FISHEYE,
    /// RADIAL_FISHEYE or THIN_PRISM_FISHEYE. The pipeline uses the model's `K` (the
    /// estimated cameras report it as their `intrinsics`) and the observations undistorted
    /// into its pinhole image at submission.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = "OPENCV")]
    pub model: Option<String>,
    /// The model's parameters in COLMAP's order (`src/colmap/sensor/models.h`), e.g.
    /// OPENCV: `[fx, fy, cx, cy, k1, k2, p1, p2]`; pixel coordinates as in the
    /// observations (COLMAP's own files put the centre of the top-left pixel at (0.5, 0.5)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(example = json!([800.0, 790.0, 320.0, 240.0, -0.28, 0.09, 0.0012, -0.0007]))]
    pub params: Option<Vec<f64>>,
    /// Image width in pixels, with `model`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1)]
    pub width: Option<u64>,
    /// Image height in pixels, with `model`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1)]
    pub height: Option<u64>,
}

impl ReconstructionCameraDto {
    /// The validated lens; errors point at `{base}/<field>`.
    pub fn to_model(&self, base: &str) -> Result<CameraModel, ApiError> {
        lens(
            self.intrinsics,
            self.distortion.as_deref(),
            self.model.as_deref(),
            self.params.as_deref(),
            self.width,
            self.height,
            base,
        )
    }
}

/// A ground-truth pose: the `cam_from_world` `rotation` and exactly one of `translation`
/// (`x_cam = R X + t`) or `center` (`c = -R^T t`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "center": [0.0, 0.0, -10.0]}))]
pub struct PoseDto {
    /// `cam_from_world` rotation, row-major.
    pub rotation: [[f64; 3]; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translation: Option<[f64; 3]>,
    /// Camera centre in world coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 3]>,
}

/// What the reconstruction is evaluated against; either part may be given alone.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GroundTruthDto {
    /// World points, one per track in track order: each method's points are aligned onto
    /// them by a similarity (the reconstruction's gauge is arbitrary) and the errors reported.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 3]>>,
    /// Poses, one per camera: rotation and translation-direction errors relative to camera 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cameras: Option<Vec<PoseDto>>,
}

/// How each camera pair's essential matrix is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum EstimationMode {
    /// MSAC on the Sampson error with adaptive stopping and local optimisation.
    #[default]
    Ransac,
    /// One fit to every shared track, without sampling (outlier-free data).
    AllPoints,
}

/// The essential-matrix solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SolverDto {
    /// Nister's five-point method (5 tracks per pair at least).
    #[default]
    FivePoint,
    /// The normalised eight-point method (8 tracks per pair at least).
    EightPoint,
}

/// The cost of the rotation averaging (three or more cameras).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RotationAveragingDto {
    /// Sum of squared chordal distances (spectral relaxation).
    #[default]
    ChordalL2,
    /// Sum of chordal distances (iteratively reweighted).
    RobustL1,
}

/// RANSAC sampling settings (with `estimation: ransac` only).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RansacOptionsDto {
    /// Probability of having drawn an all-inlier sample before stopping, in (0, 1).
    /// Default 0.999.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confidence: Option<f64>,
    /// Samples drawn at most per pair, 1 to 100 000. Default 10 000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<usize>,
    /// Samples drawn before adaptive stopping may end the loop, at most `max_iterations`.
    /// Default 10.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_iterations: Option<usize>,
    /// Refit each new best model on its inliers. Default true.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local_optimisation: Option<bool>,
}

/// Settings of the pipeline; every field is optional with the stated default.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ReconstructionOptionsDto {
    /// Robust estimation (`ransac`, default) or a fit to all points (`all_points`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimation: Option<EstimationMode>,
    /// Default `five_point`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<SolverDto>,
    /// Inlier threshold on the Sampson error, pixels (also the MSAC truncation). Default 2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold_px: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ransac: Option<RansacOptionsDto>,
    /// Default `chordal_l2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_averaging: Option<RotationAveragingDto>,
    /// Seed of the RANSAC streams: the same request and seed give the same result. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Options of the triangulation methods run on the estimated cameras.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub triangulation: Option<OptionsDto>,
    /// Bundle adjustment of the cameras and each method's points, started from them; each
    /// method's result then carries an `adjustment`. Default (absent): none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bundle_adjustment: Option<BundleAdjustmentOptionsDto>,
}

/// Cameras (lenses only), tracks observed in them, the triangulation methods to run on
/// the estimated cameras, optional ground truth and options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "cameras": [
        {"id": "a", "intrinsics": {"fx": 500.0, "fy": 500.0, "cx": 320.0, "cy": 240.0}},
        {"id": "b", "intrinsics": {"fx": 500.0, "fy": 500.0, "cx": 320.0, "cy": 240.0}}
    ],
    "tracks": [
        {"id": "t0", "observations": [{"camera": "a", "pixel": [310.2, 228.7]}, {"camera": "b", "pixel": [255.9, 231.4]}]}
    ],
    "methods": ["midpoint", "l2"],
    "ground_truth": {"points": [[0.1, -0.2, 0.3]]},
    "options": {"estimation": "ransac", "threshold_px": 2.0, "seed": 7}
}))]
pub struct ReconstructionRequest {
    /// Two or more.
    #[schema(min_items = 2)]
    pub cameras: Vec<ReconstructionCameraDto>,
    /// One or more (an empty list is a 422 at `/tracks`); each track: the pixels of one 3D
    /// point, in two or more distinct cameras.
    #[schema(min_items = 1)]
    pub tracks: Vec<PointDto>,
    /// Default `["midpoint"]`; may be empty (cameras only).
    #[serde(default = "default_methods")]
    pub methods: Vec<MethodId>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground_truth: Option<GroundTruthDto>,
    #[serde(default)]
    pub options: ReconstructionOptionsDto,
    /// A name for the job (1 to 200 characters), kept on the job, not in its input.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_length = 1, max_length = 200)]
    pub name: Option<String>,
    /// Labels of the job (key to value; see docs/api.md), for `GET /v1/jobs?label=`.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub labels: std::collections::BTreeMap<String, String>,
    /// Where to announce the job's end (a webhook; see docs/api.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub notify: Option<crate::api::dto::job_meta::NotifyDto>,
}

impl crate::api::dto::job_meta::CarriesJobMeta for ReconstructionRequest {
    fn take_meta(&mut self) -> crate::api::dto::job_meta::JobMeta {
        crate::api::dto::job_meta::JobMeta {
            name: self.name.take(),
            labels: std::mem::take(&mut self.labels),
            notify: self.notify.take(),
        }
    }
}

impl JsonBody for ReconstructionRequest {
    fn parse_large(bytes: &[u8]) -> Option<Self> {
        parse_split(bytes, "tracks", |request: &mut Self, tracks| {
            request.tracks = tracks;
        })
    }
}

impl ReconstructionRequest {
    /// The pipeline's input and options; errors are 422s pointing into the request.
    pub fn to_input(
        &self,
        limits: &Limits,
    ) -> Result<(ReconstructionInput, ReconstructionOptions), ApiError> {
        let n = self.cameras.len();
        if n < 2 {
            return Err(ApiError::invalid(
                InvalidKind::Camera,
                "/cameras",
                format!("a reconstruction needs at least 2 cameras, got {n}"),
            ));
        }
        if n > limits.max_reconstruction_cameras {
            return Err(ApiError::invalid(
                InvalidKind::Limit,
                "/cameras",
                format!(
                    "{n} cameras exceed the limit of {}",
                    limits.max_reconstruction_cameras
                ),
            ));
        }
        let mut ids = HashMap::new();
        let mut models = Vec::with_capacity(n);
        for (i, camera) in self.cameras.iter().enumerate() {
            models.push(camera.to_model(&format!("/cameras/{i}"))?);
            if let Some(id) = &camera.id
                && ids.insert(id.clone(), i).is_some()
            {
                return Err(ApiError::invalid(
                    InvalidKind::Camera,
                    format!("/cameras/{i}/id"),
                    format!("duplicate camera id '{id}'"),
                ));
            }
        }
        let mut tracks = convert_points(&self.tracks, "/tracks", n, &ids, limits)?;
        reject_pixel_uncertainties(&self.tracks, "/tracks")?;
        check_tracks(&tracks)?;
        undistort_tracks(&mut tracks, &models)?;
        check_view_counts(&tracks, "/tracks", &self.methods)?;
        let options = self.options.to_options()?;
        check_connected(n, &tracks, options.estimation.solver)?;
        let ground_truth = self
            .ground_truth
            .as_ref()
            .map(|truth| truth.to_ground_truth(n, tracks.len()))
            .transpose()?;
        let input = ReconstructionInput {
            intrinsics: models.iter().map(|m| *m.intrinsics()).collect(),
            tracks,
            methods: self.methods.iter().map(|m| m.0).collect(),
            ground_truth,
        };
        Ok((input, options))
    }
}

/// Every track has two or more observations, in distinct cameras, with finite pixels.
fn check_tracks(tracks: &[Track]) -> Result<(), ApiError> {
    let observation = |reason: String, pointer: String| {
        ApiError::invalid(InvalidKind::Observation, pointer, reason)
    };
    for (i, track) in tracks.iter().enumerate() {
        let count = track.observations.len();
        if count < 2 {
            return Err(observation(
                format!("a track needs at least 2 observations, got {count}"),
                format!("/tracks/{i}/observations"),
            ));
        }
        for (j, o) in track.observations.iter().enumerate() {
            if let Some(first) = track.observations[..j]
                .iter()
                .position(|p| p.camera == o.camera)
            {
                return Err(observation(
                    format!(
                        "camera {} is already observed by observation {first} of this track",
                        o.camera
                    ),
                    format!("/tracks/{i}/observations/{j}/camera"),
                ));
            }
            if !(o.pixel.x.is_finite() && o.pixel.y.is_finite()) {
                return Err(observation(
                    "not a finite number".to_owned(),
                    format!("/tracks/{i}/observations/{j}/pixel"),
                ));
            }
        }
    }
    Ok(())
}

/// Replaces every observed pixel by its pixel in the pinhole image of its camera's `K`
/// (unchanged for pinhole cameras); a pixel that cannot be undistorted is a 422 at it, since
/// the pipeline cannot run around an unusable observation.
fn undistort_tracks(tracks: &mut [Track], models: &[CameraModel]) -> Result<(), ApiError> {
    for (i, track) in tracks.iter_mut().enumerate() {
        for (j, o) in track.observations.iter_mut().enumerate() {
            o.pixel = models[o.camera].undistort_pixel(&o.pixel).map_err(|e| {
                ApiError::invalid(
                    InvalidKind::Observation,
                    format!("/tracks/{i}/observations/{j}/pixel"),
                    format!("cannot be undistorted: {e}"),
                )
            })?;
        }
    }
    Ok(())
}

/// Every camera is linked to camera 0 by pairs sharing at least the solver's sample size of
/// tracks (pairs with fewer are never estimated, so such a request could not succeed).
fn check_connected(
    cameras: usize,
    tracks: &[Track],
    solver: EssentialSolver,
) -> Result<(), ApiError> {
    let mut shared = vec![0usize; cameras * cameras];
    for track in tracks {
        for (j, a) in track.observations.iter().enumerate() {
            for b in &track.observations[j + 1..] {
                let (lo, hi) = (a.camera.min(b.camera), a.camera.max(b.camera));
                shared[lo * cameras + hi] += 1;
            }
        }
    }
    let needed = solver.sample_size();
    let edges: Vec<(usize, usize)> = (0..cameras)
        .flat_map(|i| (i + 1..cameras).map(move |j| (i, j)))
        .filter(|&(i, j)| shared[i * cameras + j] >= needed)
        .collect();
    let unreached = unreached_from_first(cameras, edges.iter().copied());
    if unreached.is_empty() {
        return Ok(());
    }
    Err(ApiError::invalid(
        InvalidKind::Observation,
        "/tracks",
        format!(
            "cameras {unreached:?} are not linked to camera 0 by pairs sharing at least {needed} tracks (the {} solver's minimum)",
            solver.name()
        ),
    ))
}

impl ReconstructionOptionsDto {
    /// The pipeline options, validated; errors point at `/options/<field>`.
    pub fn to_options(&self) -> Result<ReconstructionOptions, ApiError> {
        let bad = |field: &str, reason: String| {
            ApiError::invalid(InvalidKind::Schema, format!("/options/{field}"), reason)
        };
        let defaults = EstimationOptions::default();
        let threshold_px = self.threshold_px.unwrap_or(defaults.threshold_px);
        if !(threshold_px.is_finite() && threshold_px > 0.0) {
            return Err(bad(
                "threshold_px",
                format!("must be a positive number, got {threshold_px}"),
            ));
        }
        let ransac = match (self.estimation.unwrap_or_default(), self.ransac) {
            (EstimationMode::AllPoints, Some(_)) => {
                return Err(bad(
                    "ransac",
                    "only used with estimation ransac, not all_points".to_owned(),
                ));
            }
            (EstimationMode::AllPoints, None) => None,
            (EstimationMode::Ransac, dto) => Some(ransac_options(&dto.unwrap_or_default())?),
        };
        let solver = match self.solver.unwrap_or_default() {
            SolverDto::FivePoint => EssentialSolver::FivePoint,
            SolverDto::EightPoint => EssentialSolver::EightPoint,
        };
        let rotation_averaging = match self.rotation_averaging.unwrap_or_default() {
            RotationAveragingDto::ChordalL2 => RotationAveraging::ChordalL2,
            RotationAveragingDto::RobustL1 => RotationAveraging::RobustL1,
        };
        Ok(ReconstructionOptions {
            estimation: EstimationOptions {
                solver,
                threshold_px,
                ransac,
            },
            rotation_averaging,
            seed: self.seed.unwrap_or(0),
            triangulation: {
                let triangulation = self.triangulation.unwrap_or_default();
                if triangulation.fields.is_some() {
                    return Err(bad(
                        "triangulation/fields",
                        "only a triangulation takes it (POST /v1/triangulate, POST /v1/triangulations)"
                            .to_owned(),
                    ));
                }
                triangulation.to_options("/options/triangulation")?
            },
            bundle_adjustment: self
                .bundle_adjustment
                .map(|dto| dto.to_settings("/options/bundle_adjustment"))
                .transpose()?,
        })
    }
}

fn ransac_options(dto: &RansacOptionsDto) -> Result<RansacOptions, ApiError> {
    let bad = |field: &str, reason: String| {
        ApiError::invalid(
            InvalidKind::Schema,
            format!("/options/ransac/{field}"),
            reason,
        )
    };
    let defaults = RansacOptions::default();
    let confidence = dto.confidence.unwrap_or(defaults.confidence);
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(bad(
            "confidence",
            format!("must be in (0, 1), got {confidence}"),
        ));
    }
    let max_iterations = dto.max_iterations.unwrap_or(defaults.max_iterations);
    if !(1..=MAX_RANSAC_ITERATIONS).contains(&max_iterations) {
        return Err(bad(
            "max_iterations",
            format!("must be between 1 and {MAX_RANSAC_ITERATIONS}, got {max_iterations}"),
        ));
    }
    let min_iterations = dto
        .min_iterations
        .unwrap_or(defaults.min_iterations.min(max_iterations));
    if min_iterations > max_iterations {
        return Err(bad(
            "min_iterations",
            format!("must be at most max_iterations ({max_iterations}), got {min_iterations}"),
        ));
    }
    Ok(RansacOptions {
        confidence,
        max_iterations,
        min_iterations,
        local_optimisation: dto
            .local_optimisation
            .unwrap_or(defaults.local_optimisation),
    })
}

impl GroundTruthDto {
    /// The validated truth for `cameras` cameras and `tracks` tracks.
    fn to_ground_truth(&self, cameras: usize, tracks: usize) -> Result<GroundTruth, ApiError> {
        let length = |field: &str, per: &str, expected: usize, got: usize| {
            ApiError::invalid(
                InvalidKind::Spec,
                format!("/ground_truth/{field}"),
                format!("expected {expected} entries (one per {per}), got {got}"),
            )
        };
        let points = match &self.points {
            Some(points) if points.len() != tracks => {
                return Err(length("points", "track", tracks, points.len()));
            }
            Some(points) => {
                if let Some(i) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
                    return Err(ApiError::invalid(
                        InvalidKind::Spec,
                        format!("/ground_truth/points/{i}"),
                        "not a finite point",
                    ));
                }
                Some(points.iter().map(|p| Vector3::from(*p)).collect())
            }
            None => None,
        };
        let poses = match &self.cameras {
            Some(poses) if poses.len() != cameras => {
                return Err(length("cameras", "camera", cameras, poses.len()));
            }
            Some(poses) => Some(
                poses
                    .iter()
                    .enumerate()
                    .map(|(i, pose)| pose.to_pose(&format!("/ground_truth/cameras/{i}")))
                    .collect::<Result<_, _>>()?,
            ),
            None => None,
        };
        Ok(GroundTruth {
            points,
            cameras: poses,
        })
    }
}

impl PoseDto {
    /// The validated pose; errors point at `{base}/<field>`.
    pub fn to_pose(&self, base: &str) -> Result<Pose, ApiError> {
        let bad = |field: &str, reason: String| {
            ApiError::invalid(InvalidKind::Camera, format!("{base}/{field}"), reason)
        };
        let rotation = Matrix3::from_fn(|r, c| self.rotation[r][c]);
        let pose = match (self.translation, self.center) {
            (Some(t), None) => Pose::new(rotation, Vector3::from(t)),
            (None, Some(c)) if c.iter().all(|x| x.is_finite()) => {
                Pose::from_center(rotation, Vector3::from(c))
            }
            (None, Some(_)) => return Err(bad("center", "not a finite number".to_owned())),
            (Some(_), Some(_)) => {
                return Err(bad(
                    "center",
                    "give exactly one of translation or center, not both".to_owned(),
                ));
            }
            (None, None) => {
                return Err(bad(
                    "translation",
                    "missing: give exactly one of translation or center".to_owned(),
                ));
            }
        };
        pose.validate().map_err(|e| match e {
            GeometryError::NonFinite { field } => bad(field, "not a finite number".to_owned()),
            other => bad("rotation", other.to_string()),
        })?;
        Ok(pose)
    }
}
