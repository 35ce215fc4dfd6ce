//! [`CameraModel`]: COLMAP's camera models by name and parameter order
//! (`src/colmap/sensor/models.h`) and OpenCV's `distortion` form, projection and
//! unprojection with the model's lens distortion.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Matrix2, Matrix2x3, Vector2, Vector3};

use super::error::{CameraModelError, ProjectionError, UndistortionError};
use super::lens::Lens;
use super::opencv::Decentering;
use super::pinhole::InverseK;
use super::radial::{RadialFactor, ValidField};
use super::{fisheye, opencv, pinhole, radial, thin_prism};
use crate::geometry::Intrinsics;

/// Largest distance in pixels between a pixel and the projection of its undistorted ray.
pub const ROUND_TRIP_TOLERANCE_PX: f64 = 1e-9;

/// COLMAP models that exist but are not implemented here, with COLMAP's ids.
const UNSUPPORTED_COLMAP: [(&str, i64); 8] = [
    ("FOV", 7),
    ("RAD_TAN_THIN_PRISM_FISHEYE", 11),
    ("SIMPLE_DIVISION", 12),
    ("DIVISION", 13),
    ("SIMPLE_FISHEYE", 14),
    ("FISHEYE", 15),
    ("EUCM", 16),
    ("EQUIRECTANGULAR", 17),
];

/// A camera model: COLMAP's ten classic models, and OpenCV's `intrinsics` + `distortion`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CameraModelId {
    SimplePinhole,
    Pinhole,
    SimpleRadial,
    Radial,
    OpenCv,
    OpenCvFisheye,
    FullOpenCv,
    SimpleRadialFisheye,
    RadialFisheye,
    ThinPrismFisheye,
    /// OpenCV's pinhole `K` (with skew) and 4, 5, 8 or 12 distortion coefficients
    /// `k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4]]]`; params `fx, fy, cx, cy, k1, ...`.
    OpenCvDistortion,
}

impl CameraModelId {
    /// COLMAP's models, in COLMAP's id order.
    pub const COLMAP: [Self; 10] = [
        Self::SimplePinhole,
        Self::Pinhole,
        Self::SimpleRadial,
        Self::Radial,
        Self::OpenCv,
        Self::OpenCvFisheye,
        Self::FullOpenCv,
        Self::SimpleRadialFisheye,
        Self::RadialFisheye,
        Self::ThinPrismFisheye,
    ];

    /// COLMAP's name (`"OPENCV"`), or `"opencv distortion"` for OpenCV's form.
    pub const fn name(self) -> &'static str {
        match self {
            Self::SimplePinhole => "SIMPLE_PINHOLE",
            Self::Pinhole => "PINHOLE",
            Self::SimpleRadial => "SIMPLE_RADIAL",
            Self::Radial => "RADIAL",
            Self::OpenCv => "OPENCV",
            Self::OpenCvFisheye => "OPENCV_FISHEYE",
            Self::FullOpenCv => "FULL_OPENCV",
            Self::SimpleRadialFisheye => "SIMPLE_RADIAL_FISHEYE",
            Self::RadialFisheye => "RADIAL_FISHEYE",
            Self::ThinPrismFisheye => "THIN_PRISM_FISHEYE",
            Self::OpenCvDistortion => "opencv distortion",
        }
    }

    /// COLMAP's numeric model id (cameras.bin), `None` for OpenCV's form.
    pub const fn colmap_id(self) -> Option<i64> {
        match self {
            Self::SimplePinhole => Some(0),
            Self::Pinhole => Some(1),
            Self::SimpleRadial => Some(2),
            Self::Radial => Some(3),
            Self::OpenCv => Some(4),
            Self::OpenCvFisheye => Some(5),
            Self::FullOpenCv => Some(6),
            Self::SimpleRadialFisheye => Some(8),
            Self::RadialFisheye => Some(9),
            Self::ThinPrismFisheye => Some(10),
            Self::OpenCvDistortion => None,
        }
    }

    /// The model of a COLMAP name (exact, upper case as COLMAP writes it).
    ///
    /// # Errors
    /// A COLMAP model not implemented here, or an unknown name.
    pub fn from_colmap_name(name: &str) -> Result<Self, CameraModelError> {
        if let Some(id) = Self::COLMAP.into_iter().find(|id| id.name() == name) {
            return Ok(id);
        }
        match UNSUPPORTED_COLMAP.iter().find(|(n, _)| *n == name) {
            Some((name, _)) => Err(CameraModelError::UnsupportedModel { name }),
            None => Err(CameraModelError::UnknownModel {
                name: name.to_owned(),
            }),
        }
    }

    /// The model of a COLMAP numeric id (cameras.bin).
    ///
    /// # Errors
    /// A COLMAP model not implemented here, or an unknown id.
    pub fn from_colmap_id(id: i64) -> Result<Self, CameraModelError> {
        if let Some(model) = Self::COLMAP.into_iter().find(|m| m.colmap_id() == Some(id)) {
            return Ok(model);
        }
        match UNSUPPORTED_COLMAP.iter().find(|(_, i)| *i == id) {
            Some((name, _)) => Err(CameraModelError::UnsupportedModel { name }),
            None => Err(CameraModelError::UnknownModelId { id }),
        }
    }

    /// Parameter names in order; for OpenCV's form all 16 (`fx, fy, cx, cy` and 12
    /// coefficients), of which a model uses the first 8, 9, 12 or 16.
    pub const fn param_names(self) -> &'static [&'static str] {
        match self {
            Self::SimplePinhole => pinhole::SIMPLE_PINHOLE_PARAMS,
            Self::Pinhole => pinhole::PINHOLE_PARAMS,
            Self::SimpleRadial => radial::SIMPLE_RADIAL_PARAMS,
            Self::Radial => radial::RADIAL_PARAMS,
            Self::OpenCv => opencv::OPENCV_PARAMS,
            Self::OpenCvFisheye => fisheye::OPENCV_FISHEYE_PARAMS,
            Self::FullOpenCv => opencv::FULL_OPENCV_PARAMS,
            Self::SimpleRadialFisheye => fisheye::SIMPLE_RADIAL_FISHEYE_PARAMS,
            Self::RadialFisheye => fisheye::RADIAL_FISHEYE_PARAMS,
            Self::ThinPrismFisheye => thin_prism::THIN_PRISM_FISHEYE_PARAMS,
            Self::OpenCvDistortion => OPENCV_DISTORTION_PARAMS,
        }
    }

    /// Number of focal length params (1: `f`, 2: `fx, fy`).
    const fn focal_count(self) -> usize {
        match self {
            Self::SimplePinhole
            | Self::SimpleRadial
            | Self::Radial
            | Self::SimpleRadialFisheye
            | Self::RadialFisheye => 1,
            _ => 2,
        }
    }

    /// True for the equidistant fisheye models.
    pub const fn is_fisheye(self) -> bool {
        matches!(
            self,
            Self::OpenCvFisheye
                | Self::SimpleRadialFisheye
                | Self::RadialFisheye
                | Self::ThinPrismFisheye
        )
    }
}

const OPENCV_DISTORTION_PARAMS: &[&str] = &[
    "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1", "s2", "s3", "s4",
];

/// Most params of any model (OpenCV's form with 12 coefficients).
const MAX_PARAMS: usize = 16;

/// The undistortion's start table covers the image's corners times this factor.
const IMAGE_MARGIN: f64 = 1.25;

/// The largest distorted normalised radius of the image's corners (pixel coordinates of the
/// params: `[0, width] x [0, height]`); without a size, an image centred on the principal
/// point, `[0, 2 cx] x [0, 2 cy]`.
fn image_radius(k: &Intrinsics, image_size: Option<(u64, u64)>) -> f64 {
    let (w, h) = match image_size {
        Some((w, h)) => (w as f64, h as f64),
        None => (2.0 * k.cx.abs(), 2.0 * k.cy.abs()),
    };
    let corners = [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h)];
    let inverse_k = InverseK::new(k);
    let radius = corners
        .iter()
        .map(|&(u, v)| inverse_k.normalized_from_img(&Vector2::new(u, v)).norm())
        .fold(0.0, f64::max);
    if radius > 0.0 { radius } else { 1.0 }
}

/// How a point in camera coordinates becomes the ideal (undistorted) image point `m`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Projection {
    /// `m = (x / z, y / z)`, `z > 0`.
    Perspective,
    /// `m = theta (x, y) / r`, `theta = atan2(r, z)` (see `fisheye.rs`).
    Equidistant,
}

/// A camera's intrinsic model: `pixel = K distort(ideal(point_in_cam))`.
///
/// Built from COLMAP's model name and params ([`CameraModel::from_colmap`], parameter orders
/// of COLMAP's `src/colmap/sensor/models.h`) or from OpenCV's `K` and distortion vector
/// ([`CameraModel::from_opencv`]). Pixel coordinates are those of the params: the model
/// does not shift COLMAP's (0.5 at the centre of the top-left pixel) to trilab's (0 there);
/// observations and principal point from the same source give the same rays.
///
/// Every model is one-to-one only up to the first fold of its radial distortion (and 180
/// degrees off axis for fisheye models): its valid field. Projection outside it and
/// unprojection of pixels it does not reach are errors, never a pixel or ray on the
/// folded-over sheet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    id: CameraModelId,
    params: [f64; MAX_PARAMS],
    param_count: usize,
    image_size: Option<(u64, u64)>,
    intrinsics: Intrinsics,
    inverse_k: InverseK,
    projection: Projection,
    lens: Option<Lens>,
    field: ValidField,
}

impl CameraModel {
    /// A COLMAP camera: model name (`"OPENCV"`), params in COLMAP's order, image size.
    ///
    /// # Errors
    /// An unknown or unsupported model (the message lists the supported ones), a wrong
    /// param count (`"OPENCV takes 8 params (fx, fy, cx, cy, k1, k2, p1, p2), got 5"`), a
    /// non-finite param, a non-positive focal length, a zero width or height.
    pub fn from_colmap(
        name: &str,
        params: &[f64],
        width: u64,
        height: u64,
    ) -> Result<Self, CameraModelError> {
        Self::new(
            CameraModelId::from_colmap_name(name)?,
            params,
            width,
            height,
        )
    }

    /// [`CameraModel::from_colmap`] by model id (OpenCV's form takes its params
    /// `fx, fy, cx, cy` and 4, 5, 8 or 12 coefficients).
    ///
    /// # Errors
    /// As [`CameraModel::from_colmap`].
    pub fn new(
        id: CameraModelId,
        params: &[f64],
        width: u64,
        height: u64,
    ) -> Result<Self, CameraModelError> {
        if width == 0 || height == 0 {
            return Err(CameraModelError::EmptyImage { width, height });
        }
        Self::build(id, params, 0.0, Some((width, height)))
    }

    /// OpenCV's camera: `K` (skew allowed, applied after distortion as in
    /// `pixel = K [x_d, y_d, 1]`) and the distortion vector `k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2
    /// s3 s4]]]` in OpenCV's order (calib3d's rational and thin prism model). No image size.
    ///
    /// # Errors
    /// A length other than 4, 5, 8 or 12; non-finite numbers; non-positive focal lengths.
    pub fn from_opencv(
        intrinsics: Intrinsics,
        distortion: &[f64],
    ) -> Result<Self, CameraModelError> {
        if !opencv::DISTORTION_LENGTHS.contains(&distortion.len()) {
            return Err(CameraModelError::DistortionCount {
                got: distortion.len(),
            });
        }
        let mut params = [0.0; MAX_PARAMS];
        params[..4].copy_from_slice(&[intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy]);
        params[4..4 + distortion.len()].copy_from_slice(distortion);
        Self::build(
            CameraModelId::OpenCvDistortion,
            &params[..4 + distortion.len()],
            intrinsics.skew,
            None,
        )
        .map_err(|e| match e {
            // Point at the distortion vector, not the combined params.
            CameraModelError::NonFiniteParam { model, index, name } if index >= 4 => {
                CameraModelError::NonFiniteParam {
                    model,
                    index: index - 4,
                    name,
                }
            }
            other => other,
        })
    }

    /// A distortion-free perspective camera of `K` (the exact path).
    ///
    /// # Errors
    /// Non-finite numbers, non-positive focal lengths.
    pub fn from_intrinsics(intrinsics: Intrinsics) -> Result<Self, CameraModelError> {
        Self::from_opencv(intrinsics, &[0.0; 4])
    }

    fn build(
        id: CameraModelId,
        params: &[f64],
        skew: f64,
        image_size: Option<(u64, u64)>,
    ) -> Result<Self, CameraModelError> {
        let names = id.param_names();
        let expected_ok = match id {
            CameraModelId::OpenCvDistortion => {
                opencv::DISTORTION_LENGTHS.contains(&(params.len().wrapping_sub(4)))
            }
            _ => params.len() == names.len(),
        };
        if !expected_ok {
            if id == CameraModelId::OpenCvDistortion {
                return Err(CameraModelError::DistortionCount {
                    got: params.len().saturating_sub(4),
                });
            }
            return Err(CameraModelError::ParamCount {
                model: id.name(),
                expected: names.len(),
                names,
                got: params.len(),
            });
        }
        if let Some(index) = params.iter().position(|p| !p.is_finite()) {
            return Err(CameraModelError::NonFiniteParam {
                model: id.name(),
                index,
                name: names[index],
            });
        }
        if !skew.is_finite() {
            return Err(CameraModelError::NonFiniteSkew {
                model: id.name(),
                value: skew,
            });
        }
        if let Some(index) = (0..id.focal_count()).find(|&i| !(params[i] > 0.0)) {
            return Err(CameraModelError::NonPositiveFocal {
                model: id.name(),
                index,
                name: names[index],
                value: params[index],
            });
        }
        let (mut intrinsics, extra) = if id.focal_count() == 1 {
            (pinhole::one_focal(params), &params[3..])
        } else {
            (pinhole::two_focal(params), &params[4..])
        };
        intrinsics.skew = skew;
        let (radial, decentering): (RadialFactor, Option<Decentering>) = match id {
            CameraModelId::SimplePinhole | CameraModelId::Pinhole => {
                (RadialFactor::polynomial([0.0; 4]), None)
            }
            CameraModelId::SimpleRadial | CameraModelId::Radial => {
                (radial::radial_factor(extra), None)
            }
            CameraModelId::OpenCv | CameraModelId::FullOpenCv | CameraModelId::OpenCvDistortion => {
                opencv::distortion(extra)
            }
            CameraModelId::OpenCvFisheye
            | CameraModelId::SimpleRadialFisheye
            | CameraModelId::RadialFisheye => (fisheye::radial_factor(extra), None),
            CameraModelId::ThinPrismFisheye => thin_prism::distortion(extra),
        };
        let (projection, rho_cap) = if id.is_fisheye() {
            (Projection::Equidistant, PI * PI)
        } else {
            (Projection::Perspective, f64::INFINITY)
        };
        let mut stored = [0.0; MAX_PARAMS];
        stored[..params.len()].copy_from_slice(params);
        let field = radial.valid_field(rho_cap);
        let max_distorted_radius = image_radius(&intrinsics, image_size) * IMAGE_MARGIN;
        Ok(Self {
            id,
            params: stored,
            param_count: params.len(),
            image_size,
            intrinsics,
            inverse_k: InverseK::new(&intrinsics),
            projection,
            lens: Lens::new(radial, decentering, &field, max_distorted_radius),
            field,
        })
    }

    pub fn id(&self) -> CameraModelId {
        self.id
    }

    /// The params as given (COLMAP's order; OpenCV's form: `fx, fy, cx, cy, k1, ...`).
    pub fn params(&self) -> &[f64] {
        &self.params[..self.param_count]
    }

    /// `(width, height)` for COLMAP models, `None` for OpenCV's form.
    pub fn image_size(&self) -> Option<(u64, u64)> {
        self.image_size
    }

    /// The pinhole part `K`: focal lengths, principal point, skew (zero for COLMAP models).
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// True when the model is `K` alone (perspective, no distortion): pixels and
    /// normalised points are related exactly by `K`.
    pub fn is_pinhole(&self) -> bool {
        self.lens.is_none() && self.projection == Projection::Perspective
    }

    /// Largest angle off the optical axis, in radians, that the model images one-to-one
    /// (exclusive; `pi / 2` for perspective models without a radial fold).
    pub fn max_field_angle(&self) -> f64 {
        match self.projection {
            Projection::Perspective => self.field.rho.sqrt().atan(),
            Projection::Equidistant => self.field.rho.sqrt(),
        }
    }

    /// The pixel of a point in camera coordinates (any scale).
    ///
    /// # Errors
    /// [`ProjectionError::NotInFront`] for `z <= 0` with a perspective model (fisheye
    /// models image directions beyond 90 degrees), [`ProjectionError::OutsideValidField`]
    /// beyond the model's valid field, [`ProjectionError::NonFinite`].
    #[inline]
    pub fn img_from_cam(
        &self,
        point_in_cam: &Vector3<f64>,
    ) -> Result<Vector2<f64>, ProjectionError> {
        if !point_in_cam.iter().all(|c| c.is_finite()) {
            return Err(ProjectionError::NonFinite);
        }
        let ideal = match self.projection {
            Projection::Perspective => {
                if !(point_in_cam.z > 0.0) {
                    return Err(ProjectionError::NotInFront);
                }
                Vector2::new(
                    point_in_cam.x / point_in_cam.z,
                    point_in_cam.y / point_in_cam.z,
                )
            }
            Projection::Equidistant => {
                fisheye::ideal_from_cam(point_in_cam).ok_or(ProjectionError::NotInFront)?
            }
        };
        self.img_from_ideal(&ideal)
    }

    /// [`CameraModel::img_from_cam`] and its Jacobian `d pixel / d point_in_cam` (2x3), for
    /// Gauss-Newton and Levenberg-Marquardt on the distorted image.
    ///
    /// # Errors
    /// As [`CameraModel::img_from_cam`].
    #[inline]
    pub fn img_from_cam_with_jacobian(
        &self,
        point_in_cam: &Vector3<f64>,
    ) -> Result<(Vector2<f64>, Matrix2x3<f64>), ProjectionError> {
        if !point_in_cam.iter().all(|c| c.is_finite()) {
            return Err(ProjectionError::NonFinite);
        }
        let (ideal, ideal_jacobian) = match self.projection {
            Projection::Perspective => {
                let (x, y, z) = (point_in_cam.x, point_in_cam.y, point_in_cam.z);
                if !(z > 0.0) {
                    return Err(ProjectionError::NotInFront);
                }
                let inv_z = 1.0 / z;
                // As in `img_from_cam`, so both give the same pixel.
                let (mx, my) = (x / z, y / z);
                let jacobian = Matrix2x3::new(inv_z, 0.0, -mx * inv_z, 0.0, inv_z, -my * inv_z);
                (Vector2::new(mx, my), jacobian)
            }
            Projection::Equidistant => fisheye::ideal_from_cam_with_jacobian(point_in_cam)
                .ok_or(ProjectionError::NotInFront)?,
        };
        self.check_field(ideal.norm_squared())?;
        let (distorted, lens_jacobian) = match &self.lens {
            None => (ideal, Matrix2::identity()),
            Some(lens) => lens.distort_with_jacobian(&ideal),
        };
        let k = &self.intrinsics;
        let pixel = pinhole::img_from_normalized(k, &distorted);
        let k_jacobian = Matrix2::new(k.fx, k.skew, 0.0, k.fy);
        let jacobian = k_jacobian * lens_jacobian * ideal_jacobian;
        if pixel.iter().chain(jacobian.iter()).all(|v| v.is_finite()) {
            Ok((pixel, jacobian))
        } else {
            Err(ProjectionError::NonFinite)
        }
    }

    /// The pixel of a normalised image point `(x / z, y / z)` (the point `(x, y, 1)`).
    ///
    /// # Errors
    /// As [`CameraModel::img_from_cam`].
    #[inline]
    pub fn img_from_normalized(
        &self,
        point_normalized: &Vector2<f64>,
    ) -> Result<Vector2<f64>, ProjectionError> {
        self.img_from_cam(&Vector3::new(point_normalized.x, point_normalized.y, 1.0))
    }

    /// `Ok` when an ideal point with squared radius `rho` lies inside the valid field.
    #[inline]
    fn check_field(&self, rho: f64) -> Result<(), ProjectionError> {
        if rho < self.field.rho {
            Ok(())
        } else if rho.is_finite() {
            Err(ProjectionError::OutsideValidField)
        } else {
            Err(ProjectionError::NonFinite)
        }
    }

    #[inline]
    fn img_from_ideal(&self, ideal: &Vector2<f64>) -> Result<Vector2<f64>, ProjectionError> {
        self.check_field(ideal.norm_squared())?;
        let distorted = match &self.lens {
            None => *ideal,
            Some(lens) => lens.distort(ideal),
        };
        let pixel = pinhole::img_from_normalized(&self.intrinsics, &distorted);
        if pixel.x.is_finite() && pixel.y.is_finite() {
            Ok(pixel)
        } else {
            Err(ProjectionError::NonFinite)
        }
    }

    /// The unit bearing in camera coordinates of a pixel's ray.
    ///
    /// Pinhole models take the exact path `normalize(K^-1 [u, v, 1])`; distorted models
    /// undistort iteratively (see `lens.rs`) and check the round trip: the pixel of the
    /// returned ray is within [`ROUND_TRIP_TOLERANCE_PX`] of `pixel`.
    ///
    /// # Errors
    /// A non-finite pixel, a pixel outside the image of the valid field, no convergence, a
    /// fold, a failed round trip: the observation status `undistortion_failed`.
    #[inline]
    pub fn cam_from_img(&self, pixel: &Vector2<f64>) -> Result<Vector3<f64>, UndistortionError> {
        let ideal = self.ideal_from_img(pixel)?;
        Ok(match self.projection {
            Projection::Perspective => {
                let inverse_norm = 1.0 / (ideal.norm_squared() + 1.0).sqrt();
                Vector3::new(ideal.x, ideal.y, 1.0) * inverse_norm
            }
            Projection::Equidistant => fisheye::bearing_from_ideal(&ideal),
        })
    }

    /// The normalised image point `(x / z, y / z)` of a pixel's ray (COLMAP's
    /// `CamFromImg`).
    ///
    /// # Errors
    /// As [`CameraModel::cam_from_img`], and [`UndistortionError::NotInFront`] for a
    /// fisheye ray at 90 degrees or more off axis.
    #[inline]
    pub fn normalized_from_img(
        &self,
        pixel: &Vector2<f64>,
    ) -> Result<Vector2<f64>, UndistortionError> {
        let ideal = self.ideal_from_img(pixel)?;
        match self.projection {
            Projection::Perspective => Ok(ideal),
            Projection::Equidistant => {
                let theta = ideal.norm();
                if theta < FRAC_PI_2 {
                    Ok(ideal * fisheye::normalized_scale(theta))
                } else {
                    Err(UndistortionError::NotInFront)
                }
            }
        }
    }

    /// The pixel the same ray has in the distortion-free camera [`CameraModel::intrinsics`]:
    /// `K [normalized_from_img(pixel), 1]`, for code that works with pinhole pixels.
    ///
    /// # Errors
    /// As [`CameraModel::normalized_from_img`].
    #[inline]
    pub fn undistort_pixel(&self, pixel: &Vector2<f64>) -> Result<Vector2<f64>, UndistortionError> {
        if self.is_pinhole() {
            return if pixel.x.is_finite() && pixel.y.is_finite() {
                Ok(*pixel)
            } else {
                Err(UndistortionError::NonFinitePixel)
            };
        }
        let normalized = self.normalized_from_img(pixel)?;
        Ok(pinhole::img_from_normalized(&self.intrinsics, &normalized))
    }

    /// The ideal image point of a pixel: undistorted, round trip checked.
    #[inline]
    fn ideal_from_img(&self, pixel: &Vector2<f64>) -> Result<Vector2<f64>, UndistortionError> {
        if !(pixel.x.is_finite() && pixel.y.is_finite()) {
            return Err(UndistortionError::NonFinitePixel);
        }
        let distorted = self.inverse_k.normalized_from_img(pixel);
        let Some(lens) = &self.lens else {
            if self.projection == Projection::Equidistant
                && !(distorted.norm_squared() < self.field.rho)
            {
                return Err(UndistortionError::OutsideValidField {
                    distorted_radius: distorted.norm(),
                    max_distorted_radius: self.field.distorted_radius,
                });
            }
            return Ok(distorted);
        };
        let ideal = lens.undistort(&distorted, &self.field)?;
        let back = pinhole::img_from_normalized(&self.intrinsics, &lens.distort(&ideal));
        let residual_squared = (back - pixel).norm_squared();
        if residual_squared <= ROUND_TRIP_TOLERANCE_PX * ROUND_TRIP_TOLERANCE_PX {
            Ok(ideal)
        } else {
            Err(UndistortionError::RoundTrip {
                residual_px: residual_squared.sqrt(),
            })
        }
    }
}
