//! Real datasets: trilab's dataset JSON format, the bundled datasets, and their builders.

#[cfg(feature = "features")]
pub mod build;
mod bundled;
mod error;
pub mod fixture;
pub mod format;
pub mod fountain;
pub mod strecha_camera;
pub mod subsets;

pub use bundled::{bundled, bundled_ids};
pub use error::DatasetError;
pub use format::{Dataset, DatasetFile, DatasetSummary, DatasetTrack, TrackRecord, TracksFile};
pub use fountain::{FOUNTAIN_P11_ID, FOUNTAIN_P11_VIEWS};
pub use strecha_camera::{StrechaCamera, parse_strecha_camera};
pub use subsets::{SubsetSample, all_subsets};
