//! The API suite of `tests/api.rs` on the PostgreSQL store: every test gets its own database
//! on `TRILAB_TEST_DATABASE_URL` (`tests/common/postgres.rs`). Keep the two lists equal.

#[allow(clippy::collapsible_if)]
mod common;

#[path = "api/bodies.rs"]
mod bodies;
#[path = "api/errors.rs"]
mod errors;
#[path = "api/jobs.rs"]
mod jobs;
#[path = "api/openapi.rs"]
mod openapi;
#[path = "api/process.rs"]
mod process;
#[path = "api/restart.rs"]
mod restart;
#[path = "api/system.rs"]
mod system;
#[path = "api/triangulate.rs"]
mod triangulate;
