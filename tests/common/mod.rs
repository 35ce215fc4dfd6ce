//! Helpers shared by the integration tests: seeded random scenes and brute-force oracles.
#![allow(dead_code)]

pub mod app;
pub mod pencil;
pub mod postgres;
pub mod scenes;
