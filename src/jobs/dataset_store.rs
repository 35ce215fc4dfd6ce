//! Uploaded documents kept beside the jobs, that a job's input may name: the datasets of
//! `POST /v1/datasets`. The store keeps their texts as given and knows nothing of their
//! format; [`super::FileStore`] and [`super::PgStore`] implement it next to their jobs.

use futures::future::BoxFuture;
use time::OffsetDateTime;

use super::StoreResult;

/// Longest dataset id.
pub const MAX_DATASET_ID_LEN: usize = 64;

/// An uploaded dataset as stored: its id, when it was stored, a description shown by
/// listings, and the two files of the dataset format, each a JSON text kept as written.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredDataset {
    pub entry: DatasetEntry,
    pub dataset_json: String,
    pub tracks_json: String,
}

/// What a listing shows of a stored dataset, without its files.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetEntry {
    pub id: String,
    pub created_at: OffsetDateTime,
    /// A JSON text, opaque to the store.
    pub description: String,
}

/// Persistent uploaded datasets, by id. Every method is async so that a database can
/// implement it; ids are [`is_valid_dataset_id`] (others are never stored or found).
pub trait DatasetStore: Send + Sync + std::fmt::Debug + 'static {
    /// Stores a new dataset atomically; `false`, and nothing written, when its id exists.
    fn insert_dataset(&self, dataset: StoredDataset) -> BoxFuture<'_, StoreResult<bool>>;
    /// Every stored dataset, by id.
    fn dataset_entries(&self) -> BoxFuture<'_, StoreResult<Vec<DatasetEntry>>>;
    fn dataset_entry(&self, id: String) -> BoxFuture<'_, StoreResult<Option<DatasetEntry>>>;
    fn dataset(&self, id: String) -> BoxFuture<'_, StoreResult<Option<StoredDataset>>>;
    /// Removes a dataset; `false` when there was none.
    fn delete_dataset(&self, id: String) -> BoxFuture<'_, StoreResult<bool>>;
}

/// True for ids made of lowercase letters, digits and `-`, starting and ending with a
/// letter or digit, at most [`MAX_DATASET_ID_LEN`] long (`fountain-p11`): safe as a file
/// name and in a URL path.
pub fn is_valid_dataset_id(id: &str) -> bool {
    let alphanumeric = |b: u8| b.is_ascii_lowercase() || b.is_ascii_digit();
    let bytes = id.as_bytes();
    match (bytes.first(), bytes.last()) {
        (Some(&first), Some(&last)) => {
            bytes.len() <= MAX_DATASET_ID_LEN
                && alphanumeric(first)
                && alphanumeric(last)
                && bytes.iter().all(|&b| alphanumeric(b) || b == b'-')
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_lowercase_letters_digits_and_inner_dashes() {
        for id in ["fountain-p11", "a", "9", "my-scene-2"] {
            assert!(is_valid_dataset_id(id), "{id}");
        }
        let long = "a".repeat(MAX_DATASET_ID_LEN + 1);
        for id in [
            "", "-a", "a-", "Fountain", "a_b", "a/b", "..", "a b", "é", &long,
        ] {
            assert!(!is_valid_dataset_id(id), "{id}");
        }
    }
}
