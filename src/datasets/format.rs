//! trilab's dataset JSON format: cameras in a `dataset.json`, tracks in a `tracks.json`.
//!
//! Both files are plain JSON; rotations are written row by row (`rotation[i][j] = R_ij`),
//! pixels follow trilab's convention (pixel (0, 0) is the centre of the top-left pixel).

use nalgebra::{Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use super::DatasetError;
use crate::geometry::{Camera, Intrinsics, Pose};

/// Version tag of both files.
pub const FORMAT: &str = "trilab-dataset/1";

/// `dataset.json`: what the dataset is, where it came from, and its ground-truth cameras.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// Stable id used by the API and the sweeps (`fountain-p11`).
    pub id: String,
    /// Human-readable name.
    pub name: String,
    /// One paragraph on the scene and what the files hold.
    pub description: String,
    /// Whom to cite when results on it are shown.
    pub citation: String,
    /// How the tracks and reference points were made.
    pub provenance: Provenance,
    /// Image size `[width, height]` in pixels, shared by every view.
    pub image_size: [usize; 2],
    /// The ground-truth cameras, in view order.
    pub views: Vec<ViewRecord>,
}

/// How a dataset was built: sources, rules and thresholds, and what the build measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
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

/// One ground-truth camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewRecord {
    /// Image name in the source dataset (`0001`).
    pub name: String,
    /// Pinhole intrinsics.
    pub intrinsics: Intrinsics,
    /// `cam_from_world` rotation `R`, row by row.
    pub rotation: [[f64; 3]; 3],
    /// `cam_from_world` translation `t` (`x_cam = R X + t`).
    pub translation: [f64; 3],
    /// Camera centre `c = -R^T t` in world coordinates (redundant, for readers).
    pub center: [f64; 3],
}

impl ViewRecord {
    /// The record of a camera.
    pub fn from_camera(name: &str, camera: &Camera) -> Self {
        let pose = camera.cam_from_world();
        let c = camera.center();
        Self {
            name: name.to_string(),
            intrinsics: *camera.intrinsics(),
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| pose.rotation[(i, j)])),
            translation: [pose.translation.x, pose.translation.y, pose.translation.z],
            center: [c.x, c.y, c.z],
        }
    }

    /// The camera of a record, validated.
    pub fn camera(&self) -> Result<Camera, crate::geometry::GeometryError> {
        let rotation = Matrix3::from_fn(|i, j| self.rotation[i][j]);
        let translation = Vector3::from(self.translation);
        Camera::new(self.intrinsics, Pose::new(rotation, translation))
    }
}

/// `tracks.json`: every track with its pixel observations and its reference point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TracksFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// Id of the dataset whose views the observations index.
    pub dataset: String,
    /// The tracks.
    pub tracks: Vec<TrackRecord>,
}

/// One track: the reference point and `[view, u, v]` per observing view (views increasing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackRecord {
    /// Reference 3D point in world coordinates.
    pub point: [f64; 3],
    /// `[view index, u, v]`, the view index into `dataset.json`'s `views`.
    pub observations: Vec<(usize, f64, f64)>,
}

/// What `GET /v1/datasets` and `GET /v1/datasets/{id}` show of a dataset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatasetSummary {
    pub id: String,
    pub name: String,
    pub description: String,
    pub citation: String,
    /// View names, in view order.
    pub views: Vec<String>,
    pub image_size: [usize; 2],
    pub tracks: usize,
    /// `track_length_histogram[n]` = number of tracks seen in `n` views.
    pub track_length_histogram: Vec<usize>,
    pub provenance: Provenance,
}

/// A loaded, validated dataset.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The metadata and camera records as stored.
    pub info: DatasetFile,
    /// Ground-truth cameras, in view order.
    pub cameras: Vec<Camera>,
    /// Tracks, in file order.
    pub tracks: Vec<DatasetTrack>,
}

/// A validated track.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetTrack {
    /// Reference point in world coordinates.
    pub point: Vector3<f64>,
    /// `(view index, pixel)`, views strictly increasing.
    pub observations: Vec<(usize, Vector2<f64>)>,
}

impl DatasetTrack {
    /// The pixel of this track in `view`, if it is seen there.
    pub fn pixel_in(&self, view: usize) -> Option<Vector2<f64>> {
        self.observations
            .binary_search_by_key(&view, |(v, _)| *v)
            .ok()
            .map(|i| self.observations[i].1)
    }
}

impl Dataset {
    /// Parses and validates the two files.
    ///
    /// # Errors
    /// [`DatasetError::Invalid`] naming the field: bad JSON, a wrong format tag or id, an
    /// invalid camera, a track with fewer than two observations, views not strictly
    /// increasing or out of range, a non-finite number, a pixel outside the image.
    pub fn from_json(dataset_json: &str, tracks_json: &str) -> Result<Self, DatasetError> {
        let invalid = |dataset: &str, field: String, reason: String| DatasetError::Invalid {
            dataset: dataset.to_string(),
            field,
            reason,
        };
        let info: DatasetFile = serde_json::from_str(dataset_json)
            .map_err(|e| invalid("dataset.json", "/".into(), e.to_string()))?;
        let id = info.id.clone();
        if info.format != FORMAT {
            return Err(invalid(&id, "/format".into(), format!("expected {FORMAT}")));
        }
        let cameras = info
            .views
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v.camera()
                    .map_err(|e| invalid(&id, format!("/views/{i}"), e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let file: TracksFile = serde_json::from_str(tracks_json)
            .map_err(|e| invalid(&id, "tracks.json".into(), e.to_string()))?;
        if file.format != FORMAT {
            return Err(invalid(
                &id,
                "tracks.json/format".into(),
                format!("expected {FORMAT}"),
            ));
        }
        if file.dataset != id {
            return Err(invalid(
                &id,
                "tracks.json/dataset".into(),
                format!("names dataset {}", file.dataset),
            ));
        }
        let [width, height] = info.image_size.map(|s| s as f64);
        let mut tracks = Vec::with_capacity(file.tracks.len());
        for (t, record) in file.tracks.iter().enumerate() {
            let field = |rest: &str| format!("tracks.json/tracks/{t}{rest}");
            if record.observations.len() < 2 {
                return Err(invalid(
                    &id,
                    field("/observations"),
                    "fewer than 2 views".into(),
                ));
            }
            if !record.point.iter().all(|x| x.is_finite()) {
                return Err(invalid(&id, field("/point"), "not finite".into()));
            }
            let mut observations = Vec::with_capacity(record.observations.len());
            for (o, &(view, u, v)) in record.observations.iter().enumerate() {
                let at = field(&format!("/observations/{o}"));
                if view >= cameras.len() {
                    return Err(invalid(&id, at, format!("view {view} out of range")));
                }
                if observations.last().is_some_and(|(prev, _)| *prev >= view) {
                    return Err(invalid(&id, at, "views not strictly increasing".into()));
                }
                let inside =
                    (-0.5..=width - 0.5).contains(&u) && (-0.5..=height - 0.5).contains(&v);
                if !inside {
                    return Err(invalid(
                        &id,
                        at,
                        format!("pixel ({u}, {v}) outside the image"),
                    ));
                }
                observations.push((view, Vector2::new(u, v)));
            }
            tracks.push(DatasetTrack {
                point: Vector3::from(record.point),
                observations,
            });
        }
        Ok(Self {
            info,
            cameras,
            tracks,
        })
    }

    /// The dataset's description for listings.
    pub fn summary(&self) -> DatasetSummary {
        let mut histogram = vec![0; self.cameras.len() + 1];
        for track in &self.tracks {
            histogram[track.observations.len()] += 1;
        }
        DatasetSummary {
            id: self.info.id.clone(),
            name: self.info.name.clone(),
            description: self.info.description.clone(),
            citation: self.info.citation.clone(),
            views: self.info.views.iter().map(|v| v.name.clone()).collect(),
            image_size: self.info.image_size,
            tracks: self.tracks.len(),
            track_length_histogram: histogram,
            provenance: self.info.provenance.clone(),
        }
    }

    /// Indices of the tracks seen in every one of `views`.
    pub fn tracks_seen_in_all(&self, views: &[usize]) -> Vec<usize> {
        self.tracks
            .iter()
            .enumerate()
            .filter(|(_, t)| views.iter().all(|v| t.pixel_in(*v).is_some()))
            .map(|(i, _)| i)
            .collect()
    }
}

/// `tracks.json` text with one track per line (compact, and diffs stay readable).
///
/// # Errors
/// Only if serialisation fails (it cannot for finite numbers).
pub fn tracks_to_json(file: &TracksFile) -> Result<String, serde_json::Error> {
    let mut out = format!(
        "{{\"format\":{},\"dataset\":{},\"tracks\":[\n",
        serde_json::to_string(&file.format)?,
        serde_json::to_string(&file.dataset)?
    );
    for (i, track) in file.tracks.iter().enumerate() {
        if i > 0 {
            out.push_str(",\n");
        }
        out.push_str(&serde_json::to_string(track)?);
    }
    out.push_str("\n]}\n");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Intrinsics;

    fn files() -> (String, String) {
        let camera = |x: f64| ViewRecord {
            name: format!("v{x}"),
            intrinsics: Intrinsics::new(100.0, 100.0, 50.0, 40.0),
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            translation: [-x, 0.0, 0.0],
            center: [x, 0.0, 0.0],
        };
        let dataset = DatasetFile {
            format: FORMAT.into(),
            id: "toy".into(),
            name: "Toy".into(),
            description: "two cameras".into(),
            citation: "none".into(),
            provenance: Provenance {
                source: "made up".into(),
                detector: "none".into(),
                matching: "none".into(),
                verification: "none".into(),
                tracks: "none".into(),
                reference_points: "exact".into(),
                built_by: "test".into(),
                report: serde_json::Value::Null,
            },
            image_size: [100, 80],
            views: vec![camera(0.0), camera(1.0)],
        };
        let tracks = TracksFile {
            format: FORMAT.into(),
            dataset: "toy".into(),
            tracks: vec![TrackRecord {
                point: [0.5, 0.0, 10.0],
                observations: vec![(0, 55.0, 40.0), (1, 45.0, 40.0)],
            }],
        };
        (
            serde_json::to_string(&dataset).unwrap(),
            tracks_to_json(&tracks).unwrap(),
        )
    }

    #[test]
    fn a_valid_pair_of_files_round_trips() {
        let (dataset, tracks) = files();
        let loaded = Dataset::from_json(&dataset, &tracks).unwrap();
        assert_eq!(loaded.cameras.len(), 2);
        let track = &loaded.tracks[0];
        for (view, pixel) in &track.observations {
            let projected = loaded.cameras[*view].project(&track.point).unwrap();
            assert!((projected - pixel).norm() < 1e-12);
        }
        assert_eq!(loaded.tracks_seen_in_all(&[0, 1]), vec![0]);
        assert_eq!(track.pixel_in(1), Some(Vector2::new(45.0, 40.0)));
        assert_eq!(track.pixel_in(2), None);
    }

    #[test]
    fn invalid_files_name_the_field() {
        let (dataset, tracks) = files();
        let cases = [
            (
                dataset.clone(),
                tracks.replace("[0,55.0,40.0],", ""),
                "dataset toy: tracks.json/tracks/0/observations: fewer than 2 views",
            ),
            (
                dataset.clone(),
                tracks.replace("[1,45.0,40.0]", "[0,45.0,40.0]"),
                "dataset toy: tracks.json/tracks/0/observations/1: views not strictly increasing",
            ),
            (
                dataset.clone(),
                tracks.replace("[1,45.0,40.0]", "[2,45.0,40.0]"),
                "dataset toy: tracks.json/tracks/0/observations/1: view 2 out of range",
            ),
            (
                dataset.clone(),
                tracks.replace("[1,45.0,40.0]", "[1,145.0,40.0]"),
                "dataset toy: tracks.json/tracks/0/observations/1: pixel (145, 40) outside the image",
            ),
            (
                dataset.clone(),
                tracks.replace("\"dataset\":\"toy\"", "\"dataset\":\"other\""),
                "dataset toy: tracks.json/dataset: names dataset other",
            ),
            (
                dataset.replace("[0.0,0.0,1.0]]", "[0.0,0.0,-1.0]]"),
                tracks.clone(),
                "dataset toy: /views/0: not a rotation: det = -1.000",
            ),
        ];
        for (dataset, tracks, expected) in cases {
            let err = Dataset::from_json(&dataset, &tracks).unwrap_err();
            assert_eq!(err.to_string(), expected);
        }
    }
}
