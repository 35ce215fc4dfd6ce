//! What a dataset built from a scene in Strecha et al.'s format is: its id, name,
//! description, citation, origin and views, and the provenance sentences derived from them.
//! The known scenes are defined in their own files (listed by [`super::known_scenes`]); any
//! other scene in that format is described by the user ([`SceneDefinition::custom`]).

use super::DatasetError;

/// Where the scenes of the EPFL multi-view benchmark come from, as the provenance names it.
pub const STRECHA_2008_ORIGIN: &str =
    "Strecha et al. 2008, as distributed in openMVG's SfM_quality_evaluation";

/// Citation of the EPFL multi-view benchmark (every scene of it).
pub const STRECHA_2008_CITATION: &str = "C. Strecha, W. von Hansen, L. Van Gool, P. Fua, \
U. Thoennessen, \"On benchmarking camera calibration and multi-view stereo for high \
resolution imagery\", CVPR 2008 (EPFL CVLab multi-view benchmark, released for research use)";

/// The description of a dataset, what is common to every scene: `{scene}: {views}, ` + this.
const CONTENT: &str = "their ground-truth cameras, SIFT tracks with full-resolution pixel \
observations, and reference points triangulated with the ground-truth cameras";

/// A scene to build: everything `dataset.json` says that is not measured.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneDefinition {
    /// Dataset id (`fountain-p11`), also the default output folder `data/ID`.
    pub id: String,
    /// Human-readable name (`Fountain-P11`).
    pub name: String,
    /// One paragraph on the scene and what the files hold.
    pub description: String,
    /// Whom to cite.
    pub citation: String,
    /// Where the images and cameras come from, completing "images and cameras of ...".
    pub origin: String,
    /// The views, by image name, in the order of `dataset.json`.
    pub views: Vec<String>,
}

impl SceneDefinition {
    /// A scene that is not known, described by the user: the name defaults to the id, the
    /// description to [`SceneDefinition::standard_description`].
    ///
    /// # Errors
    /// [`DatasetError::Invalid`] for an empty id, an empty citation, or no views.
    pub fn custom(
        id: &str,
        name: Option<&str>,
        citation: &str,
        origin: &str,
        views: Vec<String>,
    ) -> Result<Self, DatasetError> {
        let invalid = |field: &str, reason: &str| DatasetError::Invalid {
            dataset: id.to_string(),
            field: field.to_string(),
            reason: reason.to_string(),
        };
        if id.trim().is_empty() {
            return Err(invalid("id", "empty"));
        }
        if citation.trim().is_empty() {
            return Err(invalid("citation", "empty: say whom to cite"));
        }
        if views.is_empty() {
            return Err(invalid("views", "no views"));
        }
        let name = name.unwrap_or(id).to_string();
        Ok(Self {
            id: id.to_string(),
            description: Self::standard_description(&name, &views, None),
            name,
            citation: citation.to_string(),
            origin: origin.to_string(),
            views,
        })
    }

    /// `{scene}: {views}, their ground-truth cameras, SIFT tracks ...`, the views given as
    /// "all 8 images (0000 to 0007)", or "3 of the 11 images (...)" when `of` says how many
    /// the source holds and it is more.
    pub fn standard_description(scene: &str, views: &[String], of: Option<usize>) -> String {
        let images = match of {
            Some(total) if total > views.len() => {
                format!("{} of the {total} images", views.len())
            }
            _ if views.len() == 1 => "the one image".to_string(),
            _ => format!("all {} images", views.len()),
        };
        format!("{scene}: {images} ({}), {CONTENT}", views_text(views))
    }

    /// The same scene with other views (e.g. every camera of the source folder); the
    /// description of a known scene is re-derived when its views change.
    ///
    /// # Errors
    /// [`DatasetError::Invalid`] for an empty list or a view named twice.
    pub fn with_views(mut self, views: Vec<String>) -> Result<Self, DatasetError> {
        let invalid = |reason: String| DatasetError::Invalid {
            dataset: self.id.clone(),
            field: "views".into(),
            reason,
        };
        if views.is_empty() {
            return Err(invalid("no views".into()));
        }
        if let Some((i, v)) = views
            .iter()
            .enumerate()
            .find(|(i, v)| views[..*i].contains(v))
        {
            return Err(invalid(format!("view {v} named twice (position {i})")));
        }
        if views != self.views {
            self.description = Self::standard_description(&self.name, &views, None);
            self.views = views;
        }
        Ok(self)
    }

    /// `provenance.source`: `{name} images ({w} x {h}) and {cameras} of {origin}; views
    /// {views}`, `cameras` the name of the camera folder (`gt_dense_cameras`).
    pub fn source_text(&self, image_size: [usize; 2], cameras_folder: &str) -> String {
        format!(
            "{} images ({} x {}) and {cameras_folder} of {}; views {}",
            self.name,
            image_size[0],
            image_size[1],
            self.origin,
            views_text(&self.views)
        )
    }

    /// `provenance.tracks`: the union-find rule over every pair of the views.
    pub fn tracks_text(&self) -> String {
        let n = self.views.len();
        format!(
            "union-find over the verified matches of all {} pairs; a track with two \
            keypoints in one view is dropped",
            n * n.saturating_sub(1) / 2
        )
    }
}

/// `0001 to 0009` for consecutive numbered views in increasing order (the first and the
/// last of at least three), else the names separated by commas.
pub fn views_text(views: &[String]) -> String {
    let numbers: Option<Vec<u64>> = views.iter().map(|v| v.parse().ok()).collect();
    let consecutive =
        numbers.is_some_and(|n| n.len() >= 3 && n.windows(2).all(|w| w[1] == w[0] + 1));
    match (consecutive, views.first(), views.last()) {
        (true, Some(first), Some(last)) => format!("{first} to {last}"),
        _ => views.join(", "),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(range: std::ops::Range<usize>) -> Vec<String> {
        range.map(|i| format!("{i:04}")).collect()
    }

    #[test]
    fn consecutive_views_are_a_range_and_others_a_list() {
        assert_eq!(views_text(&names(1..10)), "0001 to 0009");
        assert_eq!(views_text(&names(4..6)), "0004, 0005");
        let gap = vec!["0001".to_string(), "0003".into(), "0004".into()];
        assert_eq!(views_text(&gap), "0001, 0003, 0004");
        let words = vec!["left".to_string(), "right".into(), "top".into()];
        assert_eq!(views_text(&words), "left, right, top");
    }

    #[test]
    fn a_custom_scene_needs_a_citation_and_views() {
        let scene =
            SceneDefinition::custom("house", None, "someone 2030", "my lab", names(0..4)).unwrap();
        assert_eq!(scene.name, "house");
        assert_eq!(
            scene.description,
            format!("house: all 4 images (0000 to 0003), {CONTENT}")
        );
        assert_eq!(
            scene.source_text([640, 480], "cams"),
            "house images (640 x 480) and cams of my lab; views 0000 to 0003"
        );
        let err = SceneDefinition::custom("house", None, " ", "x", names(0..2)).unwrap_err();
        assert!(err.to_string().contains("citation"), "{err}");
        let err = SceneDefinition::custom("house", None, "c", "x", Vec::new()).unwrap_err();
        assert!(err.to_string().contains("no views"), "{err}");
    }

    #[test]
    fn other_views_rederive_the_description_and_the_pair_count() {
        let scene =
            SceneDefinition::custom("house", Some("House"), "someone", "my lab", names(0..9))
                .unwrap();
        assert!(scene.tracks_text().contains("all 36 pairs"));
        let same = scene.clone().with_views(scene.views.clone()).unwrap();
        assert_eq!(same, scene);
        let fewer = scene.clone().with_views(names(2..5)).unwrap();
        assert_eq!(
            fewer.description,
            format!("House: all 3 images (0002 to 0004), {CONTENT}")
        );
        assert!(fewer.tracks_text().contains("all 3 pairs"));
        let twice = vec!["0001".to_string(), "0001".into()];
        let err = scene.clone().with_views(twice).unwrap_err().to_string();
        assert!(err.contains("view 0001 named twice"), "{err}");
        assert!(scene.with_views(Vec::new()).is_err());
    }
}
