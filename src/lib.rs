//! trilab: multi-view triangulation and calibrated structure-from-motion evaluation.
//!
//! Conventions (stated once, used everywhere):
//! - A camera maps world points to camera coordinates by `x_cam = R X + t`, with `R`
//!   the `cam_from_world` rotation; its centre is `c = -R^T t`.
//! - Pixel coordinates: pixel `(0, 0)` is the *centre* of the top-left pixel; `u` grows to
//!   the right (image columns), `v` grows downwards (image rows). `u = K x_cam / z_cam`.
//! - Rotations act on column vectors; rotation vectors (axis times angle, radians) are
//!   mapped to rotations by the exponential map.
//!
//! Dependencies point one way: `experiments, datasets -> sfm -> triangulation -> geometry`
//! for the math; `io` (file formats: COLMAP models, PLY, CSV) depends on `geometry` alone
//! and knows nothing of HTTP; `jobs` depends on none of the work it runs (a job is a kind
//! name, a JSON input and a runner); `api` serves the math and binds job kinds to it
//! (`api::kinds`).
//!
//! Cargo feature `service` (default) adds `api` and `jobs` and the axum, tokio, sqlx and
//! utoipa stack they need; `default-features = false` builds the math alone. The library
//! sets no global allocator: the `trilab` binary chooses its own.

#[cfg(feature = "service")]
pub mod api;
pub mod datasets;
pub mod experiments;
pub mod features;
pub mod geometry;
pub mod io;
#[cfg(feature = "service")]
pub mod jobs;
pub mod sfm;
pub mod triangulation;
