//! Herz-Jesus-P8 (Strecha et al. 2008): a church facade, every view (0000 to 0007).

use super::scene::{STRECHA_2008_CITATION, STRECHA_2008_ORIGIN, SceneDefinition};

/// Id of the dataset in trilab.
pub const HERZ_JESUS_P8_ID: &str = "herz-jesus-p8";

/// Every view of the source: 0000 to 0007.
pub const HERZ_JESUS_P8_VIEWS: [&str; 8] = [
    "0000", "0001", "0002", "0003", "0004", "0005", "0006", "0007",
];

/// The dataset as `trilab dataset build herz-jesus-p8` makes it.
pub fn herz_jesus_p8() -> SceneDefinition {
    let views = HERZ_JESUS_P8_VIEWS.map(String::from).to_vec();
    SceneDefinition {
        id: HERZ_JESUS_P8_ID.into(),
        name: "Herz-Jesus-P8".into(),
        description: SceneDefinition::standard_description(
            "The facade of the Herz-Jesu church",
            &views,
            Some(HERZ_JESUS_P8_VIEWS.len()),
        ),
        citation: STRECHA_2008_CITATION.into(),
        origin: STRECHA_2008_ORIGIN.into(),
        views,
    }
}
