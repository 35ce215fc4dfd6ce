//! Handlers, one file per resource.

pub mod experiments;
pub mod jobs;
pub mod methods;
pub mod system;
pub mod triangulate;
