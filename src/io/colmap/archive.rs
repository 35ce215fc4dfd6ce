//! A model's text files as one zip archive (`cameras.txt`, `images.txt`, `points3D.txt`
//! at its root, deflated), for downloads. Entries carry the zip format's earliest date, so
//! the same model always gives the same bytes.

use std::io::{Cursor, Write};

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

use super::error::ColmapError;
use super::model::ColmapModel;
use super::text::write_text;

/// The zip of [`write_text`]'s three files.
///
/// # Errors
/// The zip writer failing, which writing into memory does not do in practice.
pub fn write_zip(model: &ColmapModel) -> Result<Vec<u8>, ColmapError> {
    let files = write_text(model);
    let zip_error = |e: &dyn std::fmt::Display| ColmapError::Zip {
        message: e.to_string(),
    };
    let options = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    for (name, text) in [
        ("cameras.txt", &files.cameras),
        ("images.txt", &files.images),
        ("points3D.txt", &files.points3d),
    ] {
        zip.start_file(name, options).map_err(|e| zip_error(&e))?;
        zip.write_all(text.as_bytes()).map_err(|e| zip_error(&e))?;
    }
    Ok(zip.finish().map_err(|e| zip_error(&e))?.into_inner())
}
