//! DTOs of the triangulation methods: ids, listing, options, point status.

use serde::{Deserialize, Serialize};
use utoipa::openapi::RefOr;
use utoipa::openapi::schema::{ObjectBuilder, Schema, Type};
use utoipa::{PartialSchema, ToSchema};

use super::fields::Fields;
use crate::api::error::{ApiError, InvalidKind};
use crate::triangulation::{Method, Status, TriangulationOptions, ViewCount};

/// A method id (`midpoint`, ...); the spec lists every id of [`Method::ALL`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct MethodId(pub Method);

impl TryFrom<String> for MethodId {
    type Error = String;

    fn try_from(id: String) -> Result<Self, Self::Error> {
        id.parse().map(MethodId).map_err(|e| e.to_string())
    }
}

impl From<MethodId> for String {
    fn from(id: MethodId) -> Self {
        id.0.id().to_owned()
    }
}

impl PartialSchema for MethodId {
    fn schema() -> RefOr<Schema> {
        ObjectBuilder::new()
            .schema_type(Type::String)
            .description(Some("id of a triangulation method (see GET /v1/methods)"))
            .enum_values(Some(Method::ALL.iter().map(|m| m.id())))
            .into()
    }
}

impl ToSchema for MethodId {}

/// The methods of a request that names none.
pub fn default_methods() -> Vec<MethodId> {
    vec![MethodId(Method::Midpoint)]
}

/// How many views a method takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ViewsDto {
    Exactly(usize),
    AtLeast(usize),
}

impl From<ViewCount> for ViewsDto {
    fn from(views: ViewCount) -> Self {
        match views {
            ViewCount::Exactly(n) => ViewsDto::Exactly(n),
            ViewCount::AtLeast(n) => ViewsDto::AtLeast(n),
        }
    }
}

/// A triangulation method: its id, name, the cost it minimises, views and reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "id": "midpoint", "name": "mid-point",
    "cost": "sum of squared 3D distances from the point to the rays",
    "views": {"at_least": 2},
    "reference": "Nasiri, Hosseini, Moradi, eq. (2); Hartley & Sturm, CVIU 1997, section 5.3",
    "uncertainty_inputs": []
}))]
pub struct MethodInfoDto {
    pub id: MethodId,
    pub name: String,
    pub cost: String,
    pub views: ViewsDto,
    pub reference: String,
    /// The uncertainty fields of the request the method's estimate depends on, with their
    /// defaults; empty for a method that ignores them (every method uses them for
    /// `options.covariance`).
    pub uncertainty_inputs: Vec<String>,
}

/// What the `uncertainty` method reads (docs/uncertainty.md).
const UNCERTAINTY_INPUTS: [&str; 2] = [
    "cameras/*/pose_covariance, or cameras/*/position_sigma and rotation_sigma_deg (per axis): \
     the pose noise; default exact pose",
    "points/*/observations/*/pixel_sigma or pixel_covariance: the pixel noise; default 1 px \
     per coordinate (with nothing given the method is first-order L2 reprojection)",
];

impl From<Method> for MethodInfoDto {
    fn from(method: Method) -> Self {
        let info = method.info();
        Self {
            id: MethodId(method),
            name: info.name.to_owned(),
            cost: info.cost.to_owned(),
            views: info.views.into(),
            reference: info.reference.to_owned(),
            uncertainty_inputs: match method {
                Method::Uncertainty => UNCERTAINTY_INPUTS.iter().map(|s| (*s).to_owned()).collect(),
                _ => Vec::new(),
            },
        }
    }
}

/// The outcome of triangulating one point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum StatusDto {
    /// In front of every camera with enough parallax.
    Ok,
    /// Behind at least one camera.
    BehindCamera,
    /// Parallel rays (no position) or parallax below `min_parallax_deg` (position kept).
    LowParallax,
    /// No solution for this method (e.g. coincident centres); no position.
    Degenerate,
    /// An iterative method hit its iteration cap; the last iterate is reported.
    NotConverged,
    /// A pixel could not be undistorted through its camera's lens model (no convergence,
    /// a fold, a failed round trip, outside the model's valid field); no position.
    UndistortionFailed,
}

impl StatusDto {
    /// Every status, in declaration order.
    pub const ALL: [Self; 6] = [
        Self::Ok,
        Self::BehindCamera,
        Self::LowParallax,
        Self::Degenerate,
        Self::NotConverged,
        Self::UndistortionFailed,
    ];

    /// The status as the JSON spells it.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::BehindCamera => "behind_camera",
            Self::LowParallax => "low_parallax",
            Self::Degenerate => "degenerate",
            Self::NotConverged => "not_converged",
            Self::UndistortionFailed => "undistortion_failed",
        }
    }
}

impl From<Status> for StatusDto {
    fn from(status: Status) -> Self {
        match status {
            Status::Ok => StatusDto::Ok,
            Status::BehindCamera => StatusDto::BehindCamera,
            Status::LowParallax => StatusDto::LowParallax,
            Status::Degenerate => StatusDto::Degenerate,
            Status::NotConverged => StatusDto::NotConverged,
            Status::UndistortionFailed => StatusDto::UndistortionFailed,
        }
    }
}

/// Tuning of the methods; every field is optional with the library's default.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct OptionsDto {
    /// Iteration cap of iterative methods, 1 to 10 000. Default 50.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<usize>,
    /// Relative step below which an iterative method stops, in (0, 1). Default 1e-12.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Points whose parallax is below this are flagged `low_parallax`, 0 to 180. Default 0.01.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_parallax_deg: Option<f64>,
    /// Return each point's first-order 3x3 covariance (`covariance` in the result), for
    /// every method. Default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance: Option<bool>,
    /// The per-point fields of the result, for `POST /v1/triangulate` and
    /// `POST /v1/triangulations` (or the `fields` query parameter, not both); `id` is kept
    /// when the point has one, the summary is always there. Default every field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fields: Option<Fields>,
}

/// Largest accepted `max_iterations` (keeps a request's cost bounded).
pub const MAX_ITERATIONS: usize = 10_000;

impl OptionsDto {
    /// The library options, validated; errors point at `{base}/<field>`.
    pub fn to_options(&self, base: &str) -> Result<TriangulationOptions, ApiError> {
        let defaults = TriangulationOptions::default();
        let bad = |field: &str, reason: String| {
            ApiError::invalid(InvalidKind::Schema, format!("{base}/{field}"), reason)
        };
        let max_iterations = self.max_iterations.unwrap_or(defaults.max_iterations);
        if !(1..=MAX_ITERATIONS).contains(&max_iterations) {
            return Err(bad(
                "max_iterations",
                format!("must be between 1 and {MAX_ITERATIONS}, got {max_iterations}"),
            ));
        }
        let tolerance = self.tolerance.unwrap_or(defaults.tolerance);
        if !(tolerance > 0.0 && tolerance < 1.0) {
            return Err(bad(
                "tolerance",
                format!("must be in (0, 1), got {tolerance}"),
            ));
        }
        let min_parallax_deg = self.min_parallax_deg.unwrap_or(defaults.min_parallax_deg);
        if !(0.0..=180.0).contains(&min_parallax_deg) {
            return Err(bad(
                "min_parallax_deg",
                format!("must be between 0 and 180, got {min_parallax_deg}"),
            ));
        }
        Ok(TriangulationOptions {
            max_iterations,
            tolerance,
            min_parallax_deg,
            covariance: self.covariance.unwrap_or(defaults.covariance),
        })
    }
}
