//! Where a sweep finds the dataset its spec names: [`DatasetSource`], with the bundled
//! datasets ([`BundledDatasets`]) as the default; the service adds the uploaded ones.

use std::sync::{Arc, OnceLock};

use super::{Dataset, DatasetError, bundled, bundled_ids};

/// Datasets by id. Looked up on the caller's thread (never inside the parallel trials),
/// a few times per run: an implementation that reads slow storage should keep what it read.
pub trait DatasetSource: Sync {
    /// The dataset with id `id`.
    ///
    /// # Errors
    /// [`DatasetError::Unknown`] when there is none; any other error when it exists but
    /// cannot be loaded.
    fn dataset(&self, id: &str) -> Result<Arc<Dataset>, DatasetError>;
}

/// The datasets bundled with trilab ([`bundled`]), parsed once per process.
#[derive(Debug, Clone, Copy, Default)]
pub struct BundledDatasets;

impl DatasetSource for BundledDatasets {
    fn dataset(&self, id: &str) -> Result<Arc<Dataset>, DatasetError> {
        type Shared = Vec<(&'static str, Result<Arc<Dataset>, DatasetError>)>;
        static SHARED: OnceLock<Shared> = OnceLock::new();
        let shared = SHARED.get_or_init(|| {
            bundled_ids()
                .into_iter()
                .map(|known| (known, bundled(known).map(|d| Arc::new(d.clone()))))
                .collect()
        });
        shared
            .iter()
            .find(|(known, _)| *known == id)
            .map(|(_, dataset)| dataset.clone())
            .unwrap_or_else(|| Err(DatasetError::Unknown(id.to_string())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::datasets::FOUNTAIN_P11_ID;

    #[test]
    fn the_bundled_source_serves_the_bundled_datasets_and_no_other() {
        let first = BundledDatasets.dataset(FOUNTAIN_P11_ID).unwrap();
        let again = BundledDatasets.dataset(FOUNTAIN_P11_ID).unwrap();
        assert!(Arc::ptr_eq(&first, &again), "parsed once");
        assert_eq!(
            first.tracks.len(),
            bundled(FOUNTAIN_P11_ID).unwrap().tracks.len()
        );
        assert_eq!(
            BundledDatasets.dataset("nope").unwrap_err(),
            DatasetError::Unknown("nope".into())
        );
    }
}
