//! Integration tests of the HTTP service, on every job store: the app on port 0 on a fresh
//! store (a temporary data directory, or a database of its own on PostgreSQL), driven
//! through one helper per endpoint (`tests/common/app.rs`).
//!
//! Each test that runs the service is an `async fn(Store)` listed in its module's
//! `on_each_store!`, which makes it `<test>::on_file_store` and `<test>::on_postgres`; the
//! PostgreSQL tests need `TRILAB_TEST_DATABASE_URL` (`eval "$(scripts/ci-postgres.sh)"`) or
//! the explicit opt-out `TRILAB_SKIP_POSTGRES_TESTS=1`. One store alone:
//! `cargo test --test api on_file_store` (or `on_postgres`).

#[allow(clippy::collapsible_if)]
mod common;

#[path = "api/arrow.rs"]
mod arrow;
#[path = "api/arrow_jobs.rs"]
mod arrow_jobs;
#[path = "api/connections.rs"]
mod connections;
#[path = "api/datasets.rs"]
mod datasets;
#[path = "api/datasets_upload.rs"]
mod datasets_upload;
#[path = "api/encoding.rs"]
mod encoding;
#[path = "api/errors.rs"]
mod errors;
#[path = "api/formats.rs"]
mod formats;
#[path = "api/fuzz.rs"]
mod fuzz;
#[path = "api/idempotency.rs"]
mod idempotency;
#[path = "api/imports.rs"]
mod imports;
#[path = "api/jobs.rs"]
mod jobs;
#[path = "api/lenses.rs"]
mod lenses;
#[path = "api/listing.rs"]
mod listing;
#[path = "api/openapi.rs"]
mod openapi;
#[path = "api/openapi_examples.rs"]
mod openapi_examples;
#[path = "api/openapi_provoke.rs"]
mod openapi_provoke;
#[path = "api/operations.rs"]
mod operations;
#[path = "api/process.rs"]
mod process;
#[path = "api/reconstructions.rs"]
mod reconstructions;
#[path = "api/reconstructions_adjusted.rs"]
mod reconstructions_adjusted;
#[path = "api/report_page.rs"]
mod report_page;
#[path = "api/reruns.rs"]
mod reruns;
#[path = "api/restart.rs"]
mod restart;
#[path = "api/retention.rs"]
mod retention;
#[path = "api/system.rs"]
mod system;
#[path = "api/triangulate.rs"]
mod triangulate;
#[path = "api/uncertainty.rs"]
mod uncertainty;
#[path = "api/webhooks.rs"]
mod webhooks;
