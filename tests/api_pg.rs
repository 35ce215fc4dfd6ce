//! The API suite of `tests/api.rs` on the PostgreSQL store: every test gets its own database
//! on `TRILAB_TEST_DATABASE_URL` (`tests/common/postgres.rs`). The module lists of the two
//! files must stay equal (checked below).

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

/// The module lines of a test crate root.
fn modules(source: &str) -> Vec<&str> {
    source
        .lines()
        .filter(|l| l.starts_with("mod ") || l.starts_with("#[path"))
        .collect()
}

#[test]
fn this_suite_has_every_module_of_the_file_store_suite() {
    assert_eq!(
        modules(include_str!("api_pg.rs")),
        modules(include_str!("api.rs")),
        "tests/api_pg.rs must declare the modules of tests/api.rs"
    );
}
