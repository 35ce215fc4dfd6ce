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
//! Dependencies point one way: `api -> jobs -> experiments, sfm -> triangulation -> geometry`.

pub mod api;
pub mod datasets;
pub mod experiments;
pub mod features;
pub mod geometry;
pub mod jobs;
pub mod sfm;
pub mod triangulation;

/// mimalloc as the global allocator: it keeps and reuses freed memory instead of returning
/// large blocks to the system, so batch and request buffers do not page-fault afresh on
/// every call (glibc's malloc maps and unmaps every block above its 32 MB threshold).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
