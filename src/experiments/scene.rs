//! The paper's camera rigs and point regions, and custom ones, as serde specs.

use nalgebra::{Matrix3, Vector2, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::SpecError;
use crate::geometry::{Camera, Intrinsics, Pose};

/// Intrinsics of every synthetic experiment: `K = [[300, 0, 320], [0, 300, 240], [0, 0, 1]]`
/// (paper eq. (K); the sensitivity experiments use it too, see docs/experiments.md).
pub const PAPER_INTRINSICS: IntrinsicsSpec = IntrinsicsSpec {
    fx: 300.0,
    fy: 300.0,
    cx: 320.0,
    cy: 240.0,
    skew: 0.0,
};

/// Image size of every synthetic experiment, `[width, height]` in pixels.
pub const PAPER_IMAGE_SIZE: [u32; 2] = [640, 480];

/// A set of cameras: one of the paper's, or cameras given explicitly.
///
/// JSON: `"conf1"`, `"conf2"`, `"conf3"` (the sensitivity configurations), `"two_camera"`,
/// `"three_camera"` (the full-reconstruction rigs of figs 6 and 9), or
/// `{"custom": {"name": ..., "cameras": [...]}}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Rig {
    /// `c1 = [-5, -1, 0]`, `c2 = [-5, 1, 0]`, both pointing at the origin.
    Conf1,
    /// `c1 = [-12, 0, 0]`, `c2 = [-2, 0, 0]`, both pointing at the origin.
    Conf2,
    /// `c1 = [-10, 2, -1]`, `c2 = [-5, -2, 1]`, both optical axes along world +x.
    Conf3,
    /// `c1 = [-7, 3, 0]`, `c2 = [-10, -3, 1]`, both pointing at the origin (fig 6).
    TwoCamera,
    /// The two-camera rig plus `c3 = [-8, 0, -2]`, pointing at the origin (fig 9).
    ThreeCamera,
    /// Cameras given explicitly.
    Custom(CustomRig),
}

/// Explicit cameras with a name used to label the series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct CustomRig {
    pub name: String,
    /// Two or more cameras.
    pub cameras: Vec<CameraSpec>,
}

/// One camera: its centre and either a look-at target or a `cam_from_world` rotation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Camera centre in world coordinates.
    pub center: [f64; 3],
    /// A point on the optical axis; the image rows then point as close to world -z as
    /// possible. Exactly one of `target` and `rotation`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<[f64; 3]>,
    /// The `cam_from_world` rotation, as three rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<[[f64; 3]; 3]>,
    /// Default: the paper's `K` (fx = fy = 300, cx = 320, cy = 240).
    #[serde(default = "paper_intrinsics")]
    pub intrinsics: IntrinsicsSpec,
    /// `[width, height]` in pixels; default `[640, 480]`.
    #[serde(default = "paper_image_size")]
    pub image_size: [u32; 2],
}

/// Pinhole intrinsics in pixels: `K = [[fx, skew, cx], [0, fy, cy], [0, 0, 1]]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct IntrinsicsSpec {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    #[serde(default)]
    pub skew: f64,
}

fn paper_intrinsics() -> IntrinsicsSpec {
    PAPER_INTRINSICS
}

fn paper_image_size() -> [u32; 2] {
    PAPER_IMAGE_SIZE
}

/// A camera of a rig with its image size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigCamera {
    pub camera: Camera,
    pub width: f64,
    pub height: f64,
}

impl RigCamera {
    /// The pixel of a point when it is in front of the camera and inside the image
    /// (`u` in `[-0.5, width - 0.5]`, `v` likewise).
    pub fn observe(&self, point: &Vector3<f64>) -> Option<Vector2<f64>> {
        let pixel = self.camera.project(point)?;
        let inside = (-0.5..=self.width - 0.5).contains(&pixel.x)
            && (-0.5..=self.height - 0.5).contains(&pixel.y);
        inside.then_some(pixel)
    }
}

impl Rig {
    /// The label of the rig in results and figures (`conf1`, ..., or the custom name).
    pub fn name(&self) -> String {
        match self {
            Rig::Conf1 => "conf1".into(),
            Rig::Conf2 => "conf2".into(),
            Rig::Conf3 => "conf3".into(),
            Rig::TwoCamera => "two_camera".into(),
            Rig::ThreeCamera => "three_camera".into(),
            Rig::Custom(custom) => custom.name.clone(),
        }
    }

    /// The camera specs of the rig (the paper's written out).
    pub fn camera_specs(&self) -> Vec<CameraSpec> {
        let at_origin = |c: [f64; 3]| CameraSpec::looking_at(c, [0.0; 3]);
        let along_x = |c: [f64; 3]| CameraSpec::looking_at(c, [c[0] + 1.0, c[1], c[2]]);
        match self {
            Rig::Conf1 => vec![at_origin([-5.0, -1.0, 0.0]), at_origin([-5.0, 1.0, 0.0])],
            Rig::Conf2 => vec![at_origin([-12.0, 0.0, 0.0]), at_origin([-2.0, 0.0, 0.0])],
            Rig::Conf3 => vec![along_x([-10.0, 2.0, -1.0]), along_x([-5.0, -2.0, 1.0])],
            Rig::TwoCamera => vec![at_origin([-7.0, 3.0, 0.0]), at_origin([-10.0, -3.0, 1.0])],
            Rig::ThreeCamera => vec![
                at_origin([-7.0, 3.0, 0.0]),
                at_origin([-10.0, -3.0, 1.0]),
                at_origin([-8.0, 0.0, -2.0]),
            ],
            Rig::Custom(custom) => custom.cameras.clone(),
        }
    }

    /// Number of cameras.
    pub fn len(&self) -> usize {
        match self {
            Rig::Custom(custom) => custom.cameras.len(),
            Rig::ThreeCamera => 3,
            _ => 2,
        }
    }

    /// Always false: a valid rig has two or more cameras (clippy's `len` companion).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Builds and validates the cameras.
    ///
    /// # Errors
    /// A [`SpecError`] whose pointer is relative to the rig (`/custom/cameras/1/rotation`).
    pub fn cameras(&self) -> Result<Vec<RigCamera>, SpecError> {
        if let Rig::Custom(custom) = self {
            if custom.name.trim().is_empty() {
                return Err(SpecError::new("/custom/name", "must not be empty"));
            }
            if custom.cameras.len() < 2 {
                return Err(SpecError::new(
                    "/custom/cameras",
                    format!("needs 2 or more cameras, got {}", custom.cameras.len()),
                ));
            }
        }
        self.camera_specs()
            .iter()
            .enumerate()
            .map(|(i, spec)| {
                spec.build()
                    .map_err(|e| e.under(&format!("/custom/cameras/{i}")))
            })
            .collect()
    }
}

impl CameraSpec {
    /// A camera with the paper's intrinsics and image size looking at `target`.
    pub fn looking_at(center: [f64; 3], target: [f64; 3]) -> Self {
        Self {
            center,
            target: Some(target),
            rotation: None,
            intrinsics: PAPER_INTRINSICS,
            image_size: PAPER_IMAGE_SIZE,
        }
    }

    /// Builds the camera; pointers in errors are relative to this camera.
    pub fn build(&self) -> Result<RigCamera, SpecError> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&self.center) {
            return Err(SpecError::new("/center", "must be finite numbers"));
        }
        let IntrinsicsSpec {
            fx,
            fy,
            cx,
            cy,
            skew,
        } = self.intrinsics;
        let intrinsics = Intrinsics {
            fx,
            fy,
            cx,
            cy,
            skew,
        };
        intrinsics
            .validate()
            .map_err(|e| SpecError::new("/intrinsics", e.to_string()))?;
        let [width, height] = self.image_size;
        if width == 0 || height == 0 {
            return Err(SpecError::new(
                "/image_size",
                format!("must be positive, got [{width}, {height}]"),
            ));
        }
        let center = Vector3::from(self.center);
        let camera = match (self.target, self.rotation) {
            (Some(target), None) => {
                if !finite(&target) {
                    return Err(SpecError::new("/target", "must be finite numbers"));
                }
                Camera::look_at(intrinsics, center, Vector3::from(target), Vector3::z())
                    .map_err(|e| SpecError::new("/target", e.to_string()))?
            }
            (None, Some(rows)) => {
                let rotation = Matrix3::from_fn(|r, c| rows[r][c]);
                Camera::new(intrinsics, Pose::from_center(rotation, center))
                    .map_err(|e| SpecError::new("/rotation", e.to_string()))?
            }
            (Some(_), Some(_)) => {
                return Err(SpecError::new(
                    "/rotation",
                    "give exactly one of target and rotation, got both",
                ));
            }
            (None, None) => {
                return Err(SpecError::new(
                    "/target",
                    "give exactly one of target and rotation, got neither",
                ));
            }
        };
        Ok(RigCamera {
            camera,
            width: f64::from(width),
            height: f64::from(height),
        })
    }
}

/// Where the random points are drawn (uniformly).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum Region {
    /// The ball of `radius` around `center`.
    Ball { center: [f64; 3], radius: f64 },
    /// The axis-aligned box of extents `size` (along x, y, z) centred at `center`.
    Box { center: [f64; 3], size: [f64; 3] },
}

impl Region {
    /// The sensitivity experiments' ball: diameter 0.5 centred at the origin.
    pub const PAPER_BALL: Region = Region::Ball {
        center: [0.0; 3],
        radius: 0.25,
    };

    /// The full-reconstruction box: 3 x 8 x 6 centred at the origin.
    pub const PAPER_BOX: Region = Region::Box {
        center: [0.0; 3],
        size: [3.0, 8.0, 6.0],
    };

    pub fn center(&self) -> Vector3<f64> {
        match self {
            Region::Ball { center, .. } | Region::Box { center, .. } => Vector3::from(*center),
        }
    }

    /// Checks finite numbers and positive extents; pointers relative to the region.
    pub fn validate(&self) -> Result<(), SpecError> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let center = match self {
            Region::Ball { center, radius } => {
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(SpecError::new(
                        "/radius",
                        format!("must be a finite number > 0, got {radius}"),
                    ));
                }
                center
            }
            Region::Box { center, size } => {
                if let Some(axis) = size.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
                    return Err(SpecError::new(
                        format!("/size/{axis}"),
                        format!("must be a finite number > 0, got {}", size[axis]),
                    ));
                }
                center
            }
        };
        if !finite(center) {
            return Err(SpecError::new("/center", "must be finite numbers"));
        }
        Ok(())
    }

    /// One point drawn uniformly from the region (the ball by rejection from its cube).
    pub fn sample(&self, rng: &mut ChaCha8Rng) -> Vector3<f64> {
        match self {
            Region::Ball { center, radius } => loop {
                let p = Vector3::from_fn(|_, _| rng.random_range(-1.0..=1.0));
                if p.norm_squared() <= 1.0 {
                    break Vector3::from(*center) + p * *radius;
                }
            },
            Region::Box { center, size } => {
                Vector3::from_fn(|i, _| center[i] + size[i] * (rng.random::<f64>() - 0.5))
            }
        }
    }

    /// The 8 corners of a box region (the ball's bounding cube for a ball), in the order
    /// of the bits of the index (bit 0: x, bit 1: y, bit 2: z).
    pub fn corners(&self) -> [Vector3<f64>; 8] {
        let half = match self {
            Region::Ball { radius, .. } => Vector3::repeat(*radius),
            Region::Box { size, .. } => Vector3::from(*size) / 2.0,
        };
        let c = self.center();
        std::array::from_fn(|i| {
            let sign = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
            c + Vector3::new(sign(0) * half.x, sign(1) * half.y, sign(2) * half.z)
        })
    }
}

/// Draws a point of the region seen by every camera (in front, inside the image),
/// redrawing up to `MAX_DRAWS` times.
pub fn sample_visible(
    region: &Region,
    cameras: &[RigCamera],
    rng: &mut ChaCha8Rng,
) -> Option<(Vector3<f64>, Vec<Vector2<f64>>)> {
    for _ in 0..MAX_DRAWS {
        let point = region.sample(rng);
        let pixels: Option<Vec<_>> = cameras.iter().map(|c| c.observe(&point)).collect();
        if let Some(pixels) = pixels {
            return Some((point, pixels));
        }
    }
    None
}

/// Redraws allowed per point before an experiment gives up on a region.
pub const MAX_DRAWS: usize = 1000;

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn paper_rigs_see_their_region_centre_at_the_expected_pixels() {
        for rig in [Rig::Conf1, Rig::Conf2, Rig::TwoCamera, Rig::ThreeCamera] {
            for camera in rig.cameras().unwrap() {
                let pixel = camera.observe(&Vector3::zeros()).unwrap();
                assert!(
                    (pixel - Vector2::new(320.0, 240.0)).norm() < 1e-9,
                    "{rig:?}"
                );
            }
        }
        // Conf 3 looks along +x: the origin, at (10, -2, 1) from camera 1, images at
        // u = 320 + 300 * 2 / 10 (world -y is image right), v = 240 - 300 * 1 / 10.
        let conf3 = Rig::Conf3.cameras().unwrap();
        let pixel = conf3[0].observe(&Vector3::zeros()).unwrap();
        assert!(
            (pixel - Vector2::new(380.0, 210.0)).norm() < 1e-9,
            "{pixel}"
        );
        assert_eq!(Rig::ThreeCamera.len(), 3);
    }

    #[test]
    fn custom_cameras_report_the_offending_field() {
        let mut spec = CameraSpec::looking_at([1.0, 0.0, 0.0], [0.0; 3]);
        spec.rotation = Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]);
        let rig = Rig::Custom(CustomRig {
            name: "mine".into(),
            cameras: vec![
                CameraSpec::looking_at([2.0, 0.0, 0.0], [0.0; 3]),
                spec.clone(),
            ],
        });
        let err = rig.cameras().unwrap_err();
        assert_eq!(err.pointer, "/custom/cameras/1/rotation");
        spec.target = None;
        let rig = Rig::Custom(CustomRig {
            name: "mine".into(),
            cameras: vec![spec.clone(), spec],
        });
        assert_eq!(
            rig.cameras().unwrap_err().to_string(),
            "/custom/cameras/0/rotation: not a rotation: det = -1.000"
        );
    }

    #[test]
    fn samples_stay_inside_their_region() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..1000 {
            assert!(Region::PAPER_BALL.sample(&mut rng).norm() <= 0.25);
            let p = Region::PAPER_BOX.sample(&mut rng);
            assert!(p.x.abs() <= 1.5 && p.y.abs() <= 4.0 && p.z.abs() <= 3.0);
        }
        assert_eq!(
            Region::Ball {
                center: [0.0; 3],
                radius: -1.0
            }
            .validate()
            .unwrap_err()
            .to_string(),
            "/radius: must be a finite number > 0, got -1"
        );
    }
}
