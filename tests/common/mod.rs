//! Helpers shared by the integration tests, the one place they live:
//! - `app`: the service on port 0 on a fresh store, one client helper per endpoint;
//! - `postgres`: a database of its own per test on `TRILAB_TEST_DATABASE_URL`;
//! - `replica`: `trilab serve` processes on a shared database;
//! - `bodies`: request bodies built from exactly known scenes;
//! - `scenes` and `sfm_scenes`: seeded random scenes for triangulation and for
//!   structure from motion;
//! - `pencil`: the brute-force two-view oracle.
#![allow(dead_code)]

#[cfg(feature = "service")]
pub mod app;
pub mod bodies;
pub mod pencil;
#[cfg(feature = "service")]
pub mod postgres;
#[cfg(feature = "service")]
pub mod replica;
pub mod scenes;
pub mod sfm_scenes;
