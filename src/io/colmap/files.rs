//! Reading a model from its files: each file's format (text or binary) is told from its
//! bytes, so `cameras.txt` and `images.bin` may be mixed; a folder holding both
//! `images.bin` and `images.txt` is read from the `.bin`, as COLMAP does.

use std::path::Path;

use super::binary::{
    ColmapBinaryFiles, read_cameras_binary, read_images_binary, read_points3d_binary,
};
use super::error::ColmapError;
use super::model::{ColmapCamera, ColmapImage, ColmapModel, ColmapPoint, FileNames};
use super::text::{ColmapTextFiles, read_cameras_text, read_images_text, read_points3d_text};

/// Text is UTF-8 without control characters other than tab, CR and LF; binary files start
/// with a little-endian `u64` count whose high bytes are NUL. An empty file is binary
/// only when its name ends in `.bin` (a binary file is never empty).
enum Format<'a> {
    Text(&'a str),
    Binary,
}

fn detect<'a>(bytes: &'a [u8], file: &str) -> Format<'a> {
    if bytes.is_empty() && file.ends_with(".bin") {
        return Format::Binary;
    }
    let printable = |b: &u8| *b >= 0x20 || matches!(*b, b'\t' | b'\n' | b'\r');
    match std::str::from_utf8(bytes) {
        Ok(text) if bytes.iter().all(printable) => Format::Text(text),
        _ => Format::Binary,
    }
}

/// True when `bytes` would be read as text (see [`detect`]): the extension to guess for a
/// file of unknown name is `.txt`, else `.bin`.
pub fn looks_like_text(bytes: &[u8]) -> bool {
    matches!(detect(bytes, ""), Format::Text(_))
}

/// The cameras of a cameras.txt or cameras.bin; `file` names it in errors.
///
/// # Errors
/// As [`read_cameras_text`] or [`read_cameras_binary`].
pub fn read_cameras(bytes: &[u8], file: &str) -> Result<Vec<ColmapCamera>, ColmapError> {
    match detect(bytes, file) {
        Format::Text(text) => read_cameras_text(text, file),
        Format::Binary => read_cameras_binary(bytes, file),
    }
}

/// The images of an images.txt or images.bin; `file` names it in errors.
///
/// # Errors
/// As [`read_images_text`] or [`read_images_binary`].
pub fn read_images(bytes: &[u8], file: &str) -> Result<Vec<ColmapImage>, ColmapError> {
    match detect(bytes, file) {
        Format::Text(text) => read_images_text(text, file),
        Format::Binary => read_images_binary(bytes, file),
    }
}

/// The points of a points3D.txt or points3D.bin; `file` names it in errors.
///
/// # Errors
/// As [`read_points3d_text`] or [`read_points3d_binary`].
pub fn read_points3d(bytes: &[u8], file: &str) -> Result<Vec<ColmapPoint>, ColmapError> {
    match detect(bytes, file) {
        Format::Text(text) => read_points3d_text(text, file),
        Format::Binary => read_points3d_binary(bytes, file),
    }
}

/// The cross-checked model of three text files, named `cameras.txt`, ... in errors.
///
/// # Errors
/// A malformed file, or as [`ColmapModel::from_parts`].
pub fn read_text(files: &ColmapTextFiles) -> Result<ColmapModel, ColmapError> {
    let names = FileNames::with_extension(".txt");
    ColmapModel::from_named_parts(
        read_cameras_text(&files.cameras, &names.cameras)?,
        read_images_text(&files.images, &names.images)?,
        read_points3d_text(&files.points3d, &names.points3d)?,
        &names,
    )
}

/// The cross-checked model of three binary files, named `cameras.bin`, ... in errors.
///
/// # Errors
/// A malformed file, or as [`ColmapModel::from_parts`].
pub fn read_binary(files: &ColmapBinaryFiles) -> Result<ColmapModel, ColmapError> {
    let names = FileNames::with_extension(".bin");
    ColmapModel::from_named_parts(
        read_cameras_binary(&files.cameras, &names.cameras)?,
        read_images_binary(&files.images, &names.images)?,
        read_points3d_binary(&files.points3d, &names.points3d)?,
        &names,
    )
}

/// The cross-checked model of a folder: `cameras`, `images` and `points3D`, each from its
/// `.bin` if there is one, else its `.txt`; other files (rigs, frames) are ignored.
///
/// # Errors
/// A missing or unreadable file, a malformed one, or as [`ColmapModel::from_parts`].
pub fn read_model_dir(dir: &Path) -> Result<ColmapModel, ColmapError> {
    let read = |stem: &'static str| -> Result<(String, Vec<u8>), ColmapError> {
        for ext in ["bin", "txt"] {
            let name = format!("{stem}.{ext}");
            let path = dir.join(&name);
            if path.is_file() {
                let bytes = std::fs::read(&path).map_err(|e| ColmapError::Io {
                    file: path.display().to_string(),
                    message: e.to_string(),
                })?;
                return Ok((name, bytes));
            }
        }
        Err(ColmapError::MissingFile {
            dir: dir.display().to_string(),
            stem,
        })
    };
    let (cameras_name, cameras) = read("cameras")?;
    let (images_name, images) = read("images")?;
    let (points_name, points) = read("points3D")?;
    read_model_files(
        (&cameras_name, &cameras),
        (&images_name, &images),
        (&points_name, &points),
    )
}

/// The cross-checked model of three files given as `(name, bytes)`, each text or binary
/// (told from its bytes); errors name the files by the names given.
///
/// # Errors
/// A malformed file, or as [`ColmapModel::from_parts`].
pub fn read_model_files(
    cameras: (&str, &[u8]),
    images: (&str, &[u8]),
    points3d: (&str, &[u8]),
) -> Result<ColmapModel, ColmapError> {
    let names = FileNames {
        cameras: cameras.0.to_owned(),
        images: images.0.to_owned(),
        points3d: points3d.0.to_owned(),
    };
    ColmapModel::from_named_parts(
        read_cameras(cameras.1, cameras.0)?,
        read_images(images.1, images.0)?,
        read_points3d(points3d.1, points3d.0)?,
        &names,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_and_binary_are_told_from_the_bytes() {
        assert!(matches!(detect(b"# x\n1 2\n", "a"), Format::Text(_)));
        assert!(matches!(
            detect(&5u64.to_le_bytes(), "a.txt"),
            Format::Binary
        ));
        assert!(matches!(detect(&[0xC8], "a"), Format::Binary));
        assert!(matches!(detect(&[0x05], "a"), Format::Binary));
        assert!(matches!(detect(b"", "cameras.txt"), Format::Text(_)));
        assert!(matches!(detect(b"", "cameras.bin"), Format::Binary));
    }
}
