use thiserror::Error;

use super::ShardKey;

/// A semantic error in an experiment spec: where (a JSON pointer into the spec, e.g.
/// `/levels/2`) and why.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{pointer}: {reason}")]
pub struct SpecError {
    /// JSON pointer (RFC 6901) to the offending field, relative to the spec object.
    pub pointer: String,
    /// What is wrong, lowercase, no trailing period.
    pub reason: String,
}

impl SpecError {
    pub fn new(pointer: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            pointer: pointer.into(),
            reason: reason.into(),
        }
    }

    /// The same error with `prefix` put in front of its pointer (for nested specs).
    pub fn under(self, prefix: &str) -> Self {
        Self {
            pointer: format!("{prefix}{}", self.pointer),
            reason: self.reason,
        }
    }
}

/// Why an experiment did not produce a result.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExperimentError {
    #[error("invalid spec: {0}")]
    InvalidSpec(#[from] SpecError),
    #[error("experiment cancelled")]
    Cancelled,
    #[error("{pointer}: no point of the region is visible in every camera after {attempts} draws")]
    NoVisiblePoint { pointer: String, attempts: usize },
    #[error("{key} is not a shard of this spec (it has {shards} shards)")]
    UnknownShard { key: ShardKey, shards: usize },
    /// Shard outputs that do not make up the spec's result (one missing, given twice, or
    /// of the wrong shape).
    #[error("cannot assemble the result: {0}")]
    Assembly(String),
}
