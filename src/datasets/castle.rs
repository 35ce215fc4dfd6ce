//! castle-P19 (Strecha et al. 2008): a castle courtyard, every view (0000 to 0018).

use super::scene::{STRECHA_2008_CITATION, STRECHA_2008_ORIGIN, SceneDefinition};

/// Id of the dataset in trilab.
pub const CASTLE_P19_ID: &str = "castle-p19";

/// Number of views of the source, 0000 to 0018.
pub const CASTLE_P19_VIEW_COUNT: usize = 19;

/// Every view of the source: 0000 to 0018.
pub fn castle_p19_views() -> Vec<String> {
    (0..CASTLE_P19_VIEW_COUNT)
        .map(|i| format!("{i:04}"))
        .collect()
}

/// The dataset as `trilab dataset build castle-p19` makes it.
pub fn castle_p19() -> SceneDefinition {
    let views = castle_p19_views();
    SceneDefinition {
        id: CASTLE_P19_ID.into(),
        name: "castle-P19".into(),
        description: SceneDefinition::standard_description(
            "The courtyard of a castle",
            &views,
            Some(CASTLE_P19_VIEW_COUNT),
        ),
        citation: STRECHA_2008_CITATION.into(),
        origin: STRECHA_2008_ORIGIN.into(),
        views,
    }
}
