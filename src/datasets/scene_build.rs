//! Builds a scene's `dataset.json` and `tracks.json` from a folder of images and a folder
//! of ground-truth cameras in Strecha et al.'s format.

use std::path::Path;

use super::build::{BuildOptions, BuildView, build_dataset_tracks};
use super::format::{FORMAT, Provenance, ViewRecord};
use super::scene::SceneDefinition;
use super::strecha_folder::{image_path, read_camera};
use super::{DatasetError, DatasetFile, TracksFile};

/// Reads the views of `scene` (`images_dir/NAME.jpg`, `cameras_dir/NAME.jpg.camera` or
/// their `.png` forms), builds the tracks ([`build_dataset_tracks`]) and writes every rule
/// and threshold of `options` into the provenance.
///
/// # Errors
/// A missing or malformed image or camera file, views of different image sizes, and the
/// errors of [`build_dataset_tracks`].
pub fn build_scene(
    scene: &SceneDefinition,
    images_dir: &Path,
    cameras_dir: &Path,
    options: &BuildOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<(DatasetFile, TracksFile), DatasetError> {
    let invalid = |field: String, reason: String| DatasetError::Invalid {
        dataset: scene.id.clone(),
        field,
        reason,
    };
    let mut cameras = Vec::new();
    let mut images = Vec::new();
    for name in &scene.views {
        cameras.push(read_camera(cameras_dir, name)?);
        images.push(image_path(images_dir, name)?);
    }
    let size = [cameras[0].width, cameras[0].height];
    if let Some(i) = cameras.iter().position(|c| [c.width, c.height] != size) {
        return Err(invalid(
            format!("views/{i}"),
            "image size differs from view 0".into(),
        ));
    }
    let views: Vec<BuildView<'_>> = scene
        .views
        .iter()
        .zip(&cameras)
        .zip(&images)
        .map(|((name, camera), image)| BuildView {
            name: name.clone(),
            image,
            camera: camera.camera,
        })
        .collect();
    let (tracks, report) = build_dataset_tracks(&views, options, progress)?;
    let cameras_folder = cameras_dir.file_name().map_or_else(
        || cameras_dir.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    );
    let provenance = Provenance {
        source: scene.source_text(size, &cameras_folder),
        detector: detector_text(options),
        matching: format!(
            "every pair of views: brute-force L2 nearest neighbour, Lowe ratio {}, mutual check",
            options.ratio
        ),
        verification: format!(
            "a match is discarded when its signed Sampson residual under the fundamental matrix \
            of the two ground-truth cameras exceeds {} px in absolute value",
            options.sampson_threshold_px
        ),
        tracks: scene.tracks_text(),
        reference_points: format!(
            "method {} over every view of the track with the ground-truth cameras, from pixels \
            rounded to {} decimals; a track is dropped unless the point is in front of every \
            camera with parallax >= 0.01 deg and every observation reprojects within {} px",
            options.reference_method.id(),
            options.pixel_decimals,
            options.reprojection_threshold_px
        ),
        built_by: format!("trilab {}", env!("CARGO_PKG_VERSION")),
        report: serde_json::to_value(&report)
            .map_err(|e| invalid("report".into(), e.to_string()))?,
    };
    let dataset = DatasetFile {
        format: FORMAT.into(),
        id: scene.id.clone(),
        name: scene.name.clone(),
        description: scene.description.clone(),
        citation: scene.citation.clone(),
        provenance,
        image_size: size,
        views: scene
            .views
            .iter()
            .zip(&cameras)
            .map(|(name, c)| ViewRecord::from_camera(name, &c.camera))
            .collect(),
    };
    let tracks = TracksFile {
        format: FORMAT.into(),
        dataset: scene.id.clone(),
        tracks,
    };
    Ok((dataset, tracks))
}

/// `provenance.detector`: the SIFT settings and the map back to full-resolution pixels.
fn detector_text(options: &BuildOptions) -> String {
    let sift = &options.sift;
    format!(
        "SIFT (kornia-imgproc 0.2, OpenCV-compatible) on the grey image box-downscaled by \
        {}, first octave {}, contrast threshold {}, edge threshold {}; keypoints mapped back \
        to full-resolution pixels (u_full = {} u + {}). SURF, the paper's detector, is \
        patented and not available",
        sift.downscale,
        if sift.upsample_first_octave {
            "upsampled 2x"
        } else {
            "at input resolution"
        },
        sift.contrast_threshold,
        sift.edge_threshold,
        sift.downscale,
        (sift.downscale as f64 - 1.0) / 2.0,
    )
}
