//! COLMAP sparse models (`cameras`, `images`, `points3D`, text or binary, as in COLMAP's
//! `src/colmap/scene/reconstruction_io*.cc`): reading with cross-checks, writing back
//! losslessly, and a zip of the text files.
//!
//! Values are stored as the files hold them. Pixel coordinates are COLMAP's: `(0, 0)` is
//! the image corner and the centre of the top-left pixel is `(0.5, 0.5)`; camera params
//! and keypoints use the same convention, so rays computed from them are consistent.

mod archive;
mod binary;
mod error;
mod files;
mod model;
mod text;

pub use archive::write_zip;
pub use binary::{
    ColmapBinaryFiles, read_cameras_binary, read_images_binary, read_points3d_binary, write_binary,
};
pub use error::ColmapError;
pub use files::{
    looks_like_text, read_binary, read_cameras, read_images, read_model_dir, read_model_files,
    read_points3d, read_text,
};
pub use model::{ColmapCamera, ColmapImage, ColmapModel, ColmapPoint, Point2D, TrackElement};
pub use text::{
    ColmapTextFiles, read_cameras_text, read_images_text, read_points3d_text, write_text,
};
