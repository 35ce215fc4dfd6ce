//! The folder layout of a scene in Strecha et al.'s format (EPFL multi-view benchmark, as
//! openMVG's `SfM_quality_evaluation` distributes it): `images/NNNN.jpg` and
//! `gt_dense_cameras/NNNN.jpg.camera`, or the original release's `.png` names.

use std::path::{Path, PathBuf};

use super::DatasetError;
use super::strecha_camera::{StrechaCamera, parse_strecha_camera};

/// The endings of a view's camera file, in the order they are tried.
const CAMERA_ENDINGS: [&str; 2] = [".jpg.camera", ".png.camera"];

/// The endings of a view's image file, in the order they are tried.
const IMAGE_ENDINGS: [&str; 2] = [".jpg", ".png"];

/// The camera file of one view: `DIR/NAME.jpg.camera` (openMVG's copy) or
/// `DIR/NAME.png.camera` (the original release).
///
/// # Errors
/// [`DatasetError::Io`] when neither is a file.
pub fn camera_path(cameras_dir: &Path, name: &str) -> Result<PathBuf, DatasetError> {
    first_file(cameras_dir, name, &CAMERA_ENDINGS, "no such camera file")
}

/// Reads the ground-truth camera of one view (the file [`camera_path`] finds).
///
/// # Errors
/// [`DatasetError::Io`] when no camera file is readable; a parse error otherwise.
pub fn read_camera(cameras_dir: &Path, name: &str) -> Result<StrechaCamera, DatasetError> {
    let path = camera_path(cameras_dir, name)?;
    let text = std::fs::read_to_string(&path).map_err(|e| DatasetError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    parse_strecha_camera(&path.display().to_string(), &text)
}

/// The image file of one view: `DIR/NAME.jpg` or `DIR/NAME.png`.
///
/// # Errors
/// [`DatasetError::Io`] when neither exists.
pub fn image_path(images_dir: &Path, name: &str) -> Result<PathBuf, DatasetError> {
    first_file(images_dir, name, &IMAGE_ENDINGS, "no such image")
}

/// Every view of a camera folder: the names `NAME` of its `NAME.jpg.camera` and
/// `NAME.png.camera` files, sorted, each once.
///
/// # Errors
/// [`DatasetError::Io`] when the folder is unreadable or holds no camera file.
pub fn camera_views(cameras_dir: &Path) -> Result<Vec<String>, DatasetError> {
    let io = |reason: String| DatasetError::Io {
        path: cameras_dir.display().to_string(),
        reason,
    };
    let mut names = Vec::new();
    for entry in std::fs::read_dir(cameras_dir).map_err(|e| io(e.to_string()))? {
        let file = entry.map_err(|e| io(e.to_string()))?.file_name();
        let Some(file) = file.to_str() else {
            continue;
        };
        if let Some(name) = CAMERA_ENDINGS.iter().find_map(|e| file.strip_suffix(e)) {
            names.push(name.to_string());
        }
    }
    names.sort();
    names.dedup();
    if names.is_empty() {
        return Err(io(
            "no camera files (NAME.jpg.camera or NAME.png.camera)".into()
        ));
    }
    Ok(names)
}

/// `DIR/NAME` + the first of `endings` that names a file.
fn first_file(
    dir: &Path,
    name: &str,
    endings: &[&str],
    missing: &str,
) -> Result<PathBuf, DatasetError> {
    endings
        .iter()
        .map(|e| dir.join(format!("{name}{e}")))
        .find(|p| p.is_file())
        .ok_or_else(|| DatasetError::Io {
            path: dir
                .join(format!("{name}{}", endings[0]))
                .display()
                .to_string(),
            reason: format!("{missing} (tried {})", endings.join(" and ")),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_are_the_sorted_names_of_the_camera_files_either_ending() {
        let temp = tempfile::tempdir().unwrap();
        let dir = temp.path().to_path_buf();
        for file in [
            "0002.jpg.camera",
            "0000.png.camera",
            "0001.jpg.camera",
            "K.txt",
        ] {
            std::fs::write(dir.join(file), "").unwrap();
        }
        std::fs::write(dir.join("0001.png.camera"), "").unwrap();
        assert_eq!(camera_views(&dir).unwrap(), ["0000", "0001", "0002"]);
        assert_eq!(
            camera_path(&dir, "0001").unwrap(),
            dir.join("0001.jpg.camera")
        );
        assert_eq!(
            camera_path(&dir, "0000").unwrap(),
            dir.join("0000.png.camera")
        );
        let err = camera_path(&dir, "0003").unwrap_err().to_string();
        assert!(err.contains("0003.jpg.camera") && err.contains("no such camera file"));
        let err = read_camera(&dir, "0001").unwrap_err().to_string();
        assert!(err.contains("expected 9 lines"), "{err}");
        assert!(camera_views(&dir.join("absent")).is_err());
        let only_k = dir.join("only-k");
        std::fs::create_dir(&only_k).unwrap();
        std::fs::write(only_k.join("K.txt"), "").unwrap();
        let err = camera_views(&only_k).unwrap_err().to_string();
        assert!(err.contains("no camera files"), "{err}");
    }
}
