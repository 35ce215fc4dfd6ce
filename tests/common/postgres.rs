//! The PostgreSQL of the tests: `TRILAB_TEST_DATABASE_URL` names a server (CI starts one
//! with `scripts/ci-postgres.sh`), and every test gets a database of its own on it.
//!
//! Unset, the tests that need it fail, so that a run without a database cannot pass them
//! silently; `TRILAB_SKIP_POSTGRES_TESTS=1` opts out explicitly.

use sqlx::Connection;

pub const URL_VAR: &str = "TRILAB_TEST_DATABASE_URL";
pub const SKIP_VAR: &str = "TRILAB_SKIP_POSTGRES_TESTS";

/// True when PostgreSQL tests were explicitly opted out of.
pub fn skipped() -> bool {
    std::env::var(SKIP_VAR).is_ok_and(|v| v == "1")
}

/// The server URL; panics when it is unset and the tests were not opted out of.
pub fn server_url() -> Option<String> {
    match std::env::var(URL_VAR) {
        Ok(url) if !url.is_empty() => Some(url),
        _ if skipped() => {
            eprintln!("{SKIP_VAR}=1: skipping a PostgreSQL test");
            None
        }
        _ => panic!(
            "{URL_VAR} is not set: start a server with `eval \"$(scripts/ci-postgres.sh)\"` \
             (or set {SKIP_VAR}=1 to skip the PostgreSQL tests)"
        ),
    }
}

/// `url` with its database replaced by `database`.
pub fn with_database(url: &str, database: &str) -> String {
    let mut url = reqwest::Url::parse(url).expect("a postgres:// url");
    url.set_path(&format!("/{database}"));
    url.to_string()
}

/// A new empty database on the server at `server`; its URL.
pub async fn fresh_database_on(server: &str) -> String {
    let name = format!("trilab_test_{}", uuid::Uuid::new_v4().simple());
    let mut admin = sqlx::PgConnection::connect(server)
        .await
        .expect("the test PostgreSQL server answers");
    sqlx::query(&format!("CREATE DATABASE {name}"))
        .execute(&mut admin)
        .await
        .expect("create a test database");
    with_database(server, &name)
}

/// A new empty database on the test server, or `None` when opted out.
pub async fn fresh_database() -> Option<String> {
    Some(fresh_database_on(&server_url()?).await)
}

/// Makes a database read-only and drops its open connections (they reconnect read-only).
pub async fn make_read_only(url: &str) {
    let database = reqwest::Url::parse(url).unwrap().path()[1..].to_owned();
    let mut admin = sqlx::PgConnection::connect(&with_database(url, "postgres"))
        .await
        .unwrap();
    sqlx::query(&format!(
        "ALTER DATABASE {database} SET default_transaction_read_only = on"
    ))
    .execute(&mut admin)
    .await
    .unwrap();
    sqlx::query(
        "SELECT pg_terminate_backend(pid) FROM pg_stat_activity \
         WHERE datname = $1 AND pid <> pg_backend_pid()",
    )
    .bind(database)
    .execute(&mut admin)
    .await
    .unwrap();
}
