//! Real datasets: trilab's dataset JSON format, the bundled datasets, and their builders.

#[cfg(feature = "features")]
pub mod build;
mod bundled;
pub mod castle;
mod error;
pub mod fixture;
pub mod format;
pub mod fountain;
pub mod herz_jesus;
pub mod known_scenes;
pub mod scene;
#[cfg(feature = "features")]
pub mod scene_build;
mod source;
pub mod strecha_camera;
pub mod strecha_folder;
pub mod subsets;

pub use bundled::{bundled, bundled_ids};
pub use castle::CASTLE_P19_ID;
pub use error::DatasetError;
pub use format::{Dataset, DatasetFile, DatasetSummary, DatasetTrack, TrackRecord, TracksFile};
pub use fountain::{FOUNTAIN_P11_ID, FOUNTAIN_P11_VIEWS};
pub use herz_jesus::{HERZ_JESUS_P8_ID, HERZ_JESUS_P8_VIEWS};
pub use known_scenes::{KNOWN_SCENE_IDS, known_scene};
pub use scene::SceneDefinition;
pub use source::{BundledDatasets, DatasetSource};
pub use strecha_camera::{StrechaCamera, parse_strecha_camera};
pub use subsets::{SubsetSample, all_subsets};
