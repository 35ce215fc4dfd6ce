//! The datasets shipped inside trilab (committed under `data/`, embedded at compile time).

use std::sync::OnceLock;

use super::{CASTLE_P19_ID, Dataset, DatasetError, FOUNTAIN_P11_ID, HERZ_JESUS_P8_ID};

/// `(id, dataset.json, tracks.json)` of every bundled dataset.
const BUNDLED: &[(&str, &str, &str)] = &[
    (
        FOUNTAIN_P11_ID,
        include_str!("../../data/fountain-p11/dataset.json"),
        include_str!("../../data/fountain-p11/tracks.json"),
    ),
    (
        HERZ_JESUS_P8_ID,
        include_str!("../../data/herz-jesus-p8/dataset.json"),
        include_str!("../../data/herz-jesus-p8/tracks.json"),
    ),
    (
        CASTLE_P19_ID,
        include_str!("../../data/castle-p19/dataset.json"),
        include_str!("../../data/castle-p19/tracks.json"),
    ),
];

/// Ids of the bundled datasets.
pub fn bundled_ids() -> Vec<&'static str> {
    BUNDLED.iter().map(|(id, _, _)| *id).collect()
}

/// A bundled dataset, parsed and validated once per process.
///
/// # Errors
/// [`DatasetError::Unknown`] for an unknown id; a validation error if the embedded files
/// are corrupt (a test checks they are not).
pub fn bundled(id: &str) -> Result<&'static Dataset, DatasetError> {
    static PARSED: OnceLock<Vec<Result<Dataset, DatasetError>>> = OnceLock::new();
    let parsed = PARSED.get_or_init(|| {
        BUNDLED
            .iter()
            .map(|(_, dataset, tracks)| Dataset::from_json(dataset, tracks))
            .collect()
    });
    let index = BUNDLED
        .iter()
        .position(|(known, _, _)| *known == id)
        .ok_or_else(|| DatasetError::Unknown(id.to_string()))?;
    parsed[index].as_ref().map_err(Clone::clone)
}
