//! Importing a COLMAP sparse model as a triangulation request (`POST /v1/imports/colmap`
//! and `trilab import colmap`).
//!
//! The mapping:
//! - one camera per image, in the images file's order: `id` the image name, `model`,
//!   `params`, `width` and `height` its COLMAP camera's, `quaternion` its `QW QX QY QZ` and
//!   `translation` its `TX TY TZ` (`cam_from_world`, as COLMAP stores it);
//! - one point per points3D entry, in file order: `id` the `POINT3D_ID` in decimal, one
//!   observation per track element, `camera` the index of the element's image in
//!   `cameras`, `pixel` the xy of its `POINT2D_IDX`-th keypoint;
//! - `methods` and `options` left to their defaults (`["midpoint"]`).
//!
//! Pixels keep COLMAP's origin (`(0, 0)` the image corner, `(0.5, 0.5)` the centre of the
//! top-left pixel): the observations and the principal points come from the same files, so
//! the rays, and the triangulated points, are those COLMAP's model defines.
//!
//! Image names must be unique (COLMAP's database keeps them so): two images with one name
//! are rejected ([`ColmapError::DuplicateName`]) rather than renamed.

use std::collections::HashMap;

use crate::api::dto::camera::CameraDto;
use crate::api::dto::method::{OptionsDto, default_methods};
use crate::api::dto::point::{CameraRef, ObservationDto, PointDto};
use crate::api::dto::triangulate::TriangulateRequest;
use crate::io::colmap::{ColmapError, ColmapModel, ColmapPoint, read_model_files};

/// The request of the model in three files given as `(name, bytes)`, each text or binary;
/// errors name the files by the names given.
///
/// # Errors
/// A malformed or inconsistent file (see [`read_model_files`]), or two images with one name.
pub fn import_colmap_files(
    cameras: (&str, &[u8]),
    images: (&str, &[u8]),
    points3d: (&str, &[u8]),
) -> Result<TriangulateRequest, ColmapError> {
    let model = read_model_files(cameras, images, points3d)?;
    colmap_request(&model, images.0, points3d.0)
}

/// The triangulation request of `model` (see the module's mapping); `images_file` and
/// `points3d_file` name the files in errors.
///
/// # Errors
/// A model without 3D points; two images with one name; and, for a model not built by the readers (which cross-check
/// it), an image whose camera is missing or a track element naming a missing image or
/// keypoint.
pub fn colmap_request(
    model: &ColmapModel,
    images_file: &str,
    points3d_file: &str,
) -> Result<TriangulateRequest, ColmapError> {
    let cameras_by_id: HashMap<u32, _> = model
        .cameras
        .iter()
        .map(|camera| (camera.camera_id, camera))
        .collect();
    let mut names: HashMap<&str, u32> = HashMap::with_capacity(model.images.len());
    let mut image_index = HashMap::with_capacity(model.images.len());
    let mut cameras = Vec::with_capacity(model.images.len());
    for (index, image) in model.images.iter().enumerate() {
        if let Some(first) = names.insert(&image.name, image.image_id) {
            return Err(ColmapError::DuplicateName {
                file: images_file.to_owned(),
                name: image.name.clone(),
                first,
                second: image.image_id,
            });
        }
        image_index.insert(image.image_id, index);
        let camera =
            cameras_by_id
                .get(&image.camera_id)
                .ok_or_else(|| ColmapError::MissingCamera {
                    file: images_file.to_owned(),
                    image_id: image.image_id,
                    camera_id: image.camera_id,
                    cameras: "the model".to_owned(),
                })?;
        let lens = camera.model();
        let (width, height) = lens.image_size().unwrap_or((0, 0));
        cameras.push(CameraDto {
            id: Some(image.name.clone()),
            model: Some(lens.id().name().to_owned()),
            params: Some(lens.params().to_vec()),
            width: Some(width),
            height: Some(height),
            quaternion: Some(image.quaternion_wxyz),
            translation: Some(image.translation),
            ..CameraDto::default()
        });
    }
    if model.points.is_empty() {
        return Err(ColmapError::NoPoints {
            file: points3d_file.to_owned(),
        });
    }
    let points = model
        .points
        .iter()
        .map(|point| point_dto(point, model, &image_index, points3d_file))
        .collect::<Result<_, _>>()?;
    Ok(TriangulateRequest {
        cameras,
        points,
        methods: default_methods(),
        options: OptionsDto::default(),
        name: None,
        labels: Default::default(),
        notify: None,
    })
}

/// The point of one points3D entry, its observations those of its track.
fn point_dto(
    point: &ColmapPoint,
    model: &ColmapModel,
    image_index: &HashMap<u32, usize>,
    points3d_file: &str,
) -> Result<PointDto, ColmapError> {
    let observations = point
        .track
        .iter()
        .enumerate()
        .map(|(element, track)| {
            let &index =
                image_index
                    .get(&track.image_id)
                    .ok_or_else(|| ColmapError::MissingImage {
                        file: points3d_file.to_owned(),
                        point3d_id: point.point3d_id,
                        element,
                        image_id: track.image_id,
                        images: "the model".to_owned(),
                    })?;
            let points2d = &model.images[index].points2d;
            let keypoint = points2d.get(track.point2d_idx as usize).ok_or_else(|| {
                ColmapError::Point2DOutOfRange {
                    file: points3d_file.to_owned(),
                    point3d_id: point.point3d_id,
                    element,
                    image_id: track.image_id,
                    point2d_idx: track.point2d_idx,
                    len: points2d.len(),
                }
            })?;
            Ok(ObservationDto {
                camera: CameraRef::Index(index),
                pixel: keypoint.xy,
                pixel_sigma: None,
                pixel_covariance: None,
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(PointDto {
        id: Some(point.point3d_id.to_string()),
        observations,
    })
}
