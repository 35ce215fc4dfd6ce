//! Handlers, one file per resource.

pub mod jobs;
pub mod methods;
pub mod system;
pub mod triangulate;
