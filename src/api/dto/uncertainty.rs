//! The uncertainty fields of cameras and observations and their conversion into
//! the covariances of [`crate::triangulation::View`], with JSON pointers on errors.

use nalgebra::{Matrix2, Matrix6, SMatrix};

use super::camera::CameraDto;
use super::point::{ObservationDto, PointDto};
use crate::api::error::{ApiError, InvalidKind};
use crate::triangulation::noise::{pose_covariance_from_sigmas, validate_covariance};
use crate::triangulation::{BatchUncertainty, Method, Track, TriangulationError};

/// The validated uncertainties of a request: one pose covariance per camera, one pixel
/// covariance per observation of every point (`None`: the library default; see
/// [`crate::triangulation::View`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Uncertainties {
    pub poses: Vec<Option<Matrix6<f64>>>,
    /// Empty when no observation gives one (nothing is allocated per point then).
    pub pixels: Vec<Vec<Option<Matrix2<f64>>>>,
}

impl Uncertainties {
    /// Converts and checks every camera's and observation's uncertainty fields.
    pub fn from_request(cameras: &[CameraDto], points: &[PointDto]) -> Result<Self, ApiError> {
        let poses = cameras
            .iter()
            .enumerate()
            .map(|(i, camera)| pose_covariance(camera, &format!("/cameras/{i}")))
            .collect::<Result<_, _>>()?;
        let given = |o: &ObservationDto| o.pixel_sigma.is_some() || o.pixel_covariance.is_some();
        if !points.iter().flat_map(|p| &p.observations).any(given) {
            return Ok(Self {
                poses,
                pixels: Vec::new(),
            });
        }
        let pixels = points
            .iter()
            .enumerate()
            .map(|(i, point)| {
                point
                    .observations
                    .iter()
                    .enumerate()
                    .map(|(j, o)| {
                        if !given(o) {
                            return Ok(None);
                        }
                        pixel_covariance(
                            o.pixel_sigma,
                            o.pixel_covariance,
                            &format!("/points/{i}/observations/{j}"),
                        )
                    })
                    .collect()
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { poses, pixels })
    }

    /// The uncertainties of the points `first..first + count`, for the library.
    pub fn batch(&self, first: usize, count: usize) -> BatchUncertainty<'_> {
        let end = (first + count).min(self.pixels.len());
        BatchUncertainty {
            pose_covariances: &self.poses,
            pixel_covariances: self.pixels.get(first.min(end)..end).unwrap_or(&[]),
        }
    }

    /// For the `uncertainty` method: no ray may be certain (a singular pixel covariance
    /// with an exact pose would get infinite weight).
    ///
    /// # Errors
    /// The first such observation, pointed at.
    pub fn check_rays(&self, tracks: &[Track], methods: &[Method]) -> Result<(), ApiError> {
        if !methods.contains(&Method::Uncertainty) {
            return Ok(());
        }
        for (i, track) in tracks.iter().enumerate() {
            for (j, observation) in track.observations.iter().enumerate() {
                let exact_pose = self
                    .poses
                    .get(observation.camera)
                    .copied()
                    .flatten()
                    .is_none();
                let pixel = self.pixels.get(i).and_then(|p| p.get(j)).copied().flatten();
                let certain_pixel = pixel.is_some_and(|c| {
                    let det = c.determinant();
                    !(det > 1e-12 * c.trace() * c.trace())
                });
                if exact_pose && certain_pixel {
                    return Err(ApiError::invalid(
                        InvalidKind::Observation,
                        format!("/points/{i}/observations/{j}"),
                        "the uncertainty method needs every ray uncertain: a singular pixel \
                         covariance with an exact camera pose would get infinite weight (give \
                         a pixel sigma > 0 or a pose uncertainty for the camera)",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// For bodies whose observations' uncertainties would not be used (reconstruction tracks):
/// none may be given, rather than be ignored.
///
/// # Errors
/// The first `pixel_sigma` or `pixel_covariance`, pointed at under `base`.
pub fn reject_pixel_uncertainties(points: &[PointDto], base: &str) -> Result<(), ApiError> {
    for (i, point) in points.iter().enumerate() {
        for (j, o) in point.observations.iter().enumerate() {
            let field = match (o.pixel_sigma, o.pixel_covariance) {
                (Some(_), _) => "pixel_sigma",
                (None, Some(_)) => "pixel_covariance",
                (None, None) => continue,
            };
            return Err(ApiError::invalid(
                InvalidKind::Observation,
                format!("{base}/{i}/observations/{j}/{field}"),
                "not used here: the reconstruction weights every observation alike (triangulate \
                 with uncertainties on the estimated cameras with POST /v1/triangulate)",
            ));
        }
    }
    Ok(())
}

/// The pose covariance of a camera: `pose_covariance`, or the isotropic
/// `position_sigma` / `rotation_sigma_deg` (a missing one is 0), or `None` (exact pose).
///
/// # Errors
/// Both forms given, a negative or non-finite sigma, a non-finite, asymmetric or
/// indefinite matrix; the pointer names the field under `base`.
pub fn pose_covariance(camera: &CameraDto, base: &str) -> Result<Option<Matrix6<f64>>, ApiError> {
    let bad = |field: &str, reason: String| {
        ApiError::invalid(InvalidKind::Camera, format!("{base}/{field}"), reason)
    };
    if let Some(rows) = &camera.pose_covariance {
        if camera.position_sigma.is_some() || camera.rotation_sigma_deg.is_some() {
            return Err(bad(
                "pose_covariance",
                "give either pose_covariance or position_sigma / rotation_sigma_deg, not both"
                    .into(),
            ));
        }
        return matrix(rows, base, "pose_covariance", InvalidKind::Camera).map(Some);
    }
    if camera.position_sigma.is_none() && camera.rotation_sigma_deg.is_none() {
        return Ok(None);
    }
    let position = sigma(
        camera.position_sigma,
        base,
        "position_sigma",
        InvalidKind::Camera,
    )?;
    let rotation = sigma(
        camera.rotation_sigma_deg,
        base,
        "rotation_sigma_deg",
        InvalidKind::Camera,
    )?;
    Ok(Some(pose_covariance_from_sigmas(
        position,
        rotation.to_radians(),
    )))
}

/// The pixel covariance of an observation: `pixel_covariance`, `pixel_sigma^2 I`, or
/// `None` (the default 1 px).
///
/// # Errors
/// Both given, a negative or non-finite sigma, an invalid matrix; pointers under `base`.
pub fn pixel_covariance(
    pixel_sigma: Option<f64>,
    covariance: Option<[[f64; 2]; 2]>,
    base: &str,
) -> Result<Option<Matrix2<f64>>, ApiError> {
    match (pixel_sigma, covariance) {
        (Some(_), Some(_)) => Err(ApiError::invalid(
            InvalidKind::Observation,
            format!("{base}/pixel_covariance"),
            "give either pixel_sigma or pixel_covariance, not both",
        )),
        (None, Some(rows)) => {
            matrix(&rows, base, "pixel_covariance", InvalidKind::Observation).map(Some)
        }
        (Some(_), None) => {
            let s = sigma(pixel_sigma, base, "pixel_sigma", InvalidKind::Observation)?;
            Ok(Some(Matrix2::identity() * (s * s)))
        }
        (None, None) => Ok(None),
    }
}

/// A sigma: absent is 0; otherwise finite and >= 0.
fn sigma(value: Option<f64>, base: &str, field: &str, kind: InvalidKind) -> Result<f64, ApiError> {
    let value = value.unwrap_or(0.0);
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ApiError::invalid(
            kind,
            format!("{base}/{field}"),
            format!("must be a finite number >= 0, got {value}"),
        ))
    }
}

/// A row-major covariance, checked finite (pointer at the element), symmetric and positive
/// semi-definite (pointer at the matrix).
fn matrix<const N: usize>(
    rows: &[[f64; N]; N],
    base: &str,
    field: &'static str,
    kind: InvalidKind,
) -> Result<SMatrix<f64, N, N>, ApiError> {
    for (r, row) in rows.iter().enumerate() {
        if let Some(c) = row.iter().position(|x| !x.is_finite()) {
            return Err(ApiError::invalid(
                kind,
                format!("{base}/{field}/{r}/{c}"),
                "not a finite number",
            ));
        }
    }
    let covariance = SMatrix::<f64, N, N>::from_fn(|r, c| rows[r][c]);
    match validate_covariance(&covariance, 0, field) {
        Ok(()) => Ok(covariance),
        Err(TriangulationError::InvalidUncertainty { reason, .. }) => Err(ApiError::invalid(
            kind,
            format!("{base}/{field}"),
            format!("{field} {reason}"),
        )),
        Err(other) => Err(ApiError::invalid(kind, format!("{base}/{field}"), other)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_entries_point_at_the_element() {
        let mut rows = [[0.0; 2]; 2];
        rows[1][0] = f64::NAN;
        let error = pixel_covariance(None, Some(rows), "/points/0/observations/1").unwrap_err();
        assert_eq!(
            error.to_string(),
            "/points/0/observations/1/pixel_covariance/1/0: not a finite number"
        );
        let error = pixel_covariance(Some(f64::INFINITY), None, "/o").unwrap_err();
        assert_eq!(
            error.to_string(),
            "/o/pixel_sigma: must be a finite number >= 0, got inf"
        );
    }

    #[test]
    fn isotropic_sigmas_give_the_library_covariance() {
        let camera: CameraDto = serde_json::from_value(serde_json::json!({
            "projection": [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
            "rotation_sigma_deg": 0.5
        }))
        .unwrap();
        let covariance = pose_covariance(&camera, "/cameras/0").unwrap().unwrap();
        assert_eq!(
            covariance,
            pose_covariance_from_sigmas(0.0, 0.5f64.to_radians())
        );
    }
}
