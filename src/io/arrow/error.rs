//! What reading an Arrow IPC stream of observations can fail on.

/// An Arrow input that cannot be used, with the column and row it is about.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArrowReadError {
    /// Not an Arrow IPC stream, or a truncated or corrupt one.
    #[error("malformed arrow stream: {0}")]
    Malformed(String),
    /// A column missing, unknown or of the wrong type.
    #[error("column '{column}': {reason}")]
    Column { column: String, reason: String },
    /// A value that cannot be used.
    #[error("column '{column}', row {row}: {reason}")]
    Value {
        column: &'static str,
        row: usize,
        reason: String,
    },
}
