//! The records of a COLMAP sparse model, as stored, and their cross-checks.

use std::collections::{HashMap, HashSet};

use nalgebra::Vector3;

use super::error::ColmapError;
use crate::geometry::camera_model::CameraModel;
use crate::geometry::{GeometryError, Pose};

/// A sparse model: cameras, registered images, 3D points, in file order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ColmapModel {
    pub cameras: Vec<ColmapCamera>,
    pub images: Vec<ColmapImage>,
    pub points: Vec<ColmapPoint>,
}

/// One line of cameras.txt: an id and a COLMAP camera model with its image size.
#[derive(Debug, Clone, PartialEq)]
pub struct ColmapCamera {
    pub camera_id: u32,
    model: CameraModel,
}

/// One image: its `cam_from_world` pose as stored (quaternion `[w, x, y, z]`, Hamilton,
/// and translation, kept raw so that writing it back is lossless) and its keypoints.
#[derive(Debug, Clone, PartialEq)]
pub struct ColmapImage {
    pub image_id: u32,
    pub camera_id: u32,
    pub name: String,
    pub quaternion_wxyz: [f64; 4],
    pub translation: [f64; 3],
    pub points2d: Vec<Point2D>,
}

/// A keypoint in pixels (COLMAP's convention) and the 3D point it observes, if any.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point2D {
    pub xy: [f64; 2],
    pub point3d_id: Option<u64>,
}

/// A 3D point, its colour, its mean reprojection error in pixels and its track.
#[derive(Debug, Clone, PartialEq)]
pub struct ColmapPoint {
    pub point3d_id: u64,
    pub xyz: [f64; 3],
    pub rgb: [u8; 3],
    pub error: f64,
    pub track: Vec<TrackElement>,
}

/// One observation of a 3D point: the image and the index of the keypoint in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TrackElement {
    pub image_id: u32,
    pub point2d_idx: u32,
}

impl ColmapCamera {
    /// A camera of a COLMAP model (one with a COLMAP id and an image size).
    ///
    /// # Errors
    /// OpenCV's `distortion` form, which COLMAP's files cannot hold.
    pub fn new(camera_id: u32, model: CameraModel) -> Result<Self, ColmapError> {
        if model.id().colmap_id().is_none() || model.image_size().is_none() {
            return Err(ColmapError::NotColmapModel {
                camera_id,
                model: model.id().name(),
            });
        }
        Ok(Self { camera_id, model })
    }

    pub fn model(&self) -> &CameraModel {
        &self.model
    }

    /// COLMAP's numeric model id (always a COLMAP model, see [`ColmapCamera::new`]).
    pub(crate) fn colmap_model_id(&self) -> i64 {
        self.model.id().colmap_id().unwrap_or(-1)
    }

    pub(crate) fn size(&self) -> (u64, u64) {
        self.model.image_size().unwrap_or((0, 0))
    }
}

impl ColmapImage {
    /// The `cam_from_world` pose: `x_cam = R X + t`.
    ///
    /// # Errors
    /// A quaternion that is not finite or whose norm is off 1 by more than 1e-6.
    pub fn cam_from_world(&self) -> Result<Pose, GeometryError> {
        Pose::from_quaternion(self.quaternion_wxyz, Vector3::from(self.translation))
    }
}

/// The file names the cross-check errors speak of.
#[derive(Debug, Clone)]
pub(crate) struct FileNames {
    pub cameras: String,
    pub images: String,
    pub points3d: String,
}

impl FileNames {
    /// The stems, for parts whose files are not known.
    pub(crate) fn stems() -> Self {
        Self::with_extension("")
    }

    /// `cameras.txt`, ... for `ext = ".txt"`.
    pub(crate) fn with_extension(ext: &str) -> Self {
        Self {
            cameras: format!("cameras{ext}"),
            images: format!("images{ext}"),
            points3d: format!("points3D{ext}"),
        }
    }
}

impl ColmapModel {
    /// The model of the three parts, cross-checked: unique ids, every image's camera
    /// present and its quaternion a unit one (to 1e-6), every track element naming an
    /// image and a keypoint index in it that observes this point, every keypoint's point
    /// present. Errors name the parts by their file stems (`images`, `points3D`).
    ///
    /// # Errors
    /// The first inconsistency found, in the order above.
    pub fn from_parts(
        cameras: Vec<ColmapCamera>,
        images: Vec<ColmapImage>,
        points: Vec<ColmapPoint>,
    ) -> Result<Self, ColmapError> {
        Self::from_named_parts(cameras, images, points, &FileNames::stems())
    }

    pub(crate) fn from_named_parts(
        cameras: Vec<ColmapCamera>,
        images: Vec<ColmapImage>,
        points: Vec<ColmapPoint>,
        names: &FileNames,
    ) -> Result<Self, ColmapError> {
        let model = Self {
            cameras,
            images,
            points,
        };
        model.check(names)?;
        Ok(model)
    }

    fn check(&self, names: &FileNames) -> Result<(), ColmapError> {
        let duplicate = |file: &str, kind, id| ColmapError::DuplicateId {
            file: file.to_owned(),
            kind,
            id,
        };
        let mut camera_ids = HashSet::with_capacity(self.cameras.len());
        for camera in &self.cameras {
            if !camera_ids.insert(camera.camera_id) {
                return Err(duplicate(&names.cameras, "camera", camera.camera_id.into()));
            }
        }
        let mut image_index = HashMap::with_capacity(self.images.len());
        for (index, image) in self.images.iter().enumerate() {
            if image_index.insert(image.image_id, index).is_some() {
                return Err(duplicate(&names.images, "image", image.image_id.into()));
            }
            if !camera_ids.contains(&image.camera_id) {
                return Err(ColmapError::MissingCamera {
                    file: names.images.clone(),
                    image_id: image.image_id,
                    camera_id: image.camera_id,
                    cameras: names.cameras.clone(),
                });
            }
            image.cam_from_world().map_err(|source| ColmapError::Pose {
                file: names.images.clone(),
                image_id: image.image_id,
                source,
            })?;
        }
        let mut point_ids = HashSet::with_capacity(self.points.len());
        for point in &self.points {
            if !point_ids.insert(point.point3d_id) {
                return Err(duplicate(&names.points3d, "point3D", point.point3d_id));
            }
        }
        for image in &self.images {
            for (point2d_idx, p) in image.points2d.iter().enumerate() {
                if let Some(id) = p.point3d_id
                    && !point_ids.contains(&id)
                {
                    return Err(ColmapError::MissingPoint3D {
                        file: names.images.clone(),
                        image_id: image.image_id,
                        point2d_idx,
                        point3d_id: id,
                        points: names.points3d.clone(),
                    });
                }
            }
        }
        for point in &self.points {
            for (element, t) in point.track.iter().enumerate() {
                let Some(image) = image_index
                    .get(&t.image_id)
                    .and_then(|&i| self.images.get(i))
                else {
                    return Err(ColmapError::MissingImage {
                        file: names.points3d.clone(),
                        point3d_id: point.point3d_id,
                        element,
                        image_id: t.image_id,
                        images: names.images.clone(),
                    });
                };
                let Some(p) = image.points2d.get(t.point2d_idx as usize) else {
                    return Err(ColmapError::Point2DOutOfRange {
                        file: names.points3d.clone(),
                        point3d_id: point.point3d_id,
                        element,
                        image_id: t.image_id,
                        point2d_idx: t.point2d_idx,
                        len: image.points2d.len(),
                    });
                };
                if p.point3d_id != Some(point.point3d_id) {
                    return Err(ColmapError::TrackMismatch {
                        file: names.points3d.clone(),
                        point3d_id: point.point3d_id,
                        element,
                        image_id: t.image_id,
                        point2d_idx: t.point2d_idx,
                        images: names.images.clone(),
                        owner: p.point3d_id,
                    });
                }
            }
        }
        Ok(())
    }
}
