//! Real datasets: trilab's dataset JSON format, the bundled datasets, and their builders.

mod error;
pub mod strecha_camera;

pub use error::DatasetError;
pub use strecha_camera::{StrechaCamera, parse_strecha_camera};
