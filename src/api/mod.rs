//! The HTTP/JSON service (axum): routes, DTOs, problem+json errors, the OpenAPI document.
//!
//! [`App::build`] gives a bound server; `trilab serve` builds it from flags and runs it.

pub mod accept;
mod app;
mod auth;
mod body_limit;
pub mod budget;
mod capacity;
pub mod config;
mod cors;
mod detached;
pub mod dto;
mod encoding;
pub mod error;
pub mod extract;
pub mod extract_arrow;
pub mod idempotency_key;
pub mod kinds;
mod metrics;
mod multipart;
mod openapi;
mod openapi_auth;
mod openapi_links;
mod openapi_rules;
mod problems;
mod request_context;
mod retry_hints;
pub mod routes;
mod server;
mod split_json;
#[cfg(test)]
mod split_json_fuzz;
pub mod state;
pub mod submission_headers;
pub mod usecase;
pub mod webhooks;

pub use app::{App, BuildError, openapi};
pub use budget::PointBudget;
pub use config::{Config, Limits};
pub use cors::parse_origin;
pub use error::{ApiError, Problem};
