//! Errors of the dataset module.

/// What can go wrong while reading, checking or building a dataset.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DatasetError {
    /// A ground-truth camera file is malformed.
    #[error("camera file {file}, line {line}: {reason}")]
    CameraFile {
        /// The file name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// Why.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// A dataset file does not parse or is inconsistent.
    #[error("dataset {dataset}: {field}: {reason}")]
    Invalid {
        /// The dataset id or file.
        dataset: String,
        /// JSON path of the offending field.
        field: String,
        /// Why.
        reason: String,
    },
    /// No bundled dataset has this id.
    #[error("no dataset with id {0}")]
    Unknown(String),
}
