//! Fountain-P11 (Strecha et al. 2008): the paper's real dataset, views 0001 to 0009.

use super::scene::{STRECHA_2008_CITATION, STRECHA_2008_ORIGIN, SceneDefinition};

/// Id of the dataset in trilab.
pub const FOUNTAIN_P11_ID: &str = "fountain-p11";

/// The views the paper uses: all but the first (0000) and last (0010) image.
pub const FOUNTAIN_P11_VIEWS: [&str; 9] = [
    "0001", "0002", "0003", "0004", "0005", "0006", "0007", "0008", "0009",
];

/// Citation of the dataset.
pub const FOUNTAIN_P11_CITATION: &str = STRECHA_2008_CITATION;

/// The dataset as `trilab dataset build fountain-p11` makes it.
pub fn fountain_p11() -> SceneDefinition {
    SceneDefinition {
        id: FOUNTAIN_P11_ID.into(),
        name: "Fountain-P11".into(),
        description: "The fountain in the EPFL courtyard: 9 of the 11 images (0001 to 0009, \
            as in the paper), their ground-truth cameras, SIFT tracks with full-resolution \
            pixel observations, and reference points triangulated with the ground-truth cameras"
            .into(),
        citation: FOUNTAIN_P11_CITATION.into(),
        origin: STRECHA_2008_ORIGIN.into(),
        views: FOUNTAIN_P11_VIEWS.map(String::from).to_vec(),
    }
}
