//! Integration tests of the HTTP service on the file store: the app on port 0 with a temporary
//! data directory, driven through one helper per endpoint (`tests/common/app.rs`).
//! `tests/api_pg.rs` runs the same modules on PostgreSQL: keep the two lists equal.

#[allow(clippy::collapsible_if)]
mod common;

#[path = "api/datasets.rs"]
mod datasets;
#[path = "api/errors.rs"]
mod errors;
#[path = "api/jobs.rs"]
mod jobs;
#[path = "api/openapi.rs"]
mod openapi;
#[path = "api/process.rs"]
mod process;
#[path = "api/reconstructions.rs"]
mod reconstructions;
#[path = "api/restart.rs"]
mod restart;
#[path = "api/system.rs"]
mod system;
#[path = "api/triangulate.rs"]
mod triangulate;
#[path = "api/uncertainty.rs"]
mod uncertainty;
