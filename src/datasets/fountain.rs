//! Fountain-P11 (Strecha et al. 2008): the paper's real dataset, views 0001 to 0009.

use std::path::{Path, PathBuf};

use super::DatasetError;
use super::strecha_camera::{StrechaCamera, parse_strecha_camera};

/// Id of the dataset in trilab.
pub const FOUNTAIN_P11_ID: &str = "fountain-p11";

/// The views the paper uses: all but the first (0000) and last (0010) image.
pub const FOUNTAIN_P11_VIEWS: [&str; 9] = [
    "0001", "0002", "0003", "0004", "0005", "0006", "0007", "0008", "0009",
];

/// Citation of the dataset.
pub const FOUNTAIN_P11_CITATION: &str = "C. Strecha, W. von Hansen, L. Van Gool, P. Fua, \
U. Thoennessen, \"On benchmarking camera calibration and multi-view stereo for high \
resolution imagery\", CVPR 2008 (EPFL CVLab multi-view benchmark, released for research use)";

/// Reads the ground-truth camera of one view: `DIR/NAME.jpg.camera` (openMVG's copy) or
/// `DIR/NAME.png.camera` (the original release).
///
/// # Errors
/// [`DatasetError::Io`] when neither file is readable; a parse error otherwise.
pub fn read_camera(cameras_dir: &Path, name: &str) -> Result<StrechaCamera, DatasetError> {
    let candidates = [
        cameras_dir.join(format!("{name}.jpg.camera")),
        cameras_dir.join(format!("{name}.png.camera")),
    ];
    for path in &candidates {
        if let Ok(text) = std::fs::read_to_string(path) {
            return parse_strecha_camera(&path.display().to_string(), &text);
        }
    }
    Err(DatasetError::Io {
        path: candidates[0].display().to_string(),
        reason: "no such camera file (tried .jpg.camera and .png.camera)".into(),
    })
}

/// The image file of one view: `DIR/NAME.jpg` or `DIR/NAME.png`.
///
/// # Errors
/// [`DatasetError::Io`] when neither exists.
pub fn image_path(images_dir: &Path, name: &str) -> Result<PathBuf, DatasetError> {
    let candidates = [
        images_dir.join(format!("{name}.jpg")),
        images_dir.join(format!("{name}.png")),
    ];
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .ok_or_else(|| DatasetError::Io {
            path: candidates[0].display().to_string(),
            reason: "no such image (tried .jpg and .png)".into(),
        })
}

/// Builds Fountain-P11's `dataset.json` and `tracks.json` from the images and cameras.
///
/// # Errors
/// Missing or malformed inputs; see [`super::build::build_dataset_tracks`].
#[cfg(feature = "features")]
pub fn build_fountain_p11(
    images_dir: &Path,
    cameras_dir: &Path,
    options: &super::build::BuildOptions,
    progress: &mut dyn FnMut(&str),
) -> Result<(super::DatasetFile, super::TracksFile), DatasetError> {
    use super::build::{BuildView, build_dataset_tracks};
    use super::format::{FORMAT, Provenance, ViewRecord};

    let mut cameras = Vec::new();
    let mut images = Vec::new();
    for name in FOUNTAIN_P11_VIEWS {
        cameras.push(read_camera(cameras_dir, name)?);
        images.push(image_path(images_dir, name)?);
    }
    let size = [cameras[0].width, cameras[0].height];
    if let Some(i) = cameras.iter().position(|c| [c.width, c.height] != size) {
        return Err(DatasetError::Invalid {
            dataset: FOUNTAIN_P11_ID.into(),
            field: format!("views/{i}"),
            reason: "image size differs from view 0".into(),
        });
    }
    let views: Vec<BuildView<'_>> = FOUNTAIN_P11_VIEWS
        .iter()
        .zip(&cameras)
        .zip(&images)
        .map(|((name, camera), image)| BuildView {
            name: (*name).to_string(),
            image,
            camera: camera.camera,
        })
        .collect();
    let (tracks, report) = build_dataset_tracks(&views, options, progress)?;
    let sift = &options.sift;
    let provenance = Provenance {
        source: "Fountain-P11 images (3072 x 2048) and gt_dense_cameras of Strecha et al. 2008, \
            as distributed in openMVG's SfM_quality_evaluation; views 0001 to 0009"
            .into(),
        detector: format!(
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
        ),
        matching: format!(
            "every pair of views: brute-force L2 nearest neighbour, Lowe ratio {}, mutual check",
            options.ratio
        ),
        verification: format!(
            "a match is discarded when its signed Sampson residual under the fundamental matrix \
            of the two ground-truth cameras exceeds {} px in absolute value",
            options.sampson_threshold_px
        ),
        tracks: "union-find over the verified matches of all 36 pairs; a track with two \
            keypoints in one view is dropped"
            .into(),
        reference_points: format!(
            "method {} over every view of the track with the ground-truth cameras, from pixels \
            rounded to {} decimals; a track is dropped unless the point is in front of every \
            camera with parallax >= 0.01 deg and every observation reprojects within {} px",
            options.reference_method.id(),
            options.pixel_decimals,
            options.reprojection_threshold_px
        ),
        built_by: format!("trilab {}", env!("CARGO_PKG_VERSION")),
        report: serde_json::to_value(&report).map_err(|e| DatasetError::Invalid {
            dataset: FOUNTAIN_P11_ID.into(),
            field: "report".into(),
            reason: e.to_string(),
        })?,
    };
    let dataset = super::DatasetFile {
        format: FORMAT.into(),
        id: FOUNTAIN_P11_ID.into(),
        name: "Fountain-P11".into(),
        description: "The fountain in the EPFL courtyard: 9 of the 11 images (0001 to 0009, \
            as in the paper), their ground-truth cameras, SIFT tracks with full-resolution \
            pixel observations, and reference points triangulated with the ground-truth cameras"
            .into(),
        citation: FOUNTAIN_P11_CITATION.into(),
        provenance,
        image_size: size,
        views: FOUNTAIN_P11_VIEWS
            .iter()
            .zip(&cameras)
            .map(|(name, c)| ViewRecord::from_camera(name, &c.camera))
            .collect(),
    };
    let tracks = super::TracksFile {
        format: FORMAT.into(),
        dataset: FOUNTAIN_P11_ID.into(),
        tracks,
    };
    Ok((dataset, tracks))
}
