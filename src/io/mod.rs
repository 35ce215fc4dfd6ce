//! File formats shared by the CLI and the HTTP API: COLMAP sparse models, PLY point
//! clouds, CSV tables of triangulated points, Arrow IPC streams (feature `arrow`) and HTML report pages. Plain bytes in and out: nothing here
//! knows of HTTP or of the API's types.

#[cfg(feature = "arrow")]
pub mod arrow;
pub mod colmap;
mod csv;
mod ply;
pub mod report_page;

pub use csv::{CSV_HEADER, CsvRow, write_csv};
pub use ply::{PlyPoint, write_ply};
