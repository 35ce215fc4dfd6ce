//! Real-image features: SIFT extraction, matching (ratio test and mutual check),
//! verification against known epipolar geometry, and multi-view tracks.
//!
//! Extraction and matching need the `features` cargo feature (kornia-imgproc, image);
//! the epipolar checks and the track builder are always available.

pub mod epipolar;
mod error;
#[cfg(feature = "features")]
pub mod image;
#[cfg(feature = "features")]
pub mod matching;
#[cfg(feature = "features")]
pub mod sift;
pub mod tracks;

pub use epipolar::fundamental_from_cameras;
// The residual that verifies a match against the fundamental matrix, kept under this
// module too, beside that matrix.
pub use crate::geometry::sampson_residual;
pub use error::FeatureError;
#[cfg(feature = "features")]
pub use image::GrayImage;
#[cfg(feature = "features")]
pub use matching::{LOWE_RATIO, match_features};
#[cfg(feature = "features")]
pub use sift::{Features, SiftOptions, extract_sift};
pub use tracks::{KeypointTrack, PairMatches, TrackError, TrackStats, build_tracks};
