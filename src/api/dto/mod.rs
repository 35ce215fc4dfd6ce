//! Request and response bodies of the API and their conversion to library types.

pub mod camera;
pub mod job;
pub mod method;
pub mod triangulate;
