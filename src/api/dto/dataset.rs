//! The datasets as `GET /v1/datasets` and `GET /v1/datasets/{id}` show them, and the
//! body of `POST /v1/datasets` (the two files of the dataset format).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::camera::IntrinsicsDto;
use crate::api::extract::JsonBody;
use crate::datasets::format::{Provenance, ViewRecord};
use crate::datasets::{Dataset, DatasetFile, DatasetSummary, TrackRecord, TracksFile};
use crate::geometry::Intrinsics;

/// Where a dataset comes from: bundled with trilab (cannot be deleted) or uploaded with
/// `POST /v1/datasets`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DatasetOrigin {
    Bundled,
    Uploaded,
}

/// A dataset in the listing; `href` describes it in full.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "id": "fountain-p11", "name": "Fountain-P11",
    "citation": "C. Strecha, W. von Hansen, L. Van Gool, P. Fua, U. Thoennessen, \"On benchmarking camera calibration and multi-view stereo for high resolution imagery\", CVPR 2008",
    "view_count": 9, "track_count": 6484, "image_size": [3072, 2048],
    "origin": "bundled", "uploaded_at": null,
    "href": "/v1/datasets/fountain-p11"
}))]
pub struct DatasetSummaryDto {
    /// Stable id, as used by `real_reconstruction` sweeps.
    pub id: String,
    pub origin: DatasetOrigin,
    /// When it was uploaded (RFC 3339); null for a bundled dataset.
    pub uploaded_at: Option<String>,
    pub name: String,
    /// Whom to cite when results on it are shown.
    pub citation: String,
    pub view_count: usize,
    pub track_count: usize,
    /// `[width, height]` in pixels, shared by every view.
    pub image_size: [usize; 2],
    /// `/v1/datasets/{id}`.
    pub href: String,
}

/// A ground-truth camera of a dataset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DatasetViewDto {
    /// Image name in the source dataset (`0001`).
    pub name: String,
    pub intrinsics: IntrinsicsDto,
    /// `cam_from_world` rotation, row-major.
    pub rotation: [[f64; 3]; 3],
    /// `x_cam = R X + t`.
    pub translation: [f64; 3],
    /// Camera centre `c = -R^T t` in world coordinates.
    pub center: [f64; 3],
}

impl From<&ViewRecord> for DatasetViewDto {
    fn from(v: &ViewRecord) -> Self {
        Self {
            name: v.name.clone(),
            intrinsics: v.intrinsics.into(),
            rotation: v.rotation,
            translation: v.translation,
            center: v.center,
        }
    }
}

/// How a dataset was built: sources, rules, thresholds and what the build measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ProvenanceDto {
    /// Where the images and cameras came from.
    pub source: String,
    /// Feature detector and its settings.
    pub detector: String,
    /// Putative matching rule.
    pub matching: String,
    /// Geometric verification rule (which matches were discarded).
    pub verification: String,
    /// How tracks were formed and which were dropped.
    pub tracks: String,
    /// How the reference 3D points were computed.
    pub reference_points: String,
    /// The trilab version that wrote the files.
    pub built_by: String,
    /// Figures measured by the build (feature and match counts, errors, timings).
    pub report: serde_json::Value,
}

impl From<Provenance> for ProvenanceDto {
    fn from(p: Provenance) -> Self {
        Self {
            source: p.source,
            detector: p.detector,
            matching: p.matching,
            verification: p.verification,
            tracks: p.tracks,
            reference_points: p.reference_points,
            built_by: p.built_by,
            report: p.report,
        }
    }
}

/// A dataset in full: description, citation, ground-truth views, track counts, provenance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "id": "fountain-p11", "name": "Fountain-P11",
    "description": "The fountain in the EPFL courtyard: 9 of the 11 images ...",
    "citation": "C. Strecha et al., CVPR 2008",
    "image_size": [3072, 2048],
    "views": [{"name": "0001",
               "intrinsics": {"fx": 2759.48, "fy": 2764.16, "cx": 1520.69, "cy": 1006.81, "skew": 0.0},
               "rotation": [[0.5822, -0.8130, -0.0001], [-0.0984, -0.0706, 0.9926], [-0.8071, -0.5779, -0.1211]],
               "translation": [-0.2966, -1.4241, -10.3411], "center": [-8.3133, -6.3181, 0.1611]}],
    "track_count": 6484,
    "track_length_histogram": [0, 0, 2946, 1345, 821, 577, 398, 251, 91, 55],
    "provenance": {"source": "Fountain-P11 images and gt_dense_cameras of Strecha et al. 2008",
                   "detector": "SIFT (kornia-imgproc 0.2)", "matching": "Lowe ratio 0.8, mutual check",
                   "verification": "signed Sampson residual under the ground-truth fundamental matrix within 2 px",
                   "tracks": "union-find over the verified matches",
                   "reference_points": "method l2 over every view of the track with the ground-truth cameras",
                   "built_by": "trilab 0.1.0", "report": {"views": 9}},
    "origin": "bundled", "uploaded_at": null
}))]
pub struct DatasetDto {
    pub id: String,
    pub origin: DatasetOrigin,
    /// When it was uploaded (RFC 3339); null for a bundled dataset.
    pub uploaded_at: Option<String>,
    pub name: String,
    /// The scene and what the files hold.
    pub description: String,
    pub citation: String,
    pub image_size: [usize; 2],
    /// The ground-truth cameras, in view order (tracks index views by this order).
    pub views: Vec<DatasetViewDto>,
    pub track_count: usize,
    /// `track_length_histogram[n]`: tracks seen in exactly `n` views.
    pub track_length_histogram: Vec<usize>,
    pub provenance: ProvenanceDto,
}

impl From<&Dataset> for DatasetDto {
    fn from(dataset: &Dataset) -> Self {
        let DatasetSummary {
            id,
            name,
            description,
            citation,
            image_size,
            tracks,
            track_length_histogram,
            provenance,
            ..
        } = dataset.summary();
        Self {
            id,
            origin: DatasetOrigin::Bundled,
            uploaded_at: None,
            name,
            description,
            citation,
            image_size,
            views: dataset
                .info
                .views
                .iter()
                .map(DatasetViewDto::from)
                .collect(),
            track_count: tracks,
            track_length_histogram,
            provenance: provenance.into(),
        }
    }
}

impl DatasetDto {
    /// The listing entry of this dataset.
    pub fn summary(&self) -> DatasetSummaryDto {
        DatasetSummaryDto {
            id: self.id.clone(),
            origin: self.origin,
            uploaded_at: self.uploaded_at.clone(),
            name: self.name.clone(),
            citation: self.citation.clone(),
            view_count: self.views.len(),
            track_count: self.track_count,
            image_size: self.image_size,
            href: format!("/v1/datasets/{}", self.id),
        }
    }
}

impl From<&Dataset> for DatasetSummaryDto {
    fn from(dataset: &Dataset) -> Self {
        Self {
            id: dataset.info.id.clone(),
            origin: DatasetOrigin::Bundled,
            uploaded_at: None,
            name: dataset.info.name.clone(),
            citation: dataset.info.citation.clone(),
            view_count: dataset.cameras.len(),
            track_count: dataset.tracks.len(),
            image_size: dataset.info.image_size,
            href: format!("/v1/datasets/{}", dataset.info.id),
        }
    }
}

/// `POST /v1/datasets`: a dataset as `trilab dataset build` writes it, its `dataset.json`
/// and its `tracks.json` (whose `dataset` is the same id).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "dataset": {
        "format": "trilab-dataset/1", "id": "toy-pair", "name": "Toy pair",
        "description": "two cameras one unit apart looking down +z", "citation": "none",
        "provenance": {"source": "made up", "detector": "none", "matching": "none",
                       "verification": "none", "tracks": "none",
                       "reference_points": "exact", "built_by": "hand", "report": {}},
        "image_size": [100, 80],
        "views": [
            {"name": "left", "intrinsics": {"fx": 100, "fy": 100, "cx": 50, "cy": 40},
             "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
             "translation": [0, 0, 0], "center": [0, 0, 0]},
            {"name": "right", "intrinsics": {"fx": 100, "fy": 100, "cx": 50, "cy": 40},
             "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
             "translation": [-1, 0, 0], "center": [1, 0, 0]}]},
    "tracks": {"format": "trilab-dataset/1", "dataset": "toy-pair",
               "tracks": [{"point": [0.5, 0, 10], "observations": [[0, 55, 40], [1, 45, 40]]}]}
}))]
pub struct DatasetUploadDto {
    pub dataset: DatasetFileDto,
    pub tracks: TracksFileDto,
}

impl JsonBody for DatasetUploadDto {}

/// `dataset.json`: what the dataset is and its ground-truth cameras
/// (`docs/real-data.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DatasetFileDto {
    /// `trilab-dataset/1`.
    pub format: String,
    /// Lowercase letters, digits and `-`, starting and ending with a letter or digit, at
    /// most 64 characters; not the id of another dataset.
    pub id: String,
    pub name: String,
    pub description: String,
    /// Whom to cite when results on it are shown.
    pub citation: String,
    pub provenance: ProvenanceDto,
    /// `[width, height]` in pixels, shared by every view.
    pub image_size: [usize; 2],
    /// The ground-truth cameras, in view order.
    pub views: Vec<DatasetViewDto>,
}

/// `tracks.json`: every track with its reference point and pixel observations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TracksFileDto {
    /// `trilab-dataset/1`.
    pub format: String,
    /// The id of the dataset whose views the observations index.
    pub dataset: String,
    pub tracks: Vec<TrackRecordDto>,
}

/// One track: the reference point and `[view, u, v]` per observing view, views increasing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TrackRecordDto {
    /// Reference 3D point in world coordinates.
    pub point: [f64; 3],
    /// `[view index, u, v]`: the view index into `views`, the pixel in full resolution
    /// (pixel (0, 0) is the centre of the top-left pixel).
    #[schema(value_type = Vec<Vec<f64>>, example = json!([[0, 55.0, 40.0], [1, 45.0, 40.0]]))]
    pub observations: Vec<(usize, f64, f64)>,
}

impl From<ProvenanceDto> for Provenance {
    fn from(p: ProvenanceDto) -> Self {
        Self {
            source: p.source,
            detector: p.detector,
            matching: p.matching,
            verification: p.verification,
            tracks: p.tracks,
            reference_points: p.reference_points,
            built_by: p.built_by,
            report: p.report,
        }
    }
}

impl From<DatasetViewDto> for ViewRecord {
    fn from(v: DatasetViewDto) -> Self {
        let k = v.intrinsics;
        Self {
            name: v.name,
            intrinsics: Intrinsics {
                fx: k.fx,
                fy: k.fy,
                cx: k.cx,
                cy: k.cy,
                skew: k.skew,
            },
            rotation: v.rotation,
            translation: v.translation,
            center: v.center,
        }
    }
}

impl From<DatasetFileDto> for DatasetFile {
    fn from(d: DatasetFileDto) -> Self {
        Self {
            format: d.format,
            id: d.id,
            name: d.name,
            description: d.description,
            citation: d.citation,
            provenance: d.provenance.into(),
            image_size: d.image_size,
            views: d.views.into_iter().map(ViewRecord::from).collect(),
        }
    }
}

impl From<TracksFileDto> for TracksFile {
    fn from(t: TracksFileDto) -> Self {
        Self {
            format: t.format,
            dataset: t.dataset,
            tracks: t
                .tracks
                .into_iter()
                .map(|r| TrackRecord {
                    point: r.point,
                    observations: r.observations,
                })
                .collect(),
        }
    }
}
