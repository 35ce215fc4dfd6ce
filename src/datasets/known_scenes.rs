//! The scenes `trilab dataset build` knows by id: Fountain-P11, Herz-Jesus-P8, castle-P19,
//! each defined in its own file.

use super::castle::{CASTLE_P19_ID, castle_p19};
use super::fountain::{FOUNTAIN_P11_ID, fountain_p11};
use super::herz_jesus::{HERZ_JESUS_P8_ID, herz_jesus_p8};
use super::scene::SceneDefinition;

/// Ids of the known scenes.
pub const KNOWN_SCENE_IDS: [&str; 3] = [FOUNTAIN_P11_ID, HERZ_JESUS_P8_ID, CASTLE_P19_ID];

/// The definition of a known scene, `None` for any other id.
pub fn known_scene(id: &str) -> Option<SceneDefinition> {
    match id {
        FOUNTAIN_P11_ID => Some(fountain_p11()),
        HERZ_JESUS_P8_ID => Some(herz_jesus_p8()),
        CASTLE_P19_ID => Some(castle_p19()),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::datasets::bundled;

    #[test]
    fn every_known_scene_is_found_by_its_id() {
        for id in KNOWN_SCENE_IDS {
            let scene = known_scene(id).unwrap();
            assert_eq!(scene.id, id);
            assert!(scene.citation.contains("Strecha"));
            assert!(!scene.views.is_empty());
        }
        assert!(known_scene("fountain-p12").is_none());
    }

    /// The definitions give the committed files' texts, as a rebuild must.
    #[test]
    fn the_definitions_give_the_texts_of_the_bundled_files() {
        for id in KNOWN_SCENE_IDS {
            let scene = known_scene(id).unwrap();
            let info = &bundled(id).unwrap().info;
            assert_eq!(info.name, scene.name, "{id}");
            assert_eq!(info.description, scene.description, "{id}");
            assert_eq!(info.citation, scene.citation, "{id}");
            let provenance = &info.provenance;
            let source = scene.source_text(info.image_size, "gt_dense_cameras");
            assert_eq!(provenance.source, source, "{id}");
            assert_eq!(provenance.tracks, scene.tracks_text(), "{id}");
        }
        let fountain = known_scene(FOUNTAIN_P11_ID).unwrap();
        assert!(fountain.tracks_text().contains("all 36 pairs"));
        let castle = known_scene(CASTLE_P19_ID).unwrap();
        assert!(castle.tracks_text().contains("all 171 pairs"));
    }
}
