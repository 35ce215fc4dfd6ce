//! Errors of feature extraction and matching.

/// What can go wrong while extracting or matching features.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FeatureError {
    /// An image file could not be read, decoded or written.
    #[error("image {path}: {reason}")]
    Image {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// A downscale factor that does not fit the image.
    #[error(
        "downscale factor {factor} does not fit a {width} x {height} image (must be 1 to the smaller side)"
    )]
    InvalidDownscale {
        /// The requested factor.
        factor: usize,
        /// Image columns.
        width: usize,
        /// Image rows.
        height: usize,
    },
    /// The SIFT detector rejected its configuration or input.
    #[error("sift: {0}")]
    Sift(String),
}
