//! File formats shared by the CLI and the HTTP API: COLMAP sparse models, PLY point
//! clouds and CSV tables of triangulated points. Plain bytes in and out: nothing here
//! knows of HTTP or of the API's types.

pub mod colmap;
mod csv;
mod ply;

pub use csv::{CSV_HEADER, CsvRow, write_csv};
pub use ply::{PlyPoint, write_ply};
