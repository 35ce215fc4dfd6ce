//! `POST /v1/triangulate`: the request and response bodies (also those of the
//! `triangulation` job), and the response parts built from the library's results.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::camera::CameraDto;
use super::method::{MethodId, OptionsDto, StatusDto, default_methods};
use super::point::PointDto;
use crate::api::extract::JsonBody;
use crate::api::split_json::parse_split;
use crate::triangulation::{Certificate, Optimality, PointResult};

/// Cameras, points observed in them, and the methods to triangulate with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "cameras": [
        {"intrinsics": {"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0},
         "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "center": [0.0, 0.0, -5.0]},
        {"id": "right", "intrinsics": {"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0},
         "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "center": [1.0, 0.0, -5.0]}
    ],
    "points": [{"id": "p0", "observations": [
        {"camera": 0, "pixel": [320.0, 240.0]},
        {"camera": "right", "pixel": [260.0, 240.0]}
    ]}],
    "methods": ["midpoint"]
}))]
pub struct TriangulateRequest {
    pub cameras: Vec<CameraDto>,
    /// One or more (an empty list is a 422 at `/points`).
    #[schema(min_items = 1)]
    pub points: Vec<PointDto>,
    /// Default `["midpoint"]`; an empty list is a 422 at `/methods`.
    #[serde(default = "default_methods")]
    #[schema(min_items = 1)]
    pub methods: Vec<MethodId>,
    #[serde(default)]
    pub options: OptionsDto,
    /// A name for the job (1 to 200 characters), for `POST /v1/triangulations` only (a job's, kept on the job, not in its input).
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

impl crate::api::dto::job_meta::CarriesJobMeta for TriangulateRequest {
    fn take_meta(&mut self) -> crate::api::dto::job_meta::JobMeta {
        crate::api::dto::job_meta::JobMeta {
            name: self.name.take(),
            labels: std::mem::take(&mut self.labels),
            notify: self.notify.take(),
        }
    }
}

impl JsonBody for TriangulateRequest {
    fn parse_large(bytes: &[u8]) -> Option<Self> {
        parse_split(bytes, "points", |request: &mut Self, points| {
            request.points = points;
        })
    }
}

/// One triangulated point with its per-view diagnostics (in observation order). Every
/// field is there, unless the request's `fields` (`options.fields` or `?fields=`) chose
/// some: then the point holds those and its `id` when it has one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PointResultDto {
    pub id: Option<String>,
    /// World coordinates, or null when the method produced no point.
    pub position: Option<[f64; 3]>,
    #[schema(required = false)]
    pub status: StatusDto,
    /// `|project(X) - pixel|` per observation; null when the point is in the camera plane.
    #[schema(required = false)]
    pub reprojection_errors_px: Vec<Option<f64>>,
    /// Angle between the observed ray and the ray to the point, per observation.
    #[schema(required = false)]
    pub angular_errors_deg: Vec<f64>,
    /// Depth (`z` in camera coordinates) per observation; negative behind the camera.
    #[schema(required = false)]
    pub depths: Vec<f64>,
    /// Largest angle between two rays to the point; null without a position.
    pub parallax_deg: Option<f64>,
    /// First-order 3x3 covariance of `position` (world units squared, row-major), from the
    /// cameras' and observations' uncertainties (defaults: 1 px, exact poses); the
    /// `uncertainty` method gives its inverse Fisher information, every other method the
    /// propagation of the input covariances through it. Present only with
    /// `options.covariance: true`; null when it does not exist (no position, parallel rays).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<[[f64; 3]; 3]>, nullable)]
    pub covariance: Option<Option<[[f64; 3]; 3]>>,
    /// How the point is known to minimise the method's cost; present for `linf`,
    /// `angular-linf` with more than two views, and `l2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimality: Option<OptimalityDto>,
}

/// How a point is known to minimise its method's cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum CertificateDto {
    /// A local optimality test proved the point a global minimum.
    Certified,
    /// A closed form enumerated every stationary point (two-view `l2`).
    Exact,
    /// A bisection bracketed the global minimum within `gap`.
    Bisection,
    /// No proof: a local minimum, or the best of several.
    NotCertified,
}

/// The optimality of one point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OptimalityDto {
    pub certificate: CertificateDto,
    /// The cost at the point: pixels (`linf`), degrees (`angular-linf`), squared pixels (`l2`).
    pub cost: f64,
    /// Upper minus lower bound of the global minimum, where a bisection ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap: Option<f64>,
    /// Local searches run, where more than one start was tried.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub starts: Option<usize>,
    /// Whether the extra starts found a lower cost than the first search.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub moved: Option<bool>,
}

impl From<Optimality> for OptimalityDto {
    fn from(o: Optimality) -> Self {
        Self {
            certificate: match o.certificate {
                Certificate::Certified => CertificateDto::Certified,
                Certificate::Exact => CertificateDto::Exact,
                Certificate::Bisection => CertificateDto::Bisection,
                Certificate::NotCertified => CertificateDto::NotCertified,
            },
            cost: o.cost,
            gap: o.gap,
            starts: o.starts,
            moved: o.moved,
        }
    }
}

/// Counts per status and reprojection error statistics over every positioned point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SummaryDto {
    pub points: usize,
    pub ok: usize,
    pub behind_camera: usize,
    pub low_parallax: usize,
    pub degenerate: usize,
    pub not_converged: usize,
    pub undistortion_failed: usize,
    /// Mean over every observation of a positioned point; null when there is none.
    pub mean_reprojection_error_px: Option<f64>,
    pub max_reprojection_error_px: Option<f64>,
}

/// The points triangulated by one method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MethodResultDto {
    pub method: MethodId,
    pub points: Vec<PointResultDto>,
    pub summary: SummaryDto,
}

/// One result per requested method, in request order. Closed (`additionalProperties:
/// false`): `results` is its only field, which also tells it apart from a reconstruction
/// result among the job results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"results": [{"method": "midpoint", "points": [{
    "id": "p0", "position": [0.0, 0.0, 0.0], "status": "ok",
    "reprojection_errors_px": [0.0, 0.0], "angular_errors_deg": [0.0, 0.0],
    "depths": [5.0, 5.0], "parallax_deg": 11.31
}], "summary": {"points": 1, "ok": 1, "behind_camera": 0, "low_parallax": 0,
    "degenerate": 0, "not_converged": 0, "undistortion_failed": 0,
    "mean_reprojection_error_px": 0.0, "max_reprojection_error_px": 0.0}}]}))]
pub struct TriangulateResponse {
    pub results: Vec<MethodResultDto>,
}

impl PointResultDto {
    /// The DTO of a point result; `covariance` present when the result carries one.
    pub fn new(id: Option<String>, result: PointResult) -> Self {
        Self {
            id,
            position: result.position.map(|p| [p.x, p.y, p.z]),
            status: result.status.into(),
            reprojection_errors_px: result
                .views
                .iter()
                .map(|v| v.reprojection_error_px)
                .collect(),
            angular_errors_deg: result.views.iter().map(|v| v.angular_error_deg).collect(),
            depths: result.views.iter().map(|v| v.depth).collect(),
            parallax_deg: result.parallax_deg,
            covariance: result
                .covariance
                .map(|c| Some(std::array::from_fn(|r| std::array::from_fn(|k| c[(r, k)])))),
            optimality: result.optimality.map(OptimalityDto::from),
        }
    }
}

impl MethodResultDto {
    /// The points of `method` with their summary.
    pub fn new(method: MethodId, points: Vec<PointResultDto>) -> Self {
        let summary = SummaryDto::of(&points);
        Self {
            method,
            points,
            summary,
        }
    }
}
