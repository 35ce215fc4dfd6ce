//! Apache Arrow IPC streams (`application/vnd.apache.arrow.stream`) of triangulation
//! requests and results, as plain columns: what the columns mean (cameras, methods, the
//! JSON in the metadata) is the caller's. The layouts are described in docs/api.md, "Arrow
//! IPC streams".
//!
//! - A request is one table of observations, `point` (uint32), `camera` (uint32), `u`, `v`
//!   (float64), rows grouped by point, with the rest of the request as JSON in the schema
//!   metadata under [`REQUEST_KEY`] ([`read_observations`], [`write_observations`]).
//! - A result is one record batch per method, all of one schema: `method` and `status`
//!   dictionary-encoded strings, `point` (uint32), `x`, `y`, `z` (float64, null without a
//!   position), optional columns, and per-method JSON in the schema metadata under
//!   [`RESULTS_KEY`] ([`write_results`]).

mod error;
mod observations;
mod results;

pub use error::ArrowReadError;
pub use observations::{ObservationTable, read_observations, write_observations};
pub use results::{ListColumn, MethodBatch, OptimalityRow, ResultColumns, write_results};

/// The media type of an Arrow IPC stream.
pub const ARROW_STREAM: &str = "application/vnd.apache.arrow.stream";

/// The schema metadata key of a request's JSON (everything but the observations).
pub const REQUEST_KEY: &str = "trilab.request";

/// The schema metadata key of a result's per-method JSON list, one entry per batch.
pub const RESULTS_KEY: &str = "trilab.results";

/// Whether `bytes` start as an Arrow IPC stream does (a continuation marker).
pub fn looks_like_stream(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0xff, 0xff, 0xff, 0xff])
}
